// gjmctl._native, the package's one compiled module: pybind11 bindings of
// plant_rk4.hpp (the torque plants' RK4 loop) and period_dynamics.hpp
// (the per-period dynamics quantities). Python wrappers: gjmctl.native.

#include "plant_rk4.hpp"
#include "period_dynamics.hpp"
#include "coop.hpp"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace {

/// The quantities of ``pass`` at one state, computed by ``fill`` into one new buffer, as
/// read-only NumPy views of it (one per slot of the layout, in its order).
template <class Fill>
py::list views(const gjmctl::PeriodDynamics& pass, Fill fill) {
  py::array_t<double> buffer(pass.size());
  fill(Eigen::Map<Eigen::VectorXd>(buffer.mutable_data(), pass.size()));
  py::detail::array_proxy(buffer.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  constexpr py::ssize_t item = sizeof(double);
  py::list out;
  for (const gjmctl::Slot& slot : pass.layout()) {
    const double* start = buffer.data() + slot.offset;
    if (slot.vector) {  // the views inherit the buffer's flags: read-only
      out.append(py::array_t<double>({slot.rows}, {item}, start, buffer));
    } else {
      out.append(py::array_t<double>({slot.rows, slot.cols}, {slot.cols * item, item}, start,
                                     buffer));
    }
  }
  return out;
}

gjmctl::ModelArrays arrays(std::vector<std::string> kinds, std::vector<int> parents,
                           std::vector<Eigen::Vector3d> axes,
                           std::vector<Eigen::Matrix4d> placements, std::vector<double> masses,
                           std::vector<Eigen::Vector3d> levers,
                           std::vector<Eigen::Matrix3d> inertias, Eigen::VectorXd armature,
                           Eigen::Matrix<double, 6, 1> gravity) {
  return {std::move(kinds),  std::move(parents),  std::move(axes),
          std::move(placements), std::move(masses), std::move(levers),
          std::move(inertias), std::move(armature), gravity};
}

}  // namespace

PYBIND11_MODULE(_native, module) {
  using gjmctl::HeldTorqueRK4;
  using gjmctl::PeriodDynamics;
  module.doc() = "gjmctl's compiled parts on Pinocchio's library (see gjmctl.native).";
  module.attr("PINOCCHIO_VERSION") = gjmctl::pinocchio_version();
  gjmctl::bind_coop(module);
  py::class_<HeldTorqueRK4>(module, "HeldTorqueRK4")
      .def(py::init([](std::vector<std::string> kinds, std::vector<int> parents,
                       std::vector<Eigen::Vector3d> axes, std::vector<Eigen::Matrix4d> placements,
                       std::vector<double> masses, std::vector<Eigen::Vector3d> levers,
                       std::vector<Eigen::Matrix3d> inertias, Eigen::VectorXd armature,
                       Eigen::Matrix<double, 6, 1> gravity) {
             return new HeldTorqueRK4(arrays(kinds, parents, axes, placements, masses, levers,
                                             inertias, armature, gravity));
           }),
           py::arg("kinds"), py::arg("parents"), py::arg("axes"), py::arg("placements"),
           py::arg("masses"), py::arg("levers"), py::arg("inertias"), py::arg("armature"),
           py::arg("gravity"),
           "Rebuild a free-flyer-rooted model from its joints 1.. "
           "(the lists of gjmctl.native.model_arrays).")
      .def_property_readonly("nq", &HeldTorqueRK4::nq)
      .def_property_readonly("nv", &HeldTorqueRK4::nv)
      .def("acceleration", &HeldTorqueRK4::acceleration, py::arg("q"), py::arg("v"),
           py::arg("torque"), "v̇ = ABA(q, v, [0; torque]) [m/s², rad/s²].")
      .def("advance", &HeldTorqueRK4::advance, py::arg("q"), py::arg("v"), py::arg("torque"),
           py::arg("step"), py::arg("steps"),
           "``steps`` RK4 steps of ``step`` seconds with the joint torques held; returns (q, v).");
  py::class_<gjmctl::ServoRK4>(module, "ServoRK4")
      .def(py::init([](std::vector<std::string> kinds, std::vector<int> parents,
                       std::vector<Eigen::Vector3d> axes, std::vector<Eigen::Matrix4d> placements,
                       std::vector<double> masses, std::vector<Eigen::Vector3d> levers,
                       std::vector<Eigen::Matrix3d> inertias, Eigen::VectorXd armature,
                       Eigen::Matrix<double, 6, 1> gravity) {
             return new gjmctl::ServoRK4(arrays(kinds, parents, axes, placements, masses,
                                                levers, inertias, armature, gravity));
           }),
           py::arg("kinds"), py::arg("parents"), py::arg("axes"), py::arg("placements"),
           py::arg("masses"), py::arg("levers"), py::arg("inertias"), py::arg("armature"),
           py::arg("gravity"), "The velocity-servo plant's RK4 loop on a model_arrays model.")
      .def("velocity", &gjmctl::ServoRK4::velocity, py::arg("q"), py::arg("theta_dot"),
           "v = [−M_bb⁻¹ M_bj θ̇; θ̇] at q (zero momentum, eq. (2)).")
      .def("advance", &gjmctl::ServoRK4::advance, py::arg("q"), py::arg("theta_dot"),
           py::arg("command"), py::arg("time_constant"), py::arg("step"), py::arg("steps"),
           "``steps`` RKMK4 steps under the held rate command; returns (q, v) at the end.");
  module.def("damping_margin", &gjmctl::damping_margin, py::arg("reduced_inertia"),
             py::arg("gjm"), py::arg("damping"), py::arg("period"),
             "μ = T λ_max(H*⁻¹ Jᵀ K J) (gjmctl.control.task.sampled_damping_margin).");
  py::class_<PeriodDynamics>(module, "PeriodDynamics")
      .def(py::init([](std::vector<std::string> kinds, std::vector<int> parents,
                       std::vector<Eigen::Vector3d> axes, std::vector<Eigen::Matrix4d> placements,
                       std::vector<double> masses, std::vector<Eigen::Vector3d> levers,
                       std::vector<Eigen::Matrix3d> inertias, Eigen::VectorXd armature,
                       Eigen::Matrix<double, 6, 1> gravity, int frame_joint,
                       Eigen::Matrix4d frame_placement, std::vector<int> rows) {
             return new PeriodDynamics(arrays(kinds, parents, axes, placements, masses, levers,
                                              inertias, armature, gravity),
                                       frame_joint, frame_placement, std::move(rows));
           }),
           py::arg("kinds"), py::arg("parents"), py::arg("axes"), py::arg("placements"),
           py::arg("masses"), py::arg("levers"), py::arg("inertias"), py::arg("armature"),
           py::arg("gravity"), py::arg("frame_joint"), py::arg("frame_placement"),
           py::arg("rows"),
           "The model of gjmctl.native.model_arrays, its controlled frame (parent joint, "
           "placement) and task rows.")
      .def_property_readonly(
          "layout",
          [](const PeriodDynamics& self) {
            py::list slots;
            for (const gjmctl::Slot& slot : self.layout()) {
              const py::tuple shape = slot.vector ? py::tuple(py::make_tuple(slot.rows))
                                                  : py::tuple(py::make_tuple(slot.rows, slot.cols));
              slots.append(py::make_tuple(slot.name, slot.offset, shape));
            }
            return slots;
          },
          "(name, offset, shape) of each quantity in the output buffer (C order).")
      .def(
          "at",
          [](PeriodDynamics& self, const gjmctl::VectorRef& q, const gjmctl::VectorRef& v) {
            return views(self, [&](Eigen::Ref<Eigen::VectorXd> out) { self.at(q, v, out); });
          },
          py::arg("q"), py::arg("v"),
          "The quantities at (q, v): read-only views of one buffer, in the layout's order.")
      .def(
          "at_zero_momentum",
          [](PeriodDynamics& self, const gjmctl::VectorRef& q,
             const gjmctl::VectorRef& theta_dot) {
            return views(self,
                         [&](Eigen::Ref<Eigen::VectorXd> out) { self.at_zero_momentum(q, theta_dot, out); });
          },
          py::arg("q"), py::arg("theta_dot"),
          "The same at q with joint rates θ̇ and zero momentum (eq. (2)).");
}
