// The Pinocchio side of the compiled servo period (see servo_period.hpp).
//
// nonLinearEffects is called with the argument types libpinocchio_default
// instantiates (as in period_dynamics.cpp); the plant's steps are
// servo_rk4_step, the velocity-servo plant's own (plant_rk4.cpp).

#include "servo_period.hpp"

#include "model.hpp"
#include "servo_kinematics.hpp"

#include <pinocchio/algorithm/rnea.hpp>

#include <stdexcept>

namespace gjmctl {

struct ServoPeriod::Loop {
  Loop(const ModelArrays& arrays, double tau, double t1, int n, const StepControl& rule)
      : kinematics(arrays), time_constant(tau), fast_period(t1), substeps(n), control(rule) {
    if (!(tau >= 0.0)) throw std::invalid_argument("time_constant must be >= 0");
    if (!(t1 > 0.0)) throw std::invalid_argument("fast_period must be > 0");
    if (n < 1) throw std::invalid_argument("substeps must be at least 1");
    if (!(rule.max_step > 0.0) || (rule.adaptive && !(rule.tolerance > 0.0))) {
      throw std::invalid_argument("max_step and tolerance must be > 0");
    }
    count.proposal = rule.max_step;
  }

  /// c* = c_j − M_jb M_bb⁻¹ c_b (3) at the configuration ``kinematics`` is at and
  /// velocity v, with c(q, v) from RNEA at zero acceleration (the model's gravity,
  /// zero in space): the c* of gjmctl.dynamics.State (eq. (3), X = M_bb⁻¹ M_bj).
  VectorXd reduced_bias(const VectorXd& q, const VectorXd& v) {
    const pinocchio::Model& model = kinematics.model;
    const Eigen::Index n = model.nv - 6;
    const VectorXd& c = pinocchio::nonLinearEffects(model, kinematics.data, VectorRef(q),
                                                    VectorRef(v));
    const Eigen::Matrix<double, 6, 1> base = kinematics.base.solve(c.head<6>());
    return c.tail(n) - kinematics.data.M.topRightCorner(6, n).transpose() * base;
  }

  ZeroMomentum kinematics;
  double time_constant, fast_period;
  int substeps;
  StepControl control;  // the plant's step rule over each T1
  StepCount count;      // and its steps so far
};

ServoPeriod::ServoPeriod(const ModelArrays& arrays, double time_constant, double fast_period,
                         int substeps, const StepControl& control)
    : loop_(std::make_unique<Loop>(arrays, time_constant, fast_period, substeps, control)) {}

ServoPeriod::~ServoPeriod() = default;

StepCount ServoPeriod::steps() const { return loop_->count; }

ServoPeriodResult ServoPeriod::advance(const VectorRef& q0, const VectorRef& v0,
                                       const VectorRef& bias, const VectorRef& torque,
                                       const Eigen::Ref<const Eigen::MatrixXd>& inverse) {
  Loop& loop = *loop_;
  ZeroMomentum& kinematics = loop.kinematics;
  const Eigen::Index nv = kinematics.model.nv, n = nv - 6;
  check_size("q", q0.size(), kinematics.model.nq);
  check_size("v", v0.size(), nv);
  check_size("bias", bias.size(), n);
  check_size("torque", torque.size(), n);
  check_size("inverse rows", inverse.rows(), n);
  check_size("inverse columns", inverse.cols(), n);
  ServoPeriodResult out;
  VectorXd q = q0, v = v0, reduced_bias = bias;
  kinematics.at(q);
  for (int k1 = 0; k1 < loop.substeps; ++k1) {
    if (k1 > 0) {  // measured at (k1−1)T1; at kT the law's measurement gave c*
      v = kinematics.velocity(v.tail(n));
      reduced_bias = loop.reduced_bias(q, v);
    }
    // θ̇_d(k1) = θ̇(k1−1) − T1 H*⁻¹(k) {c*(k1−1) − τ(k)} (40)
    const VectorXd rate = v.tail(n) - loop.fast_period * (inverse * (reduced_bias - torque));
    if (k1 == 0) out.first_rate = rate;
    ServoResponse servo{rate, loop.time_constant, v.tail(n)};
    servo_interval(kinematics, q, servo, loop.fast_period, loop.control, loop.count);
    v.tail(n) = servo.start;
  }
  out.v = kinematics.velocity(v.tail(n));
  out.q = std::move(q);
  return out;
}

}  // namespace gjmctl
