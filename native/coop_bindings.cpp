// pybind11 bindings of coop.hpp (Python wrappers: gjmctl.coop.compiled).

#include "coop.hpp"

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace gjmctl {

namespace {

/// The constructor arguments of a model_arrays model (gjmctl.native.model_arrays).
ModelArrays model_arrays(py::dict arrays) {
  return {arrays["kinds"].cast<std::vector<std::string>>(),
          arrays["parents"].cast<std::vector<int>>(),
          arrays["axes"].cast<std::vector<Eigen::Vector3d>>(),
          arrays["placements"].cast<std::vector<Eigen::Matrix4d>>(),
          arrays["masses"].cast<std::vector<double>>(),
          arrays["levers"].cast<std::vector<Eigen::Vector3d>>(),
          arrays["inertias"].cast<std::vector<Eigen::Matrix3d>>(),
          arrays["armature"].cast<Eigen::VectorXd>(),
          arrays["gravity"].cast<Vector6d>()};
}

}  // namespace

void bind_coop(py::module_& module) {
  py::class_<ShareModel>(module, "ShareModel")
      .def(py::init([](py::dict branch, const Vector6d& share, double object_mass,
                       const Eigen::Matrix3d& object_inertia, const Eigen::Vector3d& poi,
                       std::vector<int> rows) {
             return new ShareModel(model_arrays(branch), share, object_mass, object_inertia, poi,
                                   std::move(rows));
           }),
           py::arg("branch"), py::arg("share"), py::arg("object_mass"),
           py::arg("object_inertia"), py::arg("poi"), py::arg("rows"),
           "Robot h's branch (the dict of gjmctl.native.model_arrays), the diagonal of its "
           "share A_h, the object's mass and inertia, the point of interest and task rows.")
      .def_property_readonly("joints", &ShareModel::joints)
      .def(
          "distributed",
          [](ShareModel& self, const Matrix3Ref& rotation, const Vector3Ref& position,
             const VectorRef& theta) {
            DistributedQuantities d = self.distributed(rotation, position, theta);
            return py::make_tuple(d.gjm, d.full, d.h_tilde, d.h_hm, d.determinant,
                                  d.smallest_singular, d.reduced_inertia);
          },
          py::arg("rotation"), py::arg("position"), py::arg("theta"),
          "(Jʰ, Jʰ all rows, H̃_hs, H_hm, det Jʰ, σ_min Jʰ, H*ʰ) at the object pose and θʰ "
          "(eqs. (43)(45)(46)).")
      .def(
          "share_model",
          [](ShareModel& self, const Matrix3Ref& rotation, const Vector3Ref& position,
             const VectorRef& twist, const VectorRef& theta, const VectorRef& theta_dot) {
            ShareQuantities s = self.share_model(rotation, position, twist, theta, theta_dot);
            return py::make_tuple(s.inertia, s.bias, s.velocity);
          },
          py::arg("rotation"), py::arg("position"), py::arg("twist"), py::arg("theta"),
          py::arg("theta_dot"), "(Hʰ, cʰ, ζʰ) of robot h plus its share (eq. (47)).");
  py::class_<CoopServoRK4>(module, "CoopServoRK4")
      .def(py::init([](py::dict tree) { return new CoopServoRK4(model_arrays(tree)); }),
           py::arg("tree"), "The cooperative tree (the dict of gjmctl.native.model_arrays).")
      .def("momentum", &CoopServoRK4::momentum, py::arg("q"), py::arg("v"),
           "[P; L] at (q, v): world axes, L about the inertial origin [kg·m/s, kg·m²/s].")
      .def("velocity", &CoopServoRK4::velocity, py::arg("q"), py::arg("rates"),
           py::arg("momentum"), "The tree's v with these joint rates and momentum [P; L].")
      .def("advance", &CoopServoRK4::advance, py::arg("q"), py::arg("v"), py::arg("rates"),
           py::arg("wrench"), py::arg("step"), py::arg("steps"),
           "``steps`` RKMK4 steps with the joint rates held and a constant object wrench; "
           "returns (q, v).");
}

}  // namespace gjmctl
