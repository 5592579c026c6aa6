// The Python side of gjmctl._rk4: pybind11 bindings of held_torque_rk4.hpp.

#include "held_torque_rk4.hpp"

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace {

gjmctl::HeldTorqueRK4* make(std::vector<std::string> kinds, std::vector<int> parents,
                            std::vector<Eigen::Vector3d> axes,
                            std::vector<Eigen::Matrix4d> placements, std::vector<double> masses,
                            std::vector<Eigen::Vector3d> levers,
                            std::vector<Eigen::Matrix3d> inertias, Eigen::VectorXd armature,
                            Eigen::Matrix<double, 6, 1> gravity) {
  return new gjmctl::HeldTorqueRK4({std::move(kinds), std::move(parents), std::move(axes),
                                    std::move(placements), std::move(masses), std::move(levers),
                                    std::move(inertias), std::move(armature), gravity});
}

}  // namespace

PYBIND11_MODULE(_rk4, module) {
  using gjmctl::HeldTorqueRK4;
  module.doc() = "Held-torque RK4 on Pinocchio's ABA, compiled (see gjmctl.plant).";
  module.attr("PINOCCHIO_VERSION") = gjmctl::pinocchio_version();
  py::class_<HeldTorqueRK4>(module, "HeldTorqueRK4")
      .def(py::init(&make), py::arg("kinds"), py::arg("parents"), py::arg("axes"),
           py::arg("placements"), py::arg("masses"), py::arg("levers"), py::arg("inertias"),
           py::arg("armature"), py::arg("gravity"),
           "Rebuild a free-flyer-rooted model from its joints 1.. "
           "(the lists of gjmctl.plant.model_arrays).")
      .def_property_readonly("nq", &HeldTorqueRK4::nq)
      .def_property_readonly("nv", &HeldTorqueRK4::nv)
      .def("acceleration", &HeldTorqueRK4::acceleration, py::arg("q"), py::arg("v"),
           py::arg("torque"), "v̇ = ABA(q, v, [0; torque]) [m/s², rad/s²].")
      .def("advance", &HeldTorqueRK4::advance, py::arg("q"), py::arg("v"), py::arg("torque"),
           py::arg("step"), py::arg("steps"),
           "``steps`` RK4 steps of ``step`` seconds with the joint torques held; returns (q, v).");
}
