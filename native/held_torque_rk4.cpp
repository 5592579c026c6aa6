// The Pinocchio side of gjmctl._rk4 (see held_torque_rk4.hpp).
//
// aba and integrate are called with exactly the argument types that the pin
// wheel's libpinocchio_default instantiates (Eigen::Ref<const VectorXd> for
// aba, VectorXd for integrate; PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION comes
// with the CMake target), and the model is rebuilt with Model::addJoint,
// also instantiated there: this file instantiates none of Pinocchio's
// algorithms itself, which keeps its compile short.

#include "held_torque_rk4.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/multibody/model.hpp>

#include <cstddef>
#include <stdexcept>

namespace gjmctl {

namespace {

void check_size(const char* name, Eigen::Index size, Eigen::Index expected) {
  if (size != expected) {
    throw std::invalid_argument(std::string(name) + " has " + std::to_string(size) +
                                " entries, expected " + std::to_string(expected));
  }
}

/// The joint of Pinocchio short name ``kind`` (``axis``: RevoluteUnaligned's).
pinocchio::JointModel joint_model(const std::string& kind, const Eigen::Vector3d& axis) {
  if (kind == "JointModelFreeFlyer") return pinocchio::JointModelFreeFlyer();
  if (kind == "JointModelRX") return pinocchio::JointModelRX();
  if (kind == "JointModelRY") return pinocchio::JointModelRY();
  if (kind == "JointModelRZ") return pinocchio::JointModelRZ();
  if (kind == "JointModelRevoluteUnaligned") return pinocchio::JointModelRevoluteUnaligned(axis);
  throw std::invalid_argument("joint type " + kind +
                              " is not supported (free-flyer and revolute joints only)");
}

/// Fill ``model`` (default-constructed) from ``arrays``; returns it.
const pinocchio::Model& build(pinocchio::Model& model, const ModelArrays& arrays) {
  const std::size_t n = arrays.kinds.size();
  if (arrays.parents.size() != n || arrays.axes.size() != n || arrays.placements.size() != n ||
      arrays.masses.size() != n || arrays.levers.size() != n || arrays.inertias.size() != n) {
    throw std::invalid_argument("the joint lists differ in length");
  }
  if (n == 0 || arrays.kinds[0] != "JointModelFreeFlyer") {
    throw std::invalid_argument("the model has no free-flyer base");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const int parent = arrays.parents[i];
    if (parent < 0 || static_cast<std::size_t>(parent) > i) {
      throw std::invalid_argument("every joint's parent must come before it");
    }
    const auto id = model.addJoint(
        static_cast<pinocchio::JointIndex>(parent), joint_model(arrays.kinds[i], arrays.axes[i]),
        pinocchio::SE3(arrays.placements[i]), "joint" + std::to_string(i + 1));
    // Assigned, not appended (appendBodyToJoint would recompute the lever as m·c/m).
    model.inertias[id] = pinocchio::Inertia(arrays.masses[i], arrays.levers[i],
                                            pinocchio::Symmetric3(arrays.inertias[i]));
  }
  check_size("armature", arrays.armature.size(), model.nv);
  model.armature = arrays.armature;
  model.gravity = pinocchio::Motion(arrays.gravity);
  return model;
}

}  // namespace

std::string pinocchio_version() { return PINOCCHIO_VERSION; }

struct HeldTorqueRK4::Dynamics {
  explicit Dynamics(const ModelArrays& arrays)
      : data(build(model, arrays)), force(VectorXd::Zero(model.nv)) {}

  /// Pinocchio's ABA, through the instantiation libpinocchio_default ships.
  const VectorXd& aba(const VectorRef& q, const VectorRef& v) {
    return pinocchio::aba(model, data, q, v, VectorRef(force), pinocchio::Convention::WORLD);
  }

  /// Pinocchio's integrate, through the instantiation libpinocchio_default ships.
  void integrate(const VectorXd& q, const VectorXd& dq, VectorXd& out) const {
    pinocchio::integrate(model, q, dq, out);
  }

  /// Check the sizes and hold the torque: force = [0; torque].
  void hold(const VectorRef& q, const VectorRef& v, const VectorRef& torque) {
    check_size("q", q.size(), model.nq);
    check_size("v", v.size(), model.nv);
    check_size("torque", torque.size(), model.nv - 6);
    force.tail(model.nv - 6) = torque;
  }

  pinocchio::Model model;  // filled by build() before data is made from it
  pinocchio::Data data;
  VectorXd force;  // generalized force [0; τ]: the base force-free
};

HeldTorqueRK4::HeldTorqueRK4(const ModelArrays& arrays)
    : dynamics_(std::make_unique<Dynamics>(arrays)) {}

HeldTorqueRK4::~HeldTorqueRK4() = default;

int HeldTorqueRK4::nq() const { return dynamics_->model.nq; }

int HeldTorqueRK4::nv() const { return dynamics_->model.nv; }

VectorXd HeldTorqueRK4::acceleration(const VectorRef& q, const VectorRef& v,
                                     const VectorRef& torque) {
  dynamics_->hold(q, v, torque);
  return dynamics_->aba(q, v);
}

std::pair<VectorXd, VectorXd> HeldTorqueRK4::advance(const VectorRef& q0, const VectorRef& v0,
                                                     const VectorRef& torque, double step,
                                                     int steps) {
  Dynamics& d = *dynamics_;
  d.hold(q0, v0, torque);
  if (steps < 1) throw std::invalid_argument("steps must be at least 1");
  const double half = 0.5 * step;
  const double sixth = step / 6.0;
  const Eigen::Index nv = d.model.nv;
  VectorXd q = q0, v = v0, stage(d.model.nq), dq(nv);
  VectorXd a1(nv), a2(nv), a3(nv), a4(nv), v2(nv), v3(nv), v4(nv);
  for (int i = 0; i < steps; ++i) {
    a1 = d.aba(q, v);
    v2 = v + half * a1;
    d.integrate(q, dq = half * v, stage);
    a2 = d.aba(stage, v2);
    v3 = v + half * a2;
    d.integrate(q, dq = half * v2, stage);
    a3 = d.aba(stage, v3);
    v4 = v + step * a3;
    d.integrate(q, dq = step * v3, stage);
    a4 = d.aba(stage, v4);
    d.integrate(q, dq = sixth * (v + 2.0 * v2 + 2.0 * v3 + v4), stage);
    q = stage;
    v = v + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  }
  return {q, v};
}

}  // namespace gjmctl
