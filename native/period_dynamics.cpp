// The Pinocchio side of the per-period dynamics (see period_dynamics.hpp).
//
// crba, nonLinearEffects and getFrameJacobian are called with the argument
// types libpinocchio_default instantiates (see plant_rk4.cpp); the
// remaining arithmetic is a handful of small Eigen products and
// factorizations, the same ones gjmctl.dynamics.State writes in NumPy.

#include "period_dynamics.hpp"

#include "decompositions.hpp"
#include "model.hpp"

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <limits>
#include <stdexcept>
#include <type_traits>
#include <utility>

namespace gjmctl {

struct PeriodDynamics::Pass {
  Pass(const ModelArrays& arrays, int joint, const Eigen::Matrix4d& placement,
       std::vector<int> task_rows)
      : data(build(model, arrays)),
        frame_joint(static_cast<pinocchio::JointIndex>(joint)),
        frame_placement(placement),
        rows(std::move(task_rows)),
        jacobian(6, model.nv) {
    if (joint < 1 || joint >= model.njoints) {
      throw std::invalid_argument("the controlled frame's joint " + std::to_string(joint) +
                                  " is not a joint of the model");
    }
    if (rows.empty()) throw std::invalid_argument("the task has no rows");
    for (int row : rows) {
      if (row < 0 || row > 5) throw std::invalid_argument("task rows must be in 0..5");
    }
  }

  /// Everything that needs only q: M, the frame, X; the rest once v is known.
  PeriodQuantities at(const VectorRef& q, const VectorXd* v, const VectorRef* theta_dot) {
    check_size("q", q.size(), model.nq);
    const Eigen::Index nv = model.nv, n = nv - 6;
    PeriodQuantities out;

    // One CRBA pass (WORLD convention): M (upper triangle), the joint
    // placements, the world joint Jacobians and the centre of mass.
    pinocchio::crba(model, data, q, pinocchio::Convention::WORLD);
    out.mass_matrix = data.M.selfadjointView<Eigen::Upper>();
    const MatrixXd& mass = out.mass_matrix;
    out.center_of_mass = data.com[0];
    const pinocchio::SE3 base = data.oMi[1];

    const pinocchio::SE3 frame = data.oMi[frame_joint] * frame_placement;
    out.frame_rotation = frame.rotation();
    out.frame_position = frame.translation();
    jacobian.setZero();
    pinocchio::getFrameJacobian(model, data, frame_joint, frame_placement,
                                pinocchio::LOCAL_WORLD_ALIGNED, jacobian);
    out.frame_jacobian = jacobian;

    // X = M_bb⁻¹ M_bj: M_bb is a spatial inertia, symmetric positive definite.
    out.coupling = mass.topLeftCorner(6, 6).llt().solve(mass.topRightCorner(6, n));
    const MatrixXd& coupling = out.coupling;
    if (v != nullptr) {
      check_size("v", v->size(), nv);
      out.v = *v;
    } else {
      check_size("theta_dot", theta_dot->size(), n);
      out.v.resize(nv);
      out.v.head(6) = -coupling * *theta_dot;  // zero momentum, eq. (2)
      out.v.tail(n) = *theta_dot;
    }
    const VectorXd& velocity = out.v;

    // J* = J_j − J_b X (4), on the task rows.
    const MatrixXd full = jacobian.rightCols(n) - jacobian.leftCols(6) * coupling;
    out.gjm.resize(static_cast<Eigen::Index>(rows.size()), n);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      out.gjm.row(static_cast<Eigen::Index>(i)) = full.row(rows[i]);
    }
    // H* = M_jj − M_jb X (3), symmetric up to rounding in X: made exactly so.
    const MatrixXd reduced = mass.bottomRightCorner(n, n) - mass.bottomLeftCorner(n, 6) * coupling;
    out.reduced_inertia = 0.5 * (reduced + reduced.transpose());

    // c(q, v) by RNEA with zero acceleration (zero gravity), and c* = c_j − Xᵀ c_b (3).
    out.nonlinear_effects = pinocchio::nonLinearEffects(model, data, q, VectorRef(velocity));
    out.reduced_bias =
        out.nonlinear_effects.tail(n) - coupling.transpose() * out.nonlinear_effects.head(6);

    out.frame_twist = jacobian * velocity;
    // The first six rows of M v are the system's spatial momentum about the base
    // origin in base axes (the free flyer's motion subspace is the identity);
    // acting with the base placement moves it to the inertial origin.
    const pinocchio::Force about_base(Eigen::Matrix<double, 6, 1>(mass.topRows(6) * velocity));
    const pinocchio::Force about_origin = base.act(about_base);
    out.momentum_linear = about_origin.linear();
    out.momentum_angular = about_origin.angular();
    out.kinetic_energy = 0.5 * velocity.dot(mass * velocity);

    out.singular_values = singular_values(out.gjm);
    out.determinant = out.gjm.rows() == out.gjm.cols()
                          ? Eigen::PartialPivLU<MatrixXd>(out.gjm).determinant()
                          : std::numeric_limits<double>::quiet_NaN();
    return out;
  }

  pinocchio::Model model;  // filled by build() before data is made from it
  pinocchio::Data data;
  pinocchio::JointIndex frame_joint;
  pinocchio::SE3 frame_placement;
  std::vector<int> rows;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;  // getFrameJacobian's output
};

namespace {

/// Calls ``visit(name, matrix)`` for every quantity, in the order of PeriodQuantities.
template <class Quantities, class Visit>
void each(Quantities& q, Visit visit) {
  visit("v", q.v);
  visit("mass_matrix", q.mass_matrix);
  visit("frame_rotation", q.frame_rotation);
  visit("frame_position", q.frame_position);
  visit("frame_jacobian", q.frame_jacobian);
  visit("coupling", q.coupling);
  visit("gjm", q.gjm);
  visit("reduced_inertia", q.reduced_inertia);
  visit("nonlinear_effects", q.nonlinear_effects);
  visit("reduced_bias", q.reduced_bias);
  visit("frame_twist", q.frame_twist);
  visit("center_of_mass", q.center_of_mass);
  visit("momentum_linear", q.momentum_linear);
  visit("momentum_angular", q.momentum_angular);
  visit("kinetic_energy", Eigen::Map<Eigen::Matrix<double, 1, 1>>(&q.kinetic_energy));
  visit("singular_values", q.singular_values);
  visit("determinant", Eigen::Map<Eigen::Matrix<double, 1, 1>>(&q.determinant));
}

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The quantities into ``out``, slot by slot, each row by row.
void write(PeriodQuantities& quantities, const std::vector<Slot>& layout,
           Eigen::Ref<VectorXd> out) {
  auto slot = layout.begin();
  each(quantities, [&](const char*, const auto& matrix) {
    Eigen::Map<RowMajor>(out.data() + slot->offset, slot->rows, slot->cols) = matrix;
    ++slot;
  });
}

}  // namespace

PeriodDynamics::PeriodDynamics(const ModelArrays& arrays, int frame_joint,
                               const Eigen::Matrix4d& frame_placement, std::vector<int> rows)
    : pass_(std::make_unique<Pass>(arrays, frame_joint, frame_placement, std::move(rows))) {
  // The sizes are those of the quantities at the neutral configuration.
  const VectorXd q = pinocchio::neutral(pass_->model);
  const VectorXd v = VectorXd::Zero(pass_->model.nv);
  PeriodQuantities sized = pass_->at(q, &v, nullptr);
  Eigen::Index offset = 0;
  each(sized, [&](const char* name, const auto& matrix) {
    constexpr bool vector = std::decay_t<decltype(matrix)>::ColsAtCompileTime == 1;
    layout_.push_back({name, offset, matrix.rows(), matrix.cols(), vector});
    offset += matrix.size();
  });
}

PeriodDynamics::~PeriodDynamics() = default;

Eigen::Index PeriodDynamics::size() const {
  const Slot& last = layout_.back();
  return last.offset + last.rows * last.cols;
}

int PeriodDynamics::nq() const { return pass_->model.nq; }
int PeriodDynamics::nv() const { return pass_->model.nv; }

void PeriodDynamics::at(const VectorRef& q, const VectorRef& v, Eigen::Ref<VectorXd> out) {
  check_size("out", out.size(), size());
  PeriodQuantities computed = quantities(q, v);
  write(computed, layout_, out);
}

PeriodQuantities PeriodDynamics::quantities(const VectorRef& q, const VectorRef& v) {
  const VectorXd velocity = v;
  return pass_->at(q, &velocity, nullptr);
}

void PeriodDynamics::at_zero_momentum(const VectorRef& q, const VectorRef& theta_dot,
                                      Eigen::Ref<VectorXd> out) {
  check_size("out", out.size(), size());
  PeriodQuantities quantities = pass_->at(q, nullptr, &theta_dot);
  write(quantities, layout_, out);
}

}  // namespace gjmctl
