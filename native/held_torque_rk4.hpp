// gjmctl._native: the held-torque plant's RK4 loop, compiled (optional: without
// it gjmctl.plant runs the same steps in Python, gjmctl.plant.rk4_step).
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

#include <memory>
#include <utility>

namespace gjmctl {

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

 private:
  struct Dynamics;  // the pinocchio::Model and Data, in held_torque_rk4.cpp
  std::unique_ptr<Dynamics> dynamics_;
};

}  // namespace gjmctl
