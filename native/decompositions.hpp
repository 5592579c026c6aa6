// The dense decompositions of small matrices that the Pinocchio-side files use
// (period_dynamics.cpp, coop.cpp) and the damping margin, on Eigen alone: they
// compile beside the bindings, away from Pinocchio's headers (CMakeLists.txt).

#pragma once

#include <Eigen/Core>

namespace gjmctl {

/// The singular values of ``matrix``, descending (JacobiSVD, the method BDCSVD
/// itself uses below 16 columns).
Eigen::VectorXd singular_values(const Eigen::Ref<const Eigen::MatrixXd>& matrix);

/// μ = T λ_max(H*⁻¹ Jᵀ K J), the sampled damping margin (§damping-margin), from the
/// symmetric-definite pencil (Jᵀ K J, H*) (the lower triangles are read).
double damping_margin(const Eigen::Ref<const Eigen::MatrixXd>& reduced_inertia,
                      const Eigen::Ref<const Eigen::MatrixXd>& gjm,
                      const Eigen::Ref<const Eigen::MatrixXd>& damping, double period);

}  // namespace gjmctl
