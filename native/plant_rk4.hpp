// gjmctl._native: the plants' RK4 loops, compiled (optional: without them
// gjmctl.plant runs the same steps in Python, gjmctl.integrator.lie_rk4_step).
//
// The plant of record (gjmctl.plant.TorquePlant) integrates the full
// floating-base dynamics with the Runge–Kutta–Munthe-Kaas method RKMK4
// (gjmctl.integrator: fourth order in the base pose as in the joints), joint
// torques held, the base (the model's first, free-flyer joint: the first 6
// entries of v) force-free. Written in Python, each step pays about 30 small
// NumPy operations around Pinocchio's four ABA calls; here the same step is
// one C++ loop over Pinocchio's own ABA (pinocchio::aba, WORLD convention, as
// pin.aba), Lie group integration (pinocchio::integrate, as pin.integrate)
// and twist cross products (Motion::cross). Nothing in it is hand-written
// physics.

#pragma once

#include "model_arrays.hpp"
#include "step_control.hpp"

#include <memory>
#include <utility>
#include <vector>

namespace gjmctl {

/// Each accepted step's end over a hold interval (for the dense output, gjmctl.dense).
struct StepEnds {
  std::vector<double> times;  ///< from the interval's start [s]
  std::vector<VectorXd> q, v;
};

/// RKMK4 of q̇ = q·v, v̇ = ABA(q, v, [0; τ]) with the joint torques τ held.
class HeldTorqueRK4 {
 public:
  /// Rebuild the model (free-flyer root, free-flyer and revolute joints).
  explicit HeldTorqueRK4(const ModelArrays& arrays);
  ~HeldTorqueRK4();
  HeldTorqueRK4(const HeldTorqueRK4&) = delete;
  HeldTorqueRK4& operator=(const HeldTorqueRK4&) = delete;

  int nq() const;
  int nv() const;

  /// v̇ = ABA(q, v, [0; torque]).
  VectorXd acceleration(const VectorRef& q, const VectorRef& v, const VectorRef& torque);

  /// ``steps`` RKMK4 steps of length ``step`` from (q, v); the same stages, in
  /// the same order, as gjmctl.integrator.lie_rk4_step.
  std::pair<VectorXd, VectorXd> advance(const VectorRef& q, const VectorRef& v,
                                        const VectorRef& torque, double step, int steps);

  /// One hold interval of ``duration`` [s] from (q, v) with ``torque`` held, its steps
  /// chosen by ``control`` (step_control.hpp; the error estimate is the embedded
  /// third-order solution, gjmctl.integrator.lie_rk4_pair); ``count`` carries the
  /// proposal in and out. With ``ends``, each accepted step's end is appended to it.
  std::pair<VectorXd, VectorXd> interval(const VectorRef& q, const VectorRef& v,
                                         const VectorRef& torque, double duration,
                                         const StepControl& control, StepCount& count,
                                         StepEnds* ends = nullptr);

 private:
  struct Dynamics;  // the pinocchio::Model and Data, in plant_rk4.cpp
  std::unique_ptr<Dynamics> dynamics_;
};

/// RKMK4 of q̇ = q·v(q, θ̇(t)) with v = [−M_bb⁻¹ M_bj θ̇; θ̇] (zero momentum, eq. (2)):
/// joints on velocity servos (gjmctl.plant.VelocityServoPlant). Under a held
/// command c, θ̇(t) = c + (θ̇(0) − c) e^(−t/τ) for a time constant τ > 0, c for
/// an ideal servo (τ = 0), evaluated at each stage's time.
class ServoRK4 {
 public:
  explicit ServoRK4(const ModelArrays& arrays);
  ~ServoRK4();
  ServoRK4(const ServoRK4&) = delete;
  ServoRK4& operator=(const ServoRK4&) = delete;

  /// v = [−M_bb⁻¹ M_bj θ̇; θ̇] at q.
  VectorXd velocity(const VectorRef& q, const VectorRef& theta_dot);

  /// ``steps`` RKMK4 steps of length ``step`` from q with the joint rates
  /// ``theta_dot`` at the start; returns (q, v) at the end.
  std::pair<VectorXd, VectorXd> advance(const VectorRef& q, const VectorRef& theta_dot,
                                        const VectorRef& command, double time_constant,
                                        double step, int steps);

  /// One hold interval of ``duration`` [s] under the held command, its steps chosen by
  /// ``control`` (servo_kinematics.hpp, servo_interval); ``count`` carries the proposal.
  std::pair<VectorXd, VectorXd> interval(const VectorRef& q, const VectorRef& theta_dot,
                                         const VectorRef& command, double time_constant,
                                         double duration, const StepControl& control,
                                         StepCount& count);

 private:
  struct Kinematics;  // the pinocchio::Model and Data, in plant_rk4.cpp
  std::unique_ptr<Kinematics> kinematics_;
};

}  // namespace gjmctl
