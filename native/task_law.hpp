// gjmctl._native: the transpose-GJM law's arithmetic at one control instant,
// compiled (the reference is Python: gjmctl.control.transpose.TransposeLaw and
// gjmctl.control.tracking.TrackingLaw, which it is tested against).
//
//   τ_d(k) = J*ᵀ(k) {K_e(k) ē(k) − K_d(k) ξ(k)} − D θ̇(k),   ξ = J* θ̇       (18)
//
// with the pose errors e_L = p_T − p_E (8), E_A = A_T − A_E (13),
// e_A = ½ Σ_i n_E,i × n_T,i (16), saturated by (34)(35), the gains scheduled
// by the target's speed (38) (α = γ = 0: law (18)'s constant gains) and
// W(k) = k_L e_Lᵀe_L + ½ k_A E_AᵀE_A + θ̇ᵀH*θ̇ (22). Pure Eigen: no Pinocchio.

#pragma once

#include <Eigen/Core>

#include <vector>

namespace gjmctl {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// Which GJM rows are linear and angular, and the error components they control
/// (gjmctl.control.task.TaskSplit).
struct TaskSpace {
  std::vector<int> linear_rows, angular_rows;  ///< positions among the GJM's rows
  std::vector<int> linear_axes, angular_axes;  ///< components x = 0, y = 1, z = 2
};

/// The nominal gains, the saturations and the schedule of eq. (38).
struct TaskGains {
  double position_stiffness;   ///< k_L [N/m]
  double orientation_stiffness;  ///< k_A [N·m]
  MatrixXd linear_damping;     ///< K_L [N·s/m]
  MatrixXd angular_damping;    ///< K_A [N·m·s/rad]
  double position_limit;       ///< e_Lmax of (34) [m]; inf: none
  double orientation_limit;    ///< e_Amax of (35) [-]; inf: none
  double alpha_linear, alpha_angular;  ///< α_L, α_A of (38); 0 for law (18)
  double gamma_linear, gamma_angular;  ///< γ_L, γ_A of (38); 0 for law (18)
  double max_linear_speed, max_angular_speed;  ///< v_dmax, ω_dmax; 0: ρ = 0
  MatrixXd joint_damping;      ///< D (n × n) of §joint-damping; empty when off
};

/// The target at kT: A_T, p_T and the desired twist (v_d, ω_d) of (36)(37).
struct TaskTarget {
  Eigen::Matrix3d rotation;
  Eigen::Vector3d position, linear_velocity, angular_velocity;
};

/// The pose errors of a frame against a target (gjmctl.pose_error.pose_error), unsaturated.
struct PoseErrors {
  Eigen::Vector3d position_error;     ///< e_L = p_T − p_E (8) [m]
  Eigen::Matrix<double, 9, 1> axes_error;  ///< E_A = [n_T − n_E; s_T − s_E; a_T − a_E] (13) [-]
  Eigen::Vector3d orientation_error;  ///< e_A = ½ Σ_i n_E,i × n_T,i (16) [-]
};

/// e_L, E_A and e_A of the frame (A_E, p_E) against the target (A_T, p_T).
PoseErrors pose_errors(const Eigen::Matrix3d& frame_rotation, const Eigen::Vector3d& frame_position,
                       const Eigen::Matrix3d& target_rotation,
                       const Eigen::Vector3d& target_position);

/// What the law gives at one instant (the unsaturated errors, as recorded).
struct LawOutput : PoseErrors {
  VectorXd torque;  ///< τ_d [N·m]
  double lyapunov;  ///< W(k) with the scheduled k_L, k_A [J]
};

/// Law (18)/(38) on one task space with one set of gains.
class TaskLaw {
 public:
  /// Throws std::invalid_argument when the sizes disagree.
  TaskLaw(TaskSpace space, TaskGains gains);

  /// τ_d, e_L, e_A and W at the measured J*, θ̇, controlled-frame pose and H*.
  LawOutput command(const MatrixXd& gjm, const VectorXd& theta_dot,
                    const Eigen::Matrix3d& frame_rotation, const Eigen::Vector3d& frame_position,
                    const MatrixXd& reduced_inertia, const TaskTarget& target) const;

  /// μ = T λ_max(H*⁻¹(J*ᵀK_dJ* + D)) with the nominal damping (§damping-margin).
  double margin(const MatrixXd& reduced_inertia, const MatrixXd& gjm, double period) const;

 private:
  /// diag(K_L, K_A) scaled by (1 − γ ρ) each, in task-row order.
  MatrixXd damping(double linear_scale, double angular_scale) const;

  TaskSpace space_;
  TaskGains gains_;
  Eigen::Index rows_;
  MatrixXd nominal_damping_;  ///< diag(K_L, K_A) unscheduled: μ's damping
};

}  // namespace gjmctl
