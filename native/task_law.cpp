// The arithmetic of task_law.hpp, in the order gjmctl.control.transpose writes it.

#include "task_law.hpp"

#include "decompositions.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace gjmctl {

namespace {

/// ρ = min(speed / maximum, 1), 0 for a maximum of 0 (a target that never moves), (38).
double ratio(double speed, double maximum) {
  return maximum == 0.0 ? 0.0 : std::min(speed / maximum, 1.0);
}

/// x itself while ‖x‖ = √squared ≤ limit, else x scaled to length ``limit`` ((34)(35)).
template <class Vector>
Vector saturated(const Vector& x, double squared, double limit) {
  const double length = std::sqrt(squared);
  return length <= limit ? x : Vector(x * (limit / length));
}

void check_square(const MatrixXd& matrix, std::size_t size, const char* name) {
  if (matrix.rows() != static_cast<Eigen::Index>(size) || matrix.cols() != matrix.rows()) {
    throw std::invalid_argument(std::string(name) + " must be " + std::to_string(size) + " x " +
                                std::to_string(size));
  }
}

}  // namespace

PoseErrors pose_errors(const Eigen::Matrix3d& frame_rotation, const Eigen::Vector3d& frame_position,
                       const Eigen::Matrix3d& target_rotation,
                       const Eigen::Vector3d& target_position) {
  // e_L (8), E_A (13) (its nine entries column by column) and e_A (16) = ½ vee(A_T A_Eᵀ − ·ᵀ).
  PoseErrors out;
  out.position_error = target_position - frame_position;
  const Eigen::Matrix3d axes = target_rotation - frame_rotation;
  out.axes_error = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(axes.data());  // column by column
  const Eigen::Matrix3d turn = target_rotation * frame_rotation.transpose();
  out.orientation_error = 0.5 * Eigen::Vector3d(turn(2, 1) - turn(1, 2), turn(0, 2) - turn(2, 0),
                                                turn(1, 0) - turn(0, 1));
  return out;
}

TaskLaw::TaskLaw(TaskSpace space, TaskGains gains)
    : space_(std::move(space)),
      gains_(std::move(gains)),
      rows_(static_cast<Eigen::Index>(space_.linear_rows.size() + space_.angular_rows.size())) {
  if (space_.linear_axes.size() != space_.linear_rows.size() ||
      space_.angular_axes.size() != space_.angular_rows.size()) {
    throw std::invalid_argument("each task row needs one error axis");
  }
  for (int row : space_.linear_rows) {
    if (row < 0 || row >= rows_) throw std::invalid_argument("task rows out of range");
  }
  for (int row : space_.angular_rows) {
    if (row < 0 || row >= rows_) throw std::invalid_argument("task rows out of range");
  }
  check_square(gains_.linear_damping, space_.linear_rows.size(), "K_L");
  check_square(gains_.angular_damping, space_.angular_rows.size(), "K_A");
  nominal_damping_ = damping(1.0, 1.0);
}

MatrixXd TaskLaw::damping(double linear_scale, double angular_scale) const {
  MatrixXd matrix = MatrixXd::Zero(rows_, rows_);
  const auto& linear = space_.linear_rows;
  const auto& angular = space_.angular_rows;
  for (std::size_t i = 0; i < linear.size(); ++i) {
    for (std::size_t j = 0; j < linear.size(); ++j) {
      matrix(linear[i], linear[j]) = gains_.linear_damping(i, j) * linear_scale;
    }
  }
  for (std::size_t i = 0; i < angular.size(); ++i) {
    for (std::size_t j = 0; j < angular.size(); ++j) {
      matrix(angular[i], angular[j]) = gains_.angular_damping(i, j) * angular_scale;
    }
  }
  return matrix;
}

LawOutput TaskLaw::command(const MatrixXd& gjm, const VectorXd& theta_dot,
                           const Eigen::Matrix3d& frame_rotation,
                           const Eigen::Vector3d& frame_position,
                           const MatrixXd& reduced_inertia, const TaskTarget& target) const {
  // The gains of (38): stiffness up, damping down with the target's speed.
  const double rho_linear = ratio(std::sqrt(target.linear_velocity.squaredNorm()),
                                  gains_.max_linear_speed);
  const double rho_angular = ratio(std::sqrt(target.angular_velocity.squaredNorm()),
                                   gains_.max_angular_speed);
  const double kL = gains_.position_stiffness * (1.0 + gains_.alpha_linear * rho_linear);
  const double kA = gains_.orientation_stiffness * (1.0 + gains_.alpha_angular * rho_angular);

  LawOutput out;
  static_cast<PoseErrors&>(out) =
      pose_errors(frame_rotation, frame_position, target.rotation, target.position);

  // The task's components of e_L, saturated by (34); e_A saturated by ‖E_A‖ against
  // √2 e_Amax (35), then its task components.
  const auto& space = space_;
  VectorXd position(space.linear_axes.size());
  for (std::size_t i = 0; i < space.linear_axes.size(); ++i) {
    position(i) = out.position_error(space.linear_axes[i]);
  }
  const double position_squared = position.squaredNorm();
  const double axes_squared = out.axes_error.squaredNorm();
  const VectorXd linear = saturated(position, position_squared, gains_.position_limit);
  const Eigen::Vector3d angular = saturated<Eigen::Vector3d>(
      out.orientation_error, axes_squared, std::sqrt(2.0) * gains_.orientation_limit);

  // K_e ē − K_d ξ in task-row order, ξ = J* θ̇ (5)(6); τ = J*ᵀ(…) − D θ̇.
  VectorXd stiffness_term(rows_);
  for (std::size_t i = 0; i < space.linear_rows.size(); ++i) {
    stiffness_term(space.linear_rows[i]) = kL * linear(i);
  }
  for (std::size_t i = 0; i < space.angular_rows.size(); ++i) {
    stiffness_term(space.angular_rows[i]) = kA * angular(space.angular_axes[i]);
  }
  const VectorXd twist = gjm * theta_dot;
  const MatrixXd damping_now = damping(1.0 - gains_.gamma_linear * rho_linear,
                                       1.0 - gains_.gamma_angular * rho_angular);
  out.torque = gjm.transpose() * (stiffness_term - damping_now * twist);
  if (gains_.joint_damping.size() != 0) out.torque -= gains_.joint_damping * theta_dot;

  const double orientation = space.angular_rows.empty() ? 0.0 : axes_squared;
  out.lyapunov = kL * position_squared + 0.5 * kA * orientation +
                 theta_dot.dot(reduced_inertia * theta_dot);
  return out;
}

double TaskLaw::margin(const MatrixXd& reduced_inertia, const MatrixXd& gjm,
                       double period) const {
  const MatrixXd& nominal = nominal_damping_;
  if (gains_.joint_damping.size() == 0) {
    return damping_margin(reduced_inertia, gjm, nominal, period);
  }
  // J*ᵀK_dJ* + D = [J*; E]ᵀ blockdiag(K_d, D) [J*; E] (gjmctl.control.joint_damping).
  const Eigen::Index joints = gjm.cols();
  MatrixXd stacked(rows_ + joints, joints);
  stacked << gjm, MatrixXd::Identity(joints, joints);
  MatrixXd gains = MatrixXd::Zero(rows_ + joints, rows_ + joints);
  gains.topLeftCorner(rows_, rows_) = nominal;
  gains.bottomRightCorner(joints, joints) = gains_.joint_damping;
  return damping_margin(reduced_inertia, stacked, gains, period);
}

}  // namespace gjmctl
