// gjmctl._native: every dynamics quantity of one control period, in one call
// (optional: without it gjmctl.dynamics.State computes the same quantities in
// Python, each on first use; see docs/theory.md#pinocchio-route).
//
// At each control instant the loop needs, at the measured q, v: the mass
// matrix, the controlled frame's pose, Jacobian and twist, the coupling
// X = M_bb⁻¹ M_bj, the GJM J* (4), H* and c* (3), the total momentum (2) and
// the centre of mass, and J*'s singular values and determinant. From Python
// each is a Pinocchio or NumPy call of a few microseconds; here they come from
// one CRBA and one RNEA pass of Pinocchio's own algorithms and a few Eigen
// products, in one call.

#pragma once

#include "model_arrays.hpp"

#include <memory>
#include <string>
#include <vector>

namespace gjmctl {

using Eigen::MatrixXd;

/// What PeriodDynamics::at computes at one state (names as in gjmctl.dynamics.State).
struct PeriodQuantities {
  VectorXd v;                      ///< [v_B; ω_B; θ̇] (base twist LOCAL)
  MatrixXd mass_matrix;            ///< M(q), full symmetric (nv × nv)
  Eigen::Matrix3d frame_rotation;  ///< A_E
  Eigen::Vector3d frame_position;  ///< p_E [m]
  MatrixXd frame_jacobian;         ///< controlled frame, LOCAL_WORLD_ALIGNED (6 × nv)
  MatrixXd coupling;               ///< X = M_bb⁻¹ M_bj (6 × n)
  MatrixXd gjm;                    ///< J* on the task rows (rows × n), eq. (4)
  MatrixXd reduced_inertia;        ///< H* (n × n), eq. (3)
  VectorXd nonlinear_effects;      ///< c(q, v), zero gravity (nv)
  VectorXd reduced_bias;           ///< c* = c_j − Xᵀ c_b (n), eq. (3)
  Eigen::Matrix<double, 6, 1> frame_twist;  ///< [v_E; ω_E] = J v
  Eigen::Vector3d center_of_mass;           ///< [m]
  Eigen::Vector3d momentum_linear;          ///< P about the origin [kg·m/s]
  Eigen::Vector3d momentum_angular;         ///< L about the origin [kg·m²/s]
  double kinetic_energy;                    ///< ½ vᵀ M v [J]
  VectorXd singular_values;                 ///< of J*, descending
  double determinant;                       ///< det J* (NaN unless square)
};

/// One quantity's place in the output buffer of PeriodDynamics::at: ``rows`` × ``cols``
/// values, row by row (C order), from ``offset``; a vector has one column.
struct Slot {
  std::string name;
  Eigen::Index offset, rows, cols;
  bool vector;
};

/// The per-period dynamics of one robot: a model, its controlled frame and task rows.
class PeriodDynamics {
 public:
  /// Rebuild the model; the controlled frame sits on joint ``frame_joint`` at
  /// ``frame_placement`` (homogeneous 4 × 4) and the task keeps ``rows`` of
  /// its LOCAL_WORLD_ALIGNED twist.
  PeriodDynamics(const ModelArrays& arrays, int frame_joint,
                 const Eigen::Matrix4d& frame_placement, std::vector<int> rows);
  ~PeriodDynamics();
  PeriodDynamics(const PeriodDynamics&) = delete;
  PeriodDynamics& operator=(const PeriodDynamics&) = delete;

  /// Where each quantity goes in the output buffer, in PeriodQuantities' order.
  const std::vector<Slot>& layout() const { return layout_; }

  /// Values in the output buffer (the sum of the slots' sizes).
  Eigen::Index size() const;

  /// The model's configuration and velocity sizes.
  int nq() const;
  int nv() const;

  /// The quantities at (q, v), written into ``out`` (layout()).
  void at(const VectorRef& q, const VectorRef& v, Eigen::Ref<VectorXd> out);

  /// The same quantities at (q, v), as they are computed (for compiled callers).
  PeriodQuantities quantities(const VectorRef& q, const VectorRef& v);

  /// The same at q with the joint rates θ̇ and zero momentum: v_B = −X θ̇ (2).
  void at_zero_momentum(const VectorRef& q, const VectorRef& theta_dot, Eigen::Ref<VectorXd> out);

 private:
  struct Pass;  // the pinocchio::Model and Data, in period_dynamics.cpp
  std::unique_ptr<Pass> pass_;
  std::vector<Slot> layout_;
};

}  // namespace gjmctl
