// The decompositions of decompositions.hpp.

#include "decompositions.hpp"

#include "model_arrays.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <stdexcept>

namespace gjmctl {

using Eigen::MatrixXd;

Eigen::VectorXd singular_values(const Eigen::Ref<const MatrixXd>& matrix) {
  return Eigen::JacobiSVD<MatrixXd>(matrix).singularValues();
}

double damping_margin(const Eigen::Ref<const MatrixXd>& reduced_inertia,
                      const Eigen::Ref<const MatrixXd>& gjm,
                      const Eigen::Ref<const MatrixXd>& damping, double period) {
  const Eigen::Index n = reduced_inertia.rows();
  check_size("reduced_inertia columns", reduced_inertia.cols(), n);
  check_size("gjm columns", gjm.cols(), n);
  check_size("damping rows", damping.rows(), gjm.rows());
  check_size("damping columns", damping.cols(), gjm.rows());
  // The solver reduces the pencil with H*'s Cholesky factor without checking it.
  if (Eigen::LLT<MatrixXd>(reduced_inertia).info() != Eigen::Success) {
    throw std::invalid_argument("H* is not positive definite");
  }
  const MatrixXd stiffness = gjm.transpose() * damping * gjm;
  const Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd> pencil(
      stiffness, reduced_inertia, Eigen::EigenvaluesOnly | Eigen::Ax_lBx);
  if (pencil.info() != Eigen::Success) {
    throw std::invalid_argument("the generalized eigenvalue solver did not converge");
  }
  return period * pencil.eigenvalues()(n - 1);
}

}  // namespace gjmctl
