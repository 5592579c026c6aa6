// gjmctl._native: one whole control period of the cooperative loop, compiled:
// the step the simulation loop (gjmctl.sim.loop) takes at every kT for M
// robots holding one object under their distributed laws (gjmctl.sim.coop_period
// chooses it; the loop's Python step is the reference it is tested against).
//
// At kT, from the plant's tree (q, v): the tree's state (period_dynamics.hpp:
// the point of interest's pose and twist, momentum, CoM), every robot's own
// q, v and momentum (RobotViews), each robot's measurement — the object's pose
// and twist (A4) and its own joints — and from it its distributed GJM Jʰ (46)
// and H*ʰ (ShareModel), law (18)/(38) with Jʰ in place of J* (TaskLaw) and
// μʰ(k); the record row; then the plant to (k+1)T: the tree's RKMK4 steps with
// the torques held, or on velocity servos the period of rate commands (48) and
// observer updates (50) (CoopServoPeriod). Every piece is the very object the
// Python step calls, handed over from Python; only the bookkeeping between
// them is gone.

#pragma once

#include "control_period.hpp"
#include "coop.hpp"

#include <memory>
#include <vector>

namespace gjmctl {

/// Robot h as its controller sees it: its model quantities, its law, where its joints are.
struct CoopRobot {
  std::shared_ptr<ShareModel> model;  ///< Jʰ (46) and H*ʰ (gjmctl.coop.share_pass)
  TaskLaw law;                        ///< its law (18)/(38) (DistributedLaw's kernel)
  std::vector<int> v_indices;         ///< tree v index of each θ̇ʰ_i (robot order); θʰ_i: +1 in q
};

/// Where one period [kT, (k+1)T) of the cooperative plant takes the tree, and what the
/// record keeps of it.
struct CoopPeriodResult {
  VectorXd q, v;        ///< the tree's state at (k+1)T
  VectorXd first_rate;  ///< the period's first rate commands (robot by robot), else empty
  MatrixXd estimates;   ///< the observers' f̂ʰ right after their update at kT (m × 6), else empty
};

/// A cooperative plant as the control period drives it, one period at a time.
class CoopPlant {
 public:
  virtual ~CoopPlant() = default;
  /// The period from the tree's (q, v) with each robot's τ_dʰ(k) (its own order) and
  /// their stack in the tree's joint order.
  virtual CoopPeriodResult advance(const VectorXd& q, const VectorXd& v,
                                  const std::vector<VectorXd>& torques,
                                  const VectorXd& stacked) = 0;
  /// Whether the joints receive the torques (recorded as applied) rather than rate commands.
  virtual bool holds_torque() const = 0;
  /// Whether the robots run disturbance observers (50): the record keeps f̂ʰ and fʰ.
  virtual bool observes() const { return false; }
  /// The observers' estimates at the run's last instant, which no period follows (m × 6).
  virtual MatrixXd last_estimates(const VectorXd& q, const VectorXd& v);
  /// The external wrench [F; τ] on the object (world axes, about its CoM) [N, N·m].
  virtual Vector6d object_wrench() const { return Vector6d::Zero(); }
  /// The plant's RKMK4 steps so far: accepted and rejected (step_control.hpp).
  virtual StepCount steps() const = 0;
};

/// The tree under held joint torques (gjmctl.coop.plant.CoopTorquePlant, no robot locked):
/// each period of ``duration`` [s] in steps chosen by ``control`` of the plant's own
/// compiled loop.
class CoopHeldTorque : public CoopPlant {
 public:
  CoopHeldTorque(std::shared_ptr<HeldTorqueRK4> loop, double duration,
                 const StepControl& control);
  CoopPeriodResult advance(const VectorXd& q, const VectorXd& v,
                          const std::vector<VectorXd>& torques, const VectorXd& stacked) override;
  bool holds_torque() const override { return true; }
  StepCount steps() const override { return count_; }

 private:
  std::shared_ptr<HeldTorqueRK4> loop_;
  double duration_;
  StepControl control_;
  StepCount count_;
};

/// The tree on velocity servos under the robots' two-rate conversion (48) and observers
/// (50) (gjmctl.coop.servo_period): its observers' state lives here during the run.
class CoopServoTwoRate : public CoopPlant {
 public:
  CoopServoTwoRate(std::shared_ptr<CoopServoPeriod> period, std::vector<ObserverState> observers,
                   const Vector6d& wrench);
  CoopPeriodResult advance(const VectorXd& q, const VectorXd& v,
                          const std::vector<VectorXd>& torques, const VectorXd& stacked) override;
  bool holds_torque() const override { return false; }
  bool observes() const override { return true; }
  MatrixXd last_estimates(const VectorXd& q, const VectorXd& v) override;
  Vector6d object_wrench() const override { return wrench_; }
  StepCount steps() const override { return period_->steps(); }

 private:
  std::shared_ptr<CoopServoPeriod> period_;
  std::vector<ObserverState> observers_;
  Vector6d wrench_;
};

/// The control periods of one cooperative run: the tree, its robots and laws, the plant.
class CoopPeriod {
 public:
  /// ``tree``: the tree's pass (controlled frame: the point of interest); ``views``: the
  /// robots' own states; ``robots``: robot h at index h; ``poi``: the point of interest in
  /// the object frame (homogeneous); ``shares``: row h the diagonal of A_h (m × 6);
  /// ``period`` T [s]; a joint rate above ``diverged_rate`` [rad/s] ends the run.
  CoopPeriod(std::shared_ptr<PeriodDynamics> tree, std::shared_ptr<RobotViews> views,
             std::vector<CoopRobot> robots, const Eigen::Matrix4d& poi, const MatrixXd& shares,
             std::shared_ptr<CoopPlant> plant, double period, double diverged_rate);

  /// The record row's channels, in gjmctl.sim.system.CoopRobotsSystem.row's order.
  const std::vector<Column>& columns() const { return columns_; }
  Eigen::Index width() const { return width_of(columns_); }

  /// The plant state (q, v) of the next step; the observed wrench starts afresh.
  void set_state(const VectorRef& q, const VectorRef& v);
  const VectorXd& q() const { return q_; }
  const VectorXd& v() const { return v_; }

  /// Step k at ``time``: writes the record row into ``row`` and, with ``advance``, moves
  /// the plant to (k+1)T. Robot h with ``broken[h]`` has gone limp: zero torque, no μ, and
  /// its W is left out of the sum.
  StepStatus step(double time, const TaskTarget& target, const std::vector<bool>& broken,
                  bool advance, Eigen::Ref<VectorXd> row);

  /// The plant's RKMK4 steps so far (accepted, rejected).
  StepCount plant_steps() const { return plant_->steps(); }

 private:
  /// fʰ of every robot over the period ending at ``time`` (docs/theory.md#observed-wrench),
  /// from their momenta [P; L] and the object's CoM ``centre`` at ``time``; NaN at the first.
  MatrixXd share_wrench(double time, const MatrixXd& momenta, const Eigen::Vector3d& centre);

  std::shared_ptr<PeriodDynamics> tree_;
  std::shared_ptr<RobotViews> views_;
  std::vector<CoopRobot> robots_;
  Eigen::Matrix3d poi_rotation_;
  Eigen::Vector3d poi_position_;
  MatrixXd shares_;
  std::shared_ptr<CoopPlant> plant_;
  double period_, diverged_rate_;
  VectorXd q_, v_;
  std::vector<Column> columns_;
  Eigen::Index applied_offset_, rate_offset_, observer_offset_;  ///< written after the plant
  bool has_last_ = false;  ///< the observed wrench's previous instant: time, momenta, centre
  double last_time_ = 0.0;
  MatrixXd last_momenta_;
  Eigen::Vector3d last_centre_;
};

}  // namespace gjmctl

namespace pybind11 {
class module_;
}

namespace gjmctl {
/// Bind CoopPeriod and its plants into ``module`` (coop_period_bindings.cpp).
void bind_coop_period(pybind11::module_& module);
}  // namespace gjmctl
