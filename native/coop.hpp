// gjmctl._native: the cooperative system's per-robot models and its velocity-servo
// plant, compiled (optional: without them gjmctl.coop computes the same in Python,
// the reference they are tested against).
//
// Robot h's controller knows robot h's branch of the cooperative tree (its chain
// reversed, hand welded to a *massless* object root, base a free leaf) and its
// share A_h of the object (docs/theory.md#cooperative). From one CRBA on that
// branch come, at period T, its distributed GJM Jʰ (45)(46) and the reduced
// inertia H*ʰ of robot h plus its share (§share-reduced-inertia), and, with one
// RNEA more, at every T1 its share model Hʰ, cʰ, ζʰ (47) (gjmctl.coop.two_rate).
// From Python each is twenty or thirty small NumPy operations around one
// Pinocchio call; here each is one call.
//
// The plant (gjmctl.coop.plant.CoopVelocityServoPlant) integrates the whole tree
// with ideal joint velocity servos: the root (object) twist from the momentum
// balance M_rr ν_r = h_loc − M_rj θ̇, the momentum [P; L] driven by the external
// wrench on the object, by RKMK4 (gjmctl.integrator.lie_rk4_step).

#pragma once

#include "model_arrays.hpp"
#include "step_control.hpp"

#include <memory>
#include <tuple>
#include <utility>
#include <vector>

namespace gjmctl {

using Eigen::MatrixXd;
using Matrix3Ref = Eigen::Ref<const Eigen::Matrix3d>;
using Vector3Ref = Eigen::Ref<const Eigen::Vector3d>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// The object's motion as every robot measures it (A4), from the tree's (q, v).
struct ObjectMotion {
  Eigen::Matrix3d rotation;  ///< R, the object's attitude (the root's quaternion q[3:7])
  Vector6d twist;            ///< ξ_0 = [R v_loc; R ω_loc], world axes [m/s, rad/s]
};

/// R and ξ_0 at the tree's (q, v).
ObjectMotion object_motion(const VectorXd& q, const VectorXd& v);

/// Robot h's joint angles θʰ and rates θ̇ʰ, in its own order, from the tree's (q, v):
/// θ̇ʰ_i = v[v_indices_i] and θʰ_i = q[v_indices_i + 1] (revolute joints after the root).
std::pair<VectorXd, VectorXd> robot_joints(const std::vector<int>& v_indices,
                                           const VectorRef& q, const VectorRef& v);

/// Robot h's distributed GJM and reduced inertia at one measurement
/// (gjmctl.coop.distributed.DistributedGjm and DistributedLaw.reduced_inertia).
struct DistributedQuantities {
  MatrixXd gjm;              ///< Jʰ on the task rows (rows × n_h), eq. (46)
  MatrixXd full;             ///< Jʰ with all six rows (6 × n_h)
  MatrixXd h_tilde;          ///< H̃_hs = H_hs + A_h H_0s (6 × 6), eq. (45)
  MatrixXd h_hm;             ///< H_hm (6 × n_h), eq. (43), robot θ order
  double determinant;        ///< det Jʰ when square, else NaN
  double smallest_singular;  ///< σ_min(Jʰ) on the task rows
  MatrixXd reduced_inertia;  ///< H*ʰ of robot h plus its share (n_h × n_h)
};

/// Robot h's share model Hʰ ζ̇ʰ + cʰ = uʰ (47) at one measurement
/// (gjmctl.coop.two_rate.share_model): ζʰ = [ξ_0; θ̇ʰ].
struct ShareQuantities {
  MatrixXd inertia;  ///< Hʰ (6 + n_h square), symmetric positive definite
  VectorXd bias;     ///< cʰ (6 + n_h)
  VectorXd velocity; ///< ζʰ = [ξ_0 (world axes); θ̇ʰ (robot order)]
};

/// Robot h's branch and share: its distributed quantities and share model.
class ShareModel {
 public:
  /// Rebuild robot h's branch (root = massless object, joints θʰ reversed);
  /// ``share``: the diagonal of A_h; the object's mass m_0 [kg] and inertia
  /// I_0 about its CoM in object axes [kg·m²]; the point of interest's
  /// position in the object frame [m]; the task's twist rows.
  ShareModel(const ModelArrays& branch, const Vector6d& share, double object_mass,
             const Eigen::Matrix3d& object_inertia, const Eigen::Vector3d& poi,
             std::vector<int> rows);
  ~ShareModel();
  ShareModel(const ShareModel&) = delete;
  ShareModel& operator=(const ShareModel&) = delete;

  /// n_h, robot h's number of joints.
  int joints() const;

  /// Jʰ, H̃_hs, H_hm, det, σ_min and H*ʰ at the object pose (R, r_0) and θʰ.
  DistributedQuantities distributed(const Matrix3Ref& rotation, const Vector3Ref& position,
                                    const VectorRef& theta);

  /// Hʰ, cʰ, ζʰ at the object pose (R, r_0), its twist ξ_0 and robot h's joints.
  ShareQuantities share_model(const Matrix3Ref& rotation, const Vector3Ref& position,
                              const VectorRef& twist, const VectorRef& theta,
                              const VectorRef& theta_dot);

 private:
  struct Branch;  // the pinocchio::Model and Data, in coop.cpp
  std::unique_ptr<Branch> branch_;
};

/// RKMK4 of q̇ = q·ν(q, θ̇, [P; L]), d[P; L]/dt = [F; τ + r_0 × F] for the whole
/// cooperative tree with the joint rates θ̇ held (ideal velocity servos).
class CoopServoRK4 {
 public:
  explicit CoopServoRK4(const ModelArrays& tree);
  ~CoopServoRK4();
  CoopServoRK4(const CoopServoRK4&) = delete;
  CoopServoRK4& operator=(const CoopServoRK4&) = delete;

  /// [P; L] of the tree at (q, v): world axes, L about the inertial origin.
  Vector6d momentum(const VectorRef& q, const VectorRef& v);

  /// The tree's v with joint rates ``rates`` (tree order) and momentum [P; L].
  VectorXd velocity(const VectorRef& q, const VectorRef& rates, const Vector6d& momentum);

  /// ``steps`` RKMK4 steps of length ``step`` from (q, v) (its momentum the
  /// start's) under the held ``rates`` and the constant object ``wrench``
  /// [F; τ] (world axes, about the object CoM); returns (q, v) at the end.
  std::pair<VectorXd, VectorXd> advance(const VectorRef& q, const VectorRef& v,
                                        const VectorRef& rates, const Vector6d& wrench,
                                        double step, int steps);

  /// One hold interval of ``duration`` [s] under the held ``rates`` and ``wrench``, its
  /// steps chosen by ``control`` (step_control.hpp; the estimate covers q's algebra
  /// and [P; L]); ``count`` carries the proposal. Returns (q, v) at the end.
  std::pair<VectorXd, VectorXd> interval(const VectorRef& q, const VectorRef& v,
                                         const VectorRef& rates, const Vector6d& wrench,
                                         double duration, const StepControl& control,
                                         StepCount& count);

 private:
  struct Tree;  // the pinocchio::Model and Data, in coop.cpp
  std::unique_ptr<Tree> tree_;
};

/// Robot h's disturbance observer (50) and its share model at the last T1 instant
/// (gjmctl.coop.two_rate.ShareObserver).
struct ObserverState {
  Vector6d estimate;          ///< f̂ʰ [N, N·m], world axes, about the object CoM
  bool has_last = false;      ///< whether a share model was stored (not before the first T1)
  ShareQuantities last;       ///< Hʰ, cʰ, ζʰ at the previous T1 instant
};

/// One control period T of the cooperative loop on velocity servos: at each of
/// the n = T/T1 instants every robot's observer update (50) and rate command
/// (48) from its share model (47), then one T1 of the servo plant
/// (gjmctl.sim.loop._servo_period with the converters of gjmctl.coop.two_rate).
class CoopServoPeriod {
 public:
  /// ``tree``: the plant's tree; per robot h its branch, the diagonal of A_h,
  /// the tree v indices of θ̇ʰ (robot order; the q index of θʰ_i is its v index
  /// plus one) and H̄_0ʰ (49); the object, poi and task rows as for
  /// ShareModel; the observer's decay a = exp(−T1/T_f); n = T/T1; the plant's
  /// step rule over each T1.
  CoopServoPeriod(const ModelArrays& tree, const std::vector<ModelArrays>& branches,
                  const std::vector<Vector6d>& shares,
                  const std::vector<std::vector<int>>& v_indices,
                  const std::vector<Eigen::Matrix<double, 6, 6>>& nominal_inertias,
                  double object_mass, const Eigen::Matrix3d& object_inertia,
                  const Eigen::Vector3d& poi, std::vector<int> rows, double decay,
                  double fast_period, int substeps, const StepControl& control);
  ~CoopServoPeriod();

  /// The period from the tree's (q, v) at kT with each robot's held torque
  /// τ_dʰ(k) and observer ``observers`` (updated in place), under the object
  /// wrench. Returns (q, v) at (k+1)T, the first T1 rate commands (robot by
  /// robot, each in its θ order) and the estimates right after their update at kT.
  std::tuple<VectorXd, VectorXd, VectorXd, MatrixXd> run(const VectorRef& q, const VectorRef& v,
                                                         const std::vector<VectorXd>& torques,
                                                         std::vector<ObserverState>& observers,
                                                         const Vector6d& wrench);

  /// Every robot's observer update (50) at the tree's (q, v) alone: the run's last
  /// instant, which no period follows. Returns the estimates (m × 6) after it.
  MatrixXd observe(const VectorRef& q, const VectorRef& v, std::vector<ObserverState>& observers);

  /// The plant's RKMK4 steps so far: accepted and rejected.
  StepCount steps() const { return count_; }

 private:
  /// Robot h's share model (47) at the tree's (q, v): its measurement of the object
  /// (attitude R, twist ξ_0) and of its own joints.
  ShareQuantities measured_model(std::size_t h, const VectorXd& q, const VectorXd& v,
                                 const ObjectMotion& object);
  /// (50) on robot h's model residual over the last T1, from ``model`` at this instant
  /// (ShareObserver.observe); nothing before the first stored model.
  void update(std::size_t h, const ShareQuantities& model, ObserverState& observer) const;

  std::vector<std::unique_ptr<ShareModel>> models_;
  std::unique_ptr<CoopServoRK4> plant_;
  std::vector<std::vector<int>> v_indices_;
  std::vector<Eigen::Matrix<double, 6, 6>> nominal_;
  Vector6d mask_;
  double decay_, fast_period_;
  int substeps_;
  StepControl control_;
  StepCount count_;
  Eigen::Index n_;  // Σ n_h
};

/// Each robot's own single-robot configuration, velocity and momentum at a state of
/// the cooperative tree (gjmctl.coop.robot_views): what the record keeps per robot.
class RobotViews {
 public:
  /// ``tree``: the cooperative tree; per robot h its own model (base a free flyer:
  /// the robot's ``q = [p_B, quat_B, θ]``), the tree joint carrying its base body and
  /// the placement of its model's root in that joint's frame, and the tree v indices
  /// of θ̇ʰ (robot order).
  RobotViews(const ModelArrays& tree, const std::vector<ModelArrays>& robots,
             const std::vector<int>& base_joints,
             const std::vector<Eigen::Matrix4d>& base_placements,
             const std::vector<std::vector<int>>& v_indices);
  ~RobotViews();

  /// Per robot h at the tree's (q, v): its q, its v (base twist LOCAL) and its
  /// momentum [P; L] (world axes, L about the inertial origin), row h.
  std::tuple<std::vector<VectorXd>, std::vector<VectorXd>, MatrixXd> at(const VectorRef& q,
                                                                        const VectorRef& v);

  /// (nq, nv) of each robot's own model.
  std::vector<std::pair<int, int>> sizes() const;

 private:
  struct Models;  // the pinocchio::Models and Datas, in coop.cpp
  std::unique_ptr<Models> models_;
};

}  // namespace gjmctl

namespace pybind11 {
class module_;
}

namespace gjmctl {
/// Bind ShareModel, CoopServoRK4, CoopServoPeriod and RobotViews into ``module`` (coop_bindings.cpp).
void bind_coop(pybind11::module_& module);
}  // namespace gjmctl
