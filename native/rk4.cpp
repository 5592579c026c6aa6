// gjmctl._rk4: the held-torque plant's RK4 loop, compiled.
//
// The plant of record (gjmctl.plant.TorquePlant) integrates the full
// floating-base dynamics with classical RK4 on the configuration manifold.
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

/// Classical RK4 of q̇ = v, v̇ = ABA(q, v, f) with the generalized force f held.
class HeldForceRK4 {
 public:
  explicit HeldForceRK4(const std::string& model_text) {
    model_.loadFromString(model_text);
    data_ = pinocchio::Data(model_);
  }

  int nq() const { return model_.nq; }
  int nv() const { return model_.nv; }

  /// v̇ = ABA(q, v, force).
  VectorXd acceleration(const VectorRef& q, const VectorRef& v, const VectorRef& force) {
    check(q, v, force);
    return pinocchio::aba(model_, data_, q, v, force, pinocchio::Convention::WORLD);
  }

  /// ``steps`` RK4 steps of length ``step`` from (q, v); the same stages, in
  /// the same order, as gjmctl.plant.rk4_step.
  std::pair<VectorXd, VectorXd> advance(const VectorRef& q0, const VectorRef& v0,
                                        const VectorRef& force, double step, int steps) {
    check(q0, v0, force);
    if (steps < 1) throw std::invalid_argument("steps must be at least 1");
    const double half = 0.5 * step;
    const double sixth = step / 6.0;
    VectorXd q = q0, v = v0, stage(model_.nq);
    VectorXd a1(model_.nv), a2(model_.nv), a3(model_.nv), a4(model_.nv);
    VectorXd v2(model_.nv), v3(model_.nv), v4(model_.nv);
    for (int i = 0; i < steps; ++i) {
      a1 = aba(q, v, force);
      v2 = v + half * a1;
      pinocchio::integrate(model_, q, half * v, stage);
      a2 = aba(stage, v2, force);
      v3 = v + half * a2;
      pinocchio::integrate(model_, q, half * v2, stage);
      a3 = aba(stage, v3, force);
      v4 = v + step * a3;
      pinocchio::integrate(model_, q, step * v3, stage);
      a4 = aba(stage, v4, force);
      pinocchio::integrate(model_, q, sixth * (v + 2.0 * v2 + 2.0 * v3 + v4), stage);
      q = stage;
      v = v + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }
    return {q, v};
  }

 private:
  const VectorXd& aba(const VectorXd& q, const VectorXd& v, const VectorRef& force) {
    return pinocchio::aba(model_, data_, q, v, force, pinocchio::Convention::WORLD);
  }

  void check(const VectorRef& q, const VectorRef& v, const VectorRef& force) const {
    check_size("q", q.size(), model_.nq);
    check_size("v", v.size(), model_.nv);
    check_size("force", force.size(), model_.nv);
  }

  pinocchio::Model model_;
  pinocchio::Data data_;
};

}  // namespace

PYBIND11_MODULE(_rk4, module) {
  module.doc() = "Held-force RK4 on Pinocchio's ABA, compiled (see gjmctl.plant).";
  module.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;
  py::class_<HeldForceRK4>(module, "HeldForceRK4")
      .def(py::init<const std::string&>(), py::arg("model_text"),
           "Load the model from the text of pin.Model.saveToString().")
      .def_property_readonly("nq", &HeldForceRK4::nq)
      .def_property_readonly("nv", &HeldForceRK4::nv)
      .def("acceleration", &HeldForceRK4::acceleration, py::arg("q"), py::arg("v"),
           py::arg("force"), "v̇ = ABA(q, v, force).")
      .def("advance", &HeldForceRK4::advance, py::arg("q"), py::arg("v"), py::arg("force"),
           py::arg("step"), py::arg("steps"),
           "``steps`` RK4 steps of ``step`` seconds with ``force`` held; returns (q, v).");
}
