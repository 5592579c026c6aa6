// pybind11 bindings of servo_period.hpp (no Pinocchio header here, as in
// module.cpp). Python wrapper: gjmctl.sim.servo_period.

#include "servo_period.hpp"

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <utility>
#include <vector>

namespace py = pybind11;

namespace gjmctl {

void bind_servo_period(py::module_& module) {
  py::class_<ServoPeriod>(module, "ServoPeriod")
      .def(py::init<const ModelArrays&, double, double, int, const StepControl&>(),
           py::arg("model"), py::arg("time_constant"), py::arg("fast_period"),
           py::arg("substeps"), py::arg("control"),
           "The model of gjmctl.native.model_arrays on velocity servos of time constant "
           "[s]; a period is ``substeps`` T1 = ``fast_period`` [s], each in RKMK4 steps "
           "chosen by ``control``.")
      .def_property_readonly(
          "plant_steps",
          [](const ServoPeriod& self) {
            const StepCount count = self.steps();
            return py::make_tuple(count.accepted, count.rejected, count.gave_up);
          },
          "The plant's RKMK4 steps so far: (accepted, rejected, intervals given up).")
      .def(
          "advance",
          [](ServoPeriod& self, const VectorRef& q, const VectorRef& v, const VectorRef& bias,
             const VectorRef& torque, const Eigen::Ref<const Eigen::MatrixXd>& inverse) {
            ServoPeriodResult out = self.advance(q, v, bias, torque, inverse);
            return py::make_tuple(std::move(out.q), std::move(out.v), std::move(out.first_rate));
          },
          py::arg("q"), py::arg("v"), py::arg("bias"), py::arg("torque"), py::arg("inverse"),
          "One period from (q, v) at kT with c*(k) = ``bias``, τ(k) = ``torque`` [N·m] and "
          "H*(k)⁻¹ = ``inverse`` held: (q, v) at (k+1)T and the first rate command [rad/s] "
          "(eq. (40)).");
}

}  // namespace gjmctl
