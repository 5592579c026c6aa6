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
      .def(py::init([](std::vector<std::string> kinds, std::vector<int> parents,
                       std::vector<Eigen::Vector3d> axes, std::vector<Eigen::Matrix4d> placements,
                       std::vector<double> masses, std::vector<Eigen::Vector3d> levers,
                       std::vector<Eigen::Matrix3d> inertias, Eigen::VectorXd armature,
                       Eigen::Matrix<double, 6, 1> gravity, double time_constant,
                       double fast_period, int substeps, int steps) {
             ModelArrays arrays{std::move(kinds),      std::move(parents), std::move(axes),
                                std::move(placements), std::move(masses),  std::move(levers),
                                std::move(inertias),   std::move(armature), gravity};
             return new ServoPeriod(arrays, time_constant, fast_period, substeps, steps);
           }),
           py::arg("kinds"), py::arg("parents"), py::arg("axes"), py::arg("placements"),
           py::arg("masses"), py::arg("levers"), py::arg("inertias"), py::arg("armature"),
           py::arg("gravity"), py::arg("time_constant"), py::arg("fast_period"),
           py::arg("substeps"), py::arg("steps"),
           "The model of gjmctl.native.model_arrays on velocity servos of time constant "
           "[s]; a period is ``substeps`` T1 = ``fast_period`` [s], each ``steps`` RKMK4 steps.")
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
