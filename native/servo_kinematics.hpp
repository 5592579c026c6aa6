// The velocity-servo plant's kinematics and its RKMK4 step, shared by
// ServoRK4 (plant_rk4.cpp: the plant alone) and ServoPeriod (servo_period.cpp:
// a whole control period with the two-rate conversion (40)). Pinocchio
// translation units only (module.cpp sees plant_rk4.hpp and servo_period.hpp).
//
// With the joints on velocity servos and zero momentum (eq. (2)) the base
// twist follows from the joint rates, v = [−M_bb⁻¹ M_bj θ̇; θ̇], so the plant
// integrates q̇ = q·v(q, θ̇(t)) alone. Each evaluation at a new configuration
// costs one CRBA: ZeroMomentum keeps M(q) and the factor of M_bb until the
// next, so that whoever needs them at the same q (the next step's first
// stage, the velocity returned, c* of eq. (40)) reuses them: two CRBAs a T1
// fewer, 5–10 % of a planar_tracking_velocity period (docs/performance.md).

#pragma once

#include "model_arrays.hpp"
#include "step_control.hpp"

#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include <Eigen/Cholesky>

namespace gjmctl {

/// The zero-momentum velocity of a free-flyer-rooted model, one configuration at a time.
struct ZeroMomentum {
  /// Rebuild the model (free-flyer root, free-flyer and revolute joints).
  explicit ZeroMomentum(const ModelArrays& arrays);

  /// Move to configuration ``q``: one CRBA (WORLD convention; the upper
  /// triangle of M) and the Cholesky factor of the spatial inertia M_bb.
  void at(const VectorXd& q);

  /// v = [−M_bb⁻¹ M_bj θ̇; θ̇] at the configuration of the last at() (eq. (2)).
  VectorXd velocity(const VectorXd& theta_dot) const;

  pinocchio::Model model;  // filled by build() before data is made from it
  pinocchio::Data data;    // data.M: M at the last at()
  Eigen::LLT<Eigen::Matrix<double, 6, 6>> base;  // M_bb = L Lᵀ at the last at()
};

/// θ̇(t) of the servos under a held rate command c: c + (θ̇(0) − c) e^(−t/τ) for a
/// time constant τ > 0, c for an ideal servo (τ = 0); t from the start of a step.
struct ServoResponse {
  VectorXd command;      ///< c [rad/s], held
  double time_constant;  ///< τ [s], ≥ 0
  VectorXd start;        ///< θ̇ at the start of the current step [rad/s]

  /// θ̇ a time ``t`` [s] into the current step.
  VectorXd at(double t) const;
};

/// One RKMK4 step of length ``step`` [s] of q̇ = q·v(q, θ̇(t)): the stages of
/// gjmctl.integrator.lie_rk4_step with θ̇(t) at each stage's time (defined in
/// plant_rk4.cpp, beside the bracket terms it shares with the held-torque
/// step). ``kinematics`` must be at ``q`` on entry; on return ``q`` is the new
/// configuration, ``kinematics`` is at it and ``servo.start`` is θ̇ at the end
/// of the step. Four CRBAs: one for each of stages 2–4 and one at the new q.
void servo_rk4_step(ZeroMomentum& kinematics, VectorXd& q, ServoResponse& servo, double step);

/// One hold interval of ``duration`` [s] of q̇ = q·v(q, θ̇(t)) under the held command, its
/// steps chosen by ``control`` (step_control.hpp): fixed, servo_rk4_step; error-controlled,
/// the same stages with the time from the interval's start and the embedded estimate
/// (K₄ − K₅)/6 (gjmctl.integrator.lie_rk4_pair; K₅ costs no CRBA: the step's end is
/// evaluated anyway). ``kinematics`` at ``q`` on entry and on return; ``servo.start``
/// becomes θ̇ at the interval's end.
void servo_interval(ZeroMomentum& kinematics, VectorXd& q, ServoResponse& servo, double duration,
                    const StepControl& control, StepCount& count);

}  // namespace gjmctl
