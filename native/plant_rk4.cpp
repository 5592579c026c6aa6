// The Pinocchio side of the plants' RK4 loops (see plant_rk4.hpp), and the
// velocity-servo plant's kinematics and step (servo_kinematics.hpp), which
// ServoRK4 shares with ServoPeriod.
//
// aba and integrate are called with exactly the argument types that the pin
// wheel's libpinocchio_default instantiates (Eigen::Ref<const VectorXd> for
// aba, VectorXd for integrate; PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION comes
// with the CMake target): this file instantiates none of Pinocchio's
// algorithms itself, which keeps its compile short.

#include "plant_rk4.hpp"
#include "model.hpp"
#include "servo_kinematics.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>

#include <Eigen/Cholesky>

#include <cmath>
#include <stdexcept>

namespace gjmctl {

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
  const Eigen::Index nv = d.model.nv;
  VectorXd q = q0, v = v0, stage(d.model.nq), theta(nv);
  VectorXd a1(nv), a2(nv), a3(nv), a4(nv), v2(nv), v3(nv), v4(nv), k1(nv), k2(nv), k3(nv), k4(nv);
  // RKMK4, the steps of gjmctl.integrator.lie_rk4_step with ξ = v, ẋ = v̇ = ABA.
  for (int i = 0; i < steps; ++i) {
    a1 = d.aba(q, v);
    k1 = step * v;
    v2 = v + half * a1;
    d.integrate(q, theta = 0.5 * k1, stage);
    a2 = d.aba(stage, v2);
    k2 = step * algebra_rate(theta, v2);
    v3 = v + half * a2;
    d.integrate(q, theta = 0.5 * k2, stage);
    a3 = d.aba(stage, v3);
    k3 = step * algebra_rate(theta, v3);
    v4 = v + step * a3;
    d.integrate(q, theta = k3, stage);
    a4 = d.aba(stage, v4);
    k4 = step * algebra_rate(theta, v4);
    d.integrate(q, theta = (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0, stage);
    q = stage;
    v = v + step / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  }
  return {q, v};
}

// --- the velocity-servo plant (servo_kinematics.hpp) ---

ZeroMomentum::ZeroMomentum(const ModelArrays& arrays) : data(build(model, arrays)) {}

void ZeroMomentum::at(const VectorXd& q) {
  pinocchio::crba(model, data, VectorRef(q), pinocchio::Convention::WORLD);
  base.compute(data.M.topLeftCorner<6, 6>().selfadjointView<Eigen::Upper>());
}

VectorXd ZeroMomentum::velocity(const VectorXd& theta_dot) const {
  const Eigen::Index n = model.nv - 6;
  VectorXd v(model.nv);
  v.head(6) = -base.solve(data.M.topRightCorner(6, n) * theta_dot);
  v.tail(n) = theta_dot;
  return v;
}

VectorXd ServoResponse::at(double t) const {
  if (time_constant == 0.0) return command;
  return command + (start - command) * std::exp(-t / time_constant);
}

void servo_rk4_step(ZeroMomentum& k, VectorXd& q, ServoResponse& servo, double step) {
  VectorXd stage(k.model.nq), theta;
  // The velocity at q ∘ exp(Θ) with the servos' rates a time t into the step.
  auto velocity = [&](const VectorXd& coordinates, double t) {
    pinocchio::integrate(k.model, q, coordinates, stage);
    k.at(stage);
    return k.velocity(servo.at(t));
  };
  // RKMK4, the steps of gjmctl.integrator.lie_rk4_step with ξ = v(q, θ̇(t)).
  const VectorXd k1 = step * k.velocity(servo.at(0.0));
  theta = 0.5 * k1;
  const VectorXd k2 = step * algebra_rate(theta, velocity(theta, 0.5 * step));
  theta = 0.5 * k2;
  const VectorXd k3 = step * algebra_rate(theta, velocity(theta, 0.5 * step));
  theta = k3;
  const VectorXd k4 = step * algebra_rate(theta, velocity(theta, step));
  pinocchio::integrate(k.model, q, VectorXd((k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0), stage);
  q = stage;
  k.at(q);
  servo.start = servo.at(step);
}

// The plant's model and scratch data: the shared kinematics, under the name plant_rk4.hpp gives.
struct ServoRK4::Kinematics : ZeroMomentum {
  using ZeroMomentum::ZeroMomentum;
};

ServoRK4::ServoRK4(const ModelArrays& arrays)
    : kinematics_(std::make_unique<Kinematics>(arrays)) {}

ServoRK4::~ServoRK4() = default;

VectorXd ServoRK4::velocity(const VectorRef& q, const VectorRef& theta_dot) {
  ZeroMomentum& k = *kinematics_;
  check_size("q", q.size(), k.model.nq);
  check_size("theta_dot", theta_dot.size(), k.model.nv - 6);
  k.at(q);
  return k.velocity(theta_dot);
}

std::pair<VectorXd, VectorXd> ServoRK4::advance(const VectorRef& q0, const VectorRef& theta_dot,
                                                const VectorRef& command, double time_constant,
                                                double step, int steps) {
  ZeroMomentum& k = *kinematics_;
  const Eigen::Index n = k.model.nv - 6;
  check_size("q", q0.size(), k.model.nq);
  check_size("theta_dot", theta_dot.size(), n);
  check_size("command", command.size(), n);
  if (steps < 1) throw std::invalid_argument("steps must be at least 1");
  if (!(time_constant >= 0.0)) throw std::invalid_argument("time_constant must be >= 0");
  VectorXd q = q0;
  ServoResponse servo{command, time_constant, theta_dot};
  k.at(q);
  for (int i = 0; i < steps; ++i) servo_rk4_step(k, q, servo, step);
  return {q, k.velocity(servo.start)};
}

}  // namespace gjmctl
