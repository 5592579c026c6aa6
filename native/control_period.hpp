// gjmctl._native: one whole control period of a single robot, compiled: the
// step the simulation loop (gjmctl.sim.loop) takes at every kT, for the bundled
// transpose-type laws (gjmctl.sim.compiled_period chooses it; the loop's Python
// step is the reference it is tested against).
//
// At kT, from the plant's (q, v): the per-period dynamics (period_dynamics.hpp),
// law (18)/(38) (task_law.hpp), μ(k), the record row, then the plant to (k+1)T:
// its RKMK4 steps with the torque held (plant_rk4.hpp) or, on velocity servos,
// the two-rate conversion's period. Every piece is one of
// the module's own, called as the Python loop calls them; only the Python
// bookkeeping between them is gone.

#pragma once

#include "period_dynamics.hpp"
#include "plant_rk4.hpp"
#include "record_row.hpp"
#include "servo_period.hpp"
#include "task_law.hpp"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace gjmctl {

/// How a step ended.
enum class StepStatus : int {
  running = 0,    ///< the plant state is finite and its joint rates below the limit
  non_finite = 1,  ///< q or v at (k+1)T is not finite
  too_fast = 2,    ///< some |θ̇_i| at (k+1)T exceeds the divergence rate
};

/// The rotation matrix of the unit quaternion (x, y, z, w) at ``q[3:7]`` (pin.XYZQUATToSE3).
Eigen::Matrix3d attitude(const VectorXd& q);

/// Writes the channels of task_channels() in their order: θ̇ and τ_d(k); the plant's
/// commands (``torque_applied``, ``rate_command``) as NaN, for the plant to fill in; the
/// target; the controlled frame's pose and twist; its pose errors; W(k) and μ(k); the
/// momentum, CoM and kinetic energy (``state``).
void write_task_channels(RowWriter& write, const VectorXd& theta_dot, const VectorXd& torque,
                         const TaskTarget& target, const PeriodQuantities& state,
                         const PoseErrors& errors, double lyapunov, double margin);

/// How the plant's state (q, v) at (k+1)T ends step k: joint rates v[6:] above
/// ``diverged_rate`` [rad/s] or a non-finite value end the run (gjmctl.sim.divergence).
StepStatus status_of(const VectorXd& q, const VectorXd& v, double diverged_rate);

/// Law (18)/(38) of one robot from its measured (q, v): the pass, then the law.
class TaskController {
 public:
  /// ``frame_joint``, ``frame_placement``, ``rows``: as PeriodDynamics.
  TaskController(const ModelArrays& arrays, int frame_joint, const Eigen::Matrix4d& frame_placement,
                 std::vector<int> rows, TaskLaw law);

  /// The state at (q, v) and the law's output there (no input checks: the loop's).
  std::pair<PeriodQuantities, LawOutput> at(const VectorRef& q, const VectorRef& v,
                                            const TaskTarget& target);

  /// The law's output at (q, v), after the public state's checks (gjmctl.state_checks):
  /// sizes, finite values, a unit base quaternion, a finite kinetic energy
  /// where the rates are large. Throws std::invalid_argument naming the fault.
  LawOutput checked(const VectorRef& q, const VectorRef& v, const TaskTarget& target);

  /// μ(k) at a state of at() (§damping-margin).
  double margin(const PeriodQuantities& state, double period) const;

  int nq() const { return dynamics_.nq(); }
  int nv() const { return dynamics_.nv(); }

 private:
  PeriodDynamics dynamics_;
  TaskLaw law_;
};

/// Where one period [kT, (k+1)T) of the plant takes the state, and what the record keeps of it.
struct PeriodResult {
  VectorXd q, v;        ///< the state at (k+1)T
  VectorXd first_rate;  ///< the period's first rate command (velocity servos), else empty
};

/// A plant as the control period drives it: one period at a time, from the law's output.
class PeriodPlant {
 public:
  virtual ~PeriodPlant() = default;
  /// The plant over [kT, (k+1)T) from (q, v), measured as ``state``, with τ(k) = ``torque``.
  virtual PeriodResult advance(const VectorXd& q, const VectorXd& v,
                              const PeriodQuantities& state, const VectorXd& torque) = 0;
  /// Whether the joints receive the torque (recorded as applied) rather than rate commands.
  virtual bool holds_torque() const = 0;
  /// The plant's RKMK4 steps so far: accepted and rejected (step_control.hpp).
  virtual StepCount steps() const = 0;
};

/// The held-torque plant (gjmctl.plant.TorquePlant): each period of ``duration`` [s] in
/// RKMK4 steps chosen by ``control`` (step_control.hpp).
class HeldTorquePeriod : public PeriodPlant {
 public:
  HeldTorquePeriod(const ModelArrays& arrays, double duration, const StepControl& control);
  PeriodResult advance(const VectorXd& q, const VectorXd& v, const PeriodQuantities& state,
                      const VectorXd& torque) override;
  bool holds_torque() const override { return true; }
  StepCount steps() const override { return count_; }

 private:
  HeldTorqueRK4 rk4_;
  double duration_;
  StepControl control_;
  StepCount count_;
};

/// Velocity servos under the two-rate conversion (40) (gjmctl.plant.VelocityServoPlant
/// with gjmctl.control.TwoRateConverter): τ(k) and H*(k)⁻¹ held over the period's
/// n = T/T1 rate commands (servo_period.hpp).
class ServoTwoRatePeriod : public PeriodPlant {
 public:
  /// ``time_constant`` [s] of the servos (0: ideal); a period is ``substeps`` T1 =
  /// ``fast_period`` [s], each in RKMK4 steps chosen by ``control``.
  ServoTwoRatePeriod(const ModelArrays& arrays, double time_constant, double fast_period,
                     int substeps, const StepControl& control);
  PeriodResult advance(const VectorXd& q, const VectorXd& v, const PeriodQuantities& state,
                      const VectorXd& torque) override;
  bool holds_torque() const override { return false; }
  StepCount steps() const override { return servos_.steps(); }

 private:
  ServoPeriod servos_;
};

/// The control periods of one run: a robot, its law, its plant.
class ControlPeriod {
 public:
  /// ``frame_joint``, ``frame_placement``, ``rows``: as PeriodDynamics; ``period``
  /// T [s]; a joint rate above ``diverged_rate`` [rad/s] ends the run.
  ControlPeriod(const ModelArrays& arrays, int frame_joint, const Eigen::Matrix4d& frame_placement,
                std::vector<int> rows, TaskLaw law, std::shared_ptr<PeriodPlant> plant,
                double period, double diverged_rate);

  /// The record row's channels, in gjmctl.sim.system.RobotSystem.row's order.
  const std::vector<Column>& columns() const { return columns_; }
  Eigen::Index width() const;

  /// The plant state (q, v) of the next step.
  void set_state(const VectorRef& q, const VectorRef& v);
  const VectorXd& q() const { return q_; }
  const VectorXd& v() const { return v_; }

  /// Step k at time ``time``: writes the record row into ``row`` and, with
  /// ``advance``, moves the plant to (k+1)T (the last instant has no period).
  StepStatus step(double time, const TaskTarget& target, bool advance, Eigen::Ref<VectorXd> row);

  /// The plant's RKMK4 steps so far (accepted, rejected).
  StepCount plant_steps() const { return plant_->steps(); }

 private:
  TaskController controller_;
  std::shared_ptr<PeriodPlant> plant_;
  double period_, diverged_rate_;
  VectorXd q_, v_;
  std::vector<Column> columns_;
  Eigen::Index applied_offset_, rate_offset_;  ///< where the plant's commands go in a row
};

}  // namespace gjmctl
