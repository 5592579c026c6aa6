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

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gjmctl {

struct HeldTorqueRK4::Dynamics {
  explicit Dynamics(const ModelArrays& arrays)
      : data(build(model, arrays)), force(VectorXd::Zero(model.nv)) {
    for (int j = 1; j < model.njoints; ++j) {  // the one-coordinate (revolute) joints
      if (model.nqs[j] == 1) angles.emplace_back(model.idx_qs[j], model.idx_vs[j]);
    }
  }

  /// Pinocchio's ABA, through the instantiation libpinocchio_default ships.
  const VectorXd& aba(const VectorRef& q, const VectorRef& v) {
    return pinocchio::aba(model, data, q, v, VectorRef(force), pinocchio::Convention::WORLD);
  }

  /// Pinocchio's integrate, through the instantiation libpinocchio_default ships.
  void integrate(const VectorXd& q, const VectorXd& dq, VectorXd& out) const {
    pinocchio::integrate(model, q, dq, out);
  }

  /// One RKMK4 step of ``step`` [s] from (q, v), whose ABA is ``a1``, into (q_out, v_out)
  /// and a_out = ABA there (the next step's first stage): the arithmetic of
  /// HeldTorqueRK4::advance. Returns the local error estimate max(|K₄ − K₅|, h|a₄ − a₅|)/6.
  double pair(const VectorXd& q, const VectorXd& v, const VectorXd& a1, double step,
              VectorXd& q_out, VectorXd& v_out, VectorXd& a_out) {
    const double half = 0.5 * step;
    k1 = step * v;
    v2 = v + half * a1;
    integrate(q, theta = 0.5 * k1, stage);
    a2 = aba(stage, v2);
    k2 = step * algebra_rate(theta, v2);
    v3 = v + half * a2;
    integrate(q, theta = 0.5 * k2, stage);
    a3 = aba(stage, v3);
    k3 = step * algebra_rate(theta, v3);
    v4 = v + step * a3;
    integrate(q, theta = k3, stage);
    a4 = aba(stage, v4);
    k4 = step * algebra_rate(theta, v4);
    theta = (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
    integrate(q, theta, q_out);
    // Compensated (Kahan) sums: each step's increment adds to the joint angles and the
    // velocity with the rounding the previous steps lost carried in cq, cv.
    for (const auto& [iq, iv] : angles) {
      const double y = theta[iv] - cq[iv], t = q[iq] + y;
      cq_next[iv] = (t - q[iq]) - y;
      q_out[iq] = t;
    }
    rise = step / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4) - cv;
    v_out = v + rise;
    cv_next = (v_out - v) - rise;
    a_out = aba(q_out, v_out);
    k5 = step * algebra_rate(theta, v_out);
    return std::max((k4 - k5).cwiseAbs().maxCoeff() / 6.0,
                    step * (a4 - a_out).cwiseAbs().maxCoeff() / 6.0);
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
  VectorXd stage, theta, a2, a3, a4, v2, v3, v4, k1, k2, k3, k4, k5;  // pair()'s stages
  std::vector<std::pair<int, int>> angles;  // (q index, v index) of each revolute joint
  VectorXd cq, cv, cq_next, cv_next, rise;  // the compensated sums' lost rounding
  VectorXd last_q, last_v;                  // the last interval's end, where cq, cv hold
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

std::pair<VectorXd, VectorXd> HeldTorqueRK4::interval(const VectorRef& q0, const VectorRef& v0,
                                                      const VectorRef& torque, double duration,
                                                      const StepControl& control,
                                                      StepCount& count, StepEnds* ends) {
  if (!control.adaptive) {
    const int steps = equal_steps(duration, control.max_step);
    count.accepted += steps;
    if (ends == nullptr) return advance(q0, v0, torque, duration / steps, steps);
    std::pair<VectorXd, VectorXd> state{q0, v0};
    for (int i = 1; i <= steps; ++i) {  // the same steps, one at a time
      state = advance(state.first, state.second, torque, duration / steps, 1);
      ends->times.push_back(i * (duration / steps));
      ends->q.push_back(state.first);
      ends->v.push_back(state.second);
    }
    return state;
  }
  Dynamics& d = *dynamics_;
  d.hold(q0, v0, torque);
  d.stage.resize(d.model.nq);
  const Eigen::Index nv = d.model.nv;
  if (d.last_q.size() != q0.size() || d.last_q != q0 || d.last_v != v0) {
    d.cq = VectorXd::Zero(nv);  // not where the last interval ended: nothing carried
    d.cv = VectorXd::Zero(nv);
  }
  d.cq_next = d.cq;
  d.cv_next = d.cv;
  VectorXd q = q0, v = v0, a = d.aba(q, v), q_next(d.model.nq), v_next, a_next;
  step_interval(
      duration, control, count,
      [&](double step) { return d.pair(q, v, a, step, q_next, v_next, a_next); },
      [&](double time) {
        q.swap(q_next);
        v.swap(v_next);
        a.swap(a_next);
        d.cq.swap(d.cq_next);
        d.cv.swap(d.cv_next);
        d.cq_next = d.cq;
        if (ends != nullptr) {
          ends->times.push_back(time);
          ends->q.push_back(q);
          ends->v.push_back(v);
        }
      });
  d.last_q = q;
  d.last_v = v;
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

namespace {

/// One RKMK4 step of ``step`` [s] from q at ``time`` [s] into the interval (the servos'
/// θ̇ from its start), ``first`` the velocity at q: into ``q_out`` (the kinematics at it),
/// the clock ``time_out`` and ``last``, the velocity there. Returns the error estimate.
double servo_rk4_pair(ZeroMomentum& k, const VectorXd& q, const VectorXd& first,
                      const ServoResponse& servo, double time, double step, VectorXd& q_out,
                      double& time_out, VectorXd& last) {
  VectorXd stage(k.model.nq), theta;
  auto velocity = [&](const VectorXd& coordinates, double t) {
    pinocchio::integrate(k.model, q, coordinates, stage);
    k.at(stage);
    return k.velocity(servo.at(t));
  };
  // gjmctl.integrator.lie_rk4_pair with x = the clock (ẋ = 1), in its arithmetic.
  const VectorXd k1 = step * first;
  theta = 0.5 * k1;
  const VectorXd k2 = step * algebra_rate(theta, velocity(theta, time + 0.5 * step * 1.0));
  theta = 0.5 * k2;
  const VectorXd k3 = step * algebra_rate(theta, velocity(theta, time + 0.5 * step * 1.0));
  theta = k3;
  const VectorXd k4 = step * algebra_rate(theta, velocity(theta, time + step * 1.0));
  theta = (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
  pinocchio::integrate(k.model, q, theta, q_out);
  time_out = time + step / 6.0 * 6.0;
  k.at(q_out);
  last = k.velocity(servo.at(time_out));
  const VectorXd k5 = step * algebra_rate(theta, last);
  return (k4 - k5).cwiseAbs().maxCoeff() / 6.0;
}

}  // namespace

void servo_interval(ZeroMomentum& k, VectorXd& q, ServoResponse& servo, double duration,
                    const StepControl& control, StepCount& count) {
  if (!control.adaptive) {
    const int steps = equal_steps(duration, control.max_step);
    count.accepted += steps;
    for (int i = 0; i < steps; ++i) servo_rk4_step(k, q, servo, duration / steps);
    return;
  }
  double time = 0.0, time_next = 0.0;
  VectorXd first = k.velocity(servo.at(0.0)), q_next(k.model.nq), last;
  step_interval(
      duration, control, count,
      [&](double step) {
        return servo_rk4_pair(k, q, first, servo, time, step, q_next, time_next, last);
      },
      [&](double) {
        q.swap(q_next);
        first.swap(last);
        time = time_next;
      });
  servo.start = servo.at(time);  // the last try was the accepted one: k is at q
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

std::pair<VectorXd, VectorXd> ServoRK4::interval(const VectorRef& q0, const VectorRef& theta_dot,
                                                 const VectorRef& command, double time_constant,
                                                 double duration, const StepControl& control,
                                                 StepCount& count) {
  ZeroMomentum& k = *kinematics_;
  const Eigen::Index n = k.model.nv - 6;
  check_size("q", q0.size(), k.model.nq);
  check_size("theta_dot", theta_dot.size(), n);
  check_size("command", command.size(), n);
  if (!(time_constant >= 0.0)) throw std::invalid_argument("time_constant must be >= 0");
  VectorXd q = q0;
  ServoResponse servo{command, time_constant, theta_dot};
  k.at(q);
  servo_interval(k, q, servo, duration, control, count);
  return {q, k.velocity(servo.start)};
}

}  // namespace gjmctl
