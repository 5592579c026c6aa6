// gjmctl._rk4: the held-torque plant's RK4 loop, compiled.
//
// The plant of record (gjmctl.plant.TorquePlant) integrates the full
// floating-base dynamics with classical RK4 on the configuration manifold,
// joint torques held, the base (the model's first, free-flyer joint: the
// first 6 entries of v) force-free.
// Written in Python, each RK4 step pays about 20 small NumPy operations
// around Pinocchio's four ABA calls; here the same step is one C++ loop over
// Pinocchio's own ABA (pinocchio::aba, WORLD convention, as pin.aba) and Lie
// group integration (pinocchio::integrate, as pin.integrate). Nothing in it
// is hand-written physics.
//
// The model arrives as the text that pin.Model.saveToString() writes, so this
// module owns its own pinocchio::Model and shares no C++ object with the
// Python bindings; gjmctl.plant checks at construction that its accelerations
// equal pin.aba's on the same model (a mismatch of Pinocchio versions between
// build and run would show there).

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/serialization.hpp>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace py = pybind11;
using Eigen::VectorXd;
using VectorRef = Eigen::Ref<const VectorXd>;

namespace {

void check_size(const char* name, Eigen::Index size, Eigen::Index expected) {
  if (size != expected) {
    throw std::invalid_argument(std::string(name) + " has " + std::to_string(size) +
                                " entries, expected " + std::to_string(expected));
  }
}

/// Classical RK4 of q̇ = v, v̇ = ABA(q, v, [0; τ]) with the joint torques τ held.
class HeldTorqueRK4 {
 public:
  explicit HeldTorqueRK4(const std::string& model_text) {
    model_.loadFromString(model_text);
    if (model_.nv < 6) throw std::invalid_argument("the model has no free-flyer base");
    data_ = pinocchio::Data(model_);
    force_ = VectorXd::Zero(model_.nv);
  }

  int nq() const { return model_.nq; }
  int nv() const { return model_.nv; }

  /// v̇ = ABA(q, v, [0; torque]).
  VectorXd acceleration(const VectorRef& q, const VectorRef& v, const VectorRef& torque) {
    hold(q, v, torque);
    return aba(q, v);
  }

  /// ``steps`` RK4 steps of length ``step`` from (q, v); the same stages, in
  /// the same order, as gjmctl.plant.rk4_step.
  std::pair<VectorXd, VectorXd> advance(const VectorRef& q0, const VectorRef& v0,
                                        const VectorRef& torque, double step, int steps) {
    hold(q0, v0, torque);
    if (steps < 1) throw std::invalid_argument("steps must be at least 1");
    const double half = 0.5 * step;
    const double sixth = step / 6.0;
    VectorXd q = q0, v = v0, stage(model_.nq);
    VectorXd a1(model_.nv), a2(model_.nv), a3(model_.nv), a4(model_.nv);
    VectorXd v2(model_.nv), v3(model_.nv), v4(model_.nv);
    for (int i = 0; i < steps; ++i) {
      a1 = aba(q, v);
      v2 = v + half * a1;
      pinocchio::integrate(model_, q, half * v, stage);
      a2 = aba(stage, v2);
      v3 = v + half * a2;
      pinocchio::integrate(model_, q, half * v2, stage);
      a3 = aba(stage, v3);
      v4 = v + step * a3;
      pinocchio::integrate(model_, q, step * v3, stage);
      a4 = aba(stage, v4);
      pinocchio::integrate(model_, q, sixth * (v + 2.0 * v2 + 2.0 * v3 + v4), stage);
      q = stage;
      v = v + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }
    return {q, v};
  }

 private:
  template <typename Q, typename V>
  const VectorXd& aba(const Q& q, const V& v) {
    return pinocchio::aba(model_, data_, q, v, force_, pinocchio::Convention::WORLD);
  }

  /// Check the sizes and hold the torque: force_ = [0; torque].
  void hold(const VectorRef& q, const VectorRef& v, const VectorRef& torque) {
    check_size("q", q.size(), model_.nq);
    check_size("v", v.size(), model_.nv);
    check_size("torque", torque.size(), model_.nv - 6);
    force_.tail(model_.nv - 6) = torque;
  }

  pinocchio::Model model_;
  pinocchio::Data data_;
  VectorXd force_;  // generalized force [0; τ]: the base force-free
};

}  // namespace

PYBIND11_MODULE(_rk4, module) {
  module.doc() = "Held-torque RK4 on Pinocchio's ABA, compiled (see gjmctl.plant).";
  module.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;
  py::class_<HeldTorqueRK4>(module, "HeldTorqueRK4")
      .def(py::init<const std::string&>(), py::arg("model_text"),
           "Load the model from the text of pin.Model.saveToString().")
      .def_property_readonly("nq", &HeldTorqueRK4::nq)
      .def_property_readonly("nv", &HeldTorqueRK4::nv)
      .def("acceleration", &HeldTorqueRK4::acceleration, py::arg("q"), py::arg("v"),
           py::arg("torque"), "v̇ = ABA(q, v, [0; torque]) [m/s², rad/s²].")
      .def("advance", &HeldTorqueRK4::advance, py::arg("q"), py::arg("v"), py::arg("torque"),
           py::arg("step"), py::arg("steps"),
           "``steps`` RK4 steps of ``step`` seconds with the joint torques held; returns (q, v).");
}
