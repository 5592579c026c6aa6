// pybind11 bindings of contact_rk4.hpp (no Pinocchio or coal header here, as in
// module.cpp). Python wrapper: gjmctl.capture.plant.CompliantScenePlant.

#include "contact_rk4.hpp"

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <utility>
#include <vector>

namespace py = pybind11;

namespace gjmctl {

void bind_contact(py::module_& module) {
  py::class_<ShapeSpec>(module, "ShapeSpec")
      .def(py::init([](std::string kind, const Eigen::Vector3d& size, int joint,
                       const Eigen::Matrix4d& placement) {
             return ShapeSpec{std::move(kind), size, joint, placement};
           }),
           py::arg("kind"), py::arg("size"), py::arg("joint"), py::arg("placement"),
           "A collision shape: 'box' (size: its full sides), 'sphere' (size[0]: radius) or "
           "'cylinder' (size[0]: radius, size[1]: length) [m], on the model's joint at "
           "``placement`` (homogeneous 4×4) in its frame.");
  py::class_<ContactRK4>(module, "ContactRK4")
      .def(py::init([](const ModelArrays& model, const std::vector<ShapeSpec>& hand,
                       const ShapeSpec& target, double stiffness, double damping,
                       double friction, double slip, const std::vector<double>& tolerances) {
             return std::make_unique<ContactRK4>(
                 model, hand, target, ContactLawSpec{stiffness, damping, friction, slip},
                 tolerances);
           }),
           py::arg("model"), py::arg("hand"), py::arg("target"), py::arg("stiffness"),
           py::arg("damping"), py::arg("friction"), py::arg("slip"), py::arg("tolerances"),
           "The capture scene of gjmctl.native.model_arrays (its root and the target free "
           "flyers), the hand's shapes and the target's, the contact law (k [N/m], c "
           "[N·s/m], μ, ε [m/s]) and where GJK and EPA stop on each hand shape's pair [m].")
      .def("field", &ContactRK4::field, py::arg("q"), py::arg("v"), py::arg("torque"),
           "(v̇, F on the hand [N]) at (q, v) with the joint torques held.")
      .def(
          "interval",
          [](ContactRK4& self, const VectorRef& q, const VectorRef& v, const VectorRef& torque,
             double duration, const StepControl& control) {
            StepCount count{control.max_step, 0, 0};
            ContactInterval out = self.interval(q, v, torque, duration, control, count);
            return py::make_tuple(std::move(out.q), std::move(out.v), out.impulse,
                                  out.peak_force, count.accepted, count.rejected);
          },
          py::arg("q"), py::arg("v"), py::arg("torque"), py::arg("duration"),
          py::arg("control"),
          "One hold interval of ``duration`` [s], its first step proposed at max_step: "
          "(q, v, ∫F dt [N·s], the largest |F| at the steps' ends [N], steps accepted, "
          "rejected).");
}

}  // namespace gjmctl
