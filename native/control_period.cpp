// The control period of control_period.hpp: the loop's step, in its order.

#include "control_period.hpp"

#include "model_arrays.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace gjmctl {

namespace {

/// The row's channels for a robot of nq, nv (n = nv − 6 joints).
std::vector<Column> row_columns(Eigen::Index nq, Eigen::Index nv) {
  const Shapes state = {{"time", {}}, {"q", {nq}}, {"v", {nv}}};
  const Shapes measures = {
      {"gjm_determinant", {1}},
      {"gjm_min_singular", {1}},
      {"base_position", {3}},
      {"base_rotation", {3, 3}},
  };
  return columns_of(joined(joined(state, task_channels(nv - 6)), measures));
}

}  // namespace

/// The public state's tolerance on the base quaternion's norm (gjmctl.state_checks).
constexpr double quaternion_tolerance = 1e-9;
/// Joint rates [rad/s] above which the kinetic energy must be finite (gjmctl.state_checks).
constexpr double rate_checked = 1e3;

Eigen::Matrix3d attitude(const VectorXd& q) {
  return Eigen::Quaterniond(q(6), q(3), q(4), q(5)).toRotationMatrix();
}

void write_task_channels(RowWriter& write, const VectorXd& theta_dot, const VectorXd& torque,
                         const TaskTarget& target, const PeriodQuantities& state,
                         const PoseErrors& errors, double lyapunov, double margin) {
  write.matrix(theta_dot);
  write.matrix(torque);
  // Only the plant knows the rest of the row's commands: the last instant holds nothing,
  // a torque plant gives no rate and servos no applied torque.
  write.fill(2 * torque.size(), std::numeric_limits<double>::quiet_NaN());
  write.matrix(target.position);
  write.matrix(target.rotation);
  write.matrix(target.linear_velocity);
  write.matrix(target.angular_velocity);
  write.matrix(state.frame_position);
  write.matrix(state.frame_rotation);
  write.matrix(state.frame_twist);
  write.matrix(errors.position_error);
  write.matrix(errors.orientation_error);
  write.scalar(lyapunov);
  write.scalar(margin);
  write.matrix(state.momentum_linear);
  write.matrix(state.momentum_angular);
  write.matrix(state.center_of_mass);
  write.scalar(state.kinetic_energy);
}

StepStatus status_of(const VectorXd& q, const VectorXd& v, double diverged_rate) {
  if (!q.allFinite() || !v.allFinite()) return StepStatus::non_finite;
  if (v.tail(v.size() - 6).cwiseAbs().maxCoeff() > diverged_rate) return StepStatus::too_fast;
  return StepStatus::running;
}

TaskController::TaskController(const ModelArrays& arrays, int frame_joint,
                               const Eigen::Matrix4d& frame_placement, std::vector<int> rows,
                               TaskLaw law)
    : dynamics_(arrays, frame_joint, frame_placement, std::move(rows)),
      law_(std::move(law)) {}

std::pair<PeriodQuantities, LawOutput> TaskController::at(const VectorRef& q, const VectorRef& v,
                                                          const TaskTarget& target) {
  PeriodQuantities state = dynamics_.quantities(q, v);
  const VectorXd theta_dot = v.tail(nv() - 6);
  LawOutput out = law_.command(state.gjm, theta_dot, state.frame_rotation, state.frame_position,
                               state.reduced_inertia, target);
  return {std::move(state), std::move(out)};
}

LawOutput TaskController::checked(const VectorRef& q, const VectorRef& v,
                                  const TaskTarget& target) {
  check_size("q", q.size(), nq());
  check_size("v", v.size(), nv());
  if (!q.allFinite()) throw std::invalid_argument("q is not finite");
  if (!v.allFinite()) throw std::invalid_argument("v is not finite");
  if (!(std::abs(q.segment<4>(3).norm() - 1.0) <= quaternion_tolerance)) {
    throw std::invalid_argument("q[3:7] is not a unit quaternion");
  }
  auto [state, out] = at(q, v, target);
  if (v.tail(nv() - 6).cwiseAbs().maxCoeff() > rate_checked && !std::isfinite(state.kinetic_energy)) {
    throw std::invalid_argument("the kinetic energy is not finite");
  }
  return out;
}

double TaskController::margin(const PeriodQuantities& state, double period) const {
  return law_.margin(state.reduced_inertia, state.gjm, period);
}

HeldTorquePeriod::HeldTorquePeriod(const ModelArrays& arrays, double duration,
                                   const StepControl& control)
    : rk4_(arrays), duration_(duration), control_(control) {
  if (!(duration > 0.0) || !(control.max_step > 0.0) ||
      (control.adaptive && !(control.tolerance > 0.0))) {
    throw std::invalid_argument("the period, max_step and tolerance must be > 0");
  }
  count_.proposal = control.max_step;
}

PeriodResult HeldTorquePeriod::advance(const VectorXd& q, const VectorXd& v,
                                      const PeriodQuantities&, const VectorXd& torque) {
  auto [q_next, v_next] = rk4_.interval(q, v, torque, duration_, control_, count_);
  return {std::move(q_next), std::move(v_next), VectorXd()};
}

ServoTwoRatePeriod::ServoTwoRatePeriod(const ModelArrays& arrays, double time_constant,
                                       double fast_period, int substeps,
                                       const StepControl& control)
    : servos_(arrays, time_constant, fast_period, substeps, control) {}

PeriodResult ServoTwoRatePeriod::advance(const VectorXd& q, const VectorXd& v,
                                        const PeriodQuantities& state, const VectorXd& torque) {
  // H*(k) is held for the period's n rate commands: inverted once, as the converter does
  // (TwoRateConverter.command; symmetric positive definite, well conditioned).
  const Eigen::MatrixXd inverse = state.reduced_inertia.inverse();
  ServoPeriodResult out = servos_.advance(q, v, state.reduced_bias, torque, inverse);
  return {std::move(out.q), std::move(out.v), std::move(out.first_rate)};
}

ControlPeriod::ControlPeriod(const ModelArrays& arrays, int frame_joint,
                             const Eigen::Matrix4d& frame_placement, std::vector<int> rows,
                             TaskLaw law, std::shared_ptr<PeriodPlant> plant, double period,
                             double diverged_rate)
    : controller_(arrays, frame_joint, frame_placement, std::move(rows), std::move(law)),
      plant_(std::move(plant)),
      period_(period),
      diverged_rate_(diverged_rate),
      q_(VectorXd::Zero(controller_.nq())),
      v_(VectorXd::Zero(controller_.nv())),
      columns_(row_columns(controller_.nq(), controller_.nv())),
      applied_offset_(offset_of(columns_, "torque_applied")),
      rate_offset_(offset_of(columns_, "rate_command")) {
  if (!plant_) throw std::invalid_argument("the control period needs a plant");
}

Eigen::Index ControlPeriod::width() const { return width_of(columns_); }

void ControlPeriod::set_state(const VectorRef& q, const VectorRef& v) {
  check_size("q", q.size(), q_.size());
  check_size("v", v.size(), v_.size());
  q_ = q;
  v_ = v;
}

StepStatus ControlPeriod::step(double time, const TaskTarget& target, bool advance,
                               Eigen::Ref<VectorXd> row) {
  check_size("row", row.size(), width());
  const Eigen::Index n = v_.size() - 6;
  const auto [state, out] = controller_.at(q_, v_, target);
  const double margin = controller_.margin(state, period_);

  RowWriter write(row.data());
  write.scalar(time);
  write.matrix(q_);
  write.matrix(v_);
  write_task_channels(write, v_.tail(n), out.torque, target, state, out, out.lyapunov, margin);
  write.scalar(state.determinant);
  write.scalar(state.singular_values(state.singular_values.size() - 1));
  write.matrix(q_.head<3>());
  write.matrix(attitude(q_));  // the base's

  if (!advance) return StepStatus::running;
  PeriodResult moved = plant_->advance(q_, v_, state, out.torque);
  if (plant_->holds_torque()) {  // held over [kT, (k+1)T)
    Eigen::Map<VectorXd>(row.data() + applied_offset_, n) = out.torque;
  } else {  // the servos received rate commands, the first recorded
    Eigen::Map<VectorXd>(row.data() + rate_offset_, n) = moved.first_rate;
  }
  q_ = std::move(moved.q);
  v_ = std::move(moved.v);
  return status_of(q_, v_, diverged_rate_);
}

}  // namespace gjmctl
