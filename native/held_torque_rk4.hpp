// gjmctl._rk4: the held-torque plant's RK4 loop, compiled (optional: without
// it gjmctl.plant runs the same steps in Python, gjmctl.plant.rk4_step).
//
// The plant of record (gjmctl.plant.TorquePlant) integrates the full
// floating-base dynamics with classical RK4 on the configuration manifold,
// joint torques held, the base (the model's first, free-flyer joint: the
// first 6 entries of v) force-free. Written in Python, each RK4 step pays
// about 20 small NumPy operations around Pinocchio's four ABA calls; here the
// same step is one C++ loop over Pinocchio's own ABA (pinocchio::aba, WORLD
// convention, as pin.aba) and Lie group integration (pinocchio::integrate, as
// pin.integrate). Nothing in it is hand-written physics.
//
// This header names no Pinocchio type, so that the two translation units,
// held_torque_rk4.cpp (Pinocchio) and module.cpp (pybind11), compile in
// parallel, each with only its own library's headers.

#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace gjmctl {

using Eigen::VectorXd;
using VectorRef = Eigen::Ref<const VectorXd>;

/// Joints 1.. of a Pinocchio model (joint 0 is the universe), entry i of each
/// list for joint i + 1: what gjmctl.plant.model_arrays reads off a pin.Model.
struct ModelArrays {
  std::vector<std::string> kinds;            ///< joint.shortname(), e.g. "JointModelRZ"
  std::vector<int> parents;                  ///< model.parents
  std::vector<Eigen::Vector3d> axes;         ///< axis of a JointModelRevoluteUnaligned
  std::vector<Eigen::Matrix4d> placements;   ///< model.jointPlacements, homogeneous
  std::vector<double> masses;                ///< model.inertias: mass [kg]
  std::vector<Eigen::Vector3d> levers;       ///< centre of mass in the joint frame [m]
  std::vector<Eigen::Matrix3d> inertias;     ///< rotational inertia about it [kg·m²]
  VectorXd armature;                         ///< model.armature, shape (nv,)
  Eigen::Matrix<double, 6, 1> gravity;       ///< model.gravity, linear then angular
};

/// The Pinocchio version the module was compiled against.
std::string pinocchio_version();

/// Classical RK4 of q̇ = v, v̇ = ABA(q, v, [0; τ]) with the joint torques τ held.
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

  /// ``steps`` RK4 steps of length ``step`` from (q, v); the same stages, in
  /// the same order, as gjmctl.plant.rk4_step.
  std::pair<VectorXd, VectorXd> advance(const VectorRef& q, const VectorRef& v,
                                        const VectorRef& torque, double step, int steps);

 private:
  struct Dynamics;  // the pinocchio::Model and Data, in held_torque_rk4.cpp
  std::unique_ptr<Dynamics> dynamics_;
};

}  // namespace gjmctl
