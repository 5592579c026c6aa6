// The Pinocchio side of the cooperative models and plant (see coop.hpp).
//
// crba, rnea and integrate are called with the argument types libpinocchio_default
// instantiates (see plant_rk4.cpp); the rest is the 3 × 3 and 6 × 6 block algebra
// that gjmctl.coop.distributed, gjmctl.coop.control and gjmctl.coop.two_rate
// write in NumPy, in the same order.

#include "coop.hpp"

#include "decompositions.hpp"
#include "model.hpp"

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/spatial/motion.hpp>
#include <pinocchio/spatial/skew.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <limits>
#include <stdexcept>

namespace gjmctl {

namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// The 6 × 6 matrix [[a, b], [c, d]] of 3 × 3 blocks.
Matrix6d blocks(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, const Eigen::Matrix3d& c,
                const Eigen::Matrix3d& d) {
  Matrix6d m;
  m << a, b, c, d;
  return m;
}

}  // namespace

struct ShareModel::Branch {
  Branch(const ModelArrays& arrays, const Vector6d& share_diagonal, double mass,
         const Eigen::Matrix3d& inertia, const Eigen::Vector3d& poi_position,
         std::vector<int> task_rows)
      : data(build(model, arrays)),
        n(model.nv - 6),
        share(share_diagonal),
        object_mass(mass),
        object_inertia(inertia),
        poi(poi_position),
        rows(std::move(task_rows)),
        q(model.nq) {
    if (rows.empty()) throw std::invalid_argument("the task has no rows");
    for (int row : rows) {
      if (row < 0 || row > 5) throw std::invalid_argument("task rows must be in 0..5");
    }
  }

  /// The branch's q = [r_0, quat(R), θʰ reversed] and its mass matrix M (full).
  void mass_matrix(const Matrix3Ref& rotation, const Vector3Ref& position,
                   const VectorRef& theta) {
    check_size("theta", theta.size(), n);
    q.head<3>() = position;
    q.segment<4>(3) = Eigen::Quaterniond(Eigen::Matrix3d(rotation)).coeffs();
    q.tail(n) = theta.reverse();  // the branch stores θʰ_n first
    pinocchio::crba(model, data, VectorRef(q), pinocchio::Convention::WORLD);
    mass = data.M.selfadjointView<Eigen::Upper>();
  }

  /// H_0s = [[m_0 E, 0], [m_0 r_0~, R I_0 Rᵀ]] (43): the object's momentum per ξ_0.
  Matrix6d object_coefficient(const Eigen::Matrix3d& rotation,
                              const Eigen::Vector3d& position) const {
    const Eigen::Matrix3d zero = Eigen::Matrix3d::Zero();
    return blocks(object_mass * Eigen::Matrix3d::Identity(), zero,
                  object_mass * pinocchio::skew(position),
                  rotation * object_inertia * rotation.transpose());
  }

  pinocchio::Model model;  // filled by build() before data is made from it
  pinocchio::Data data;
  Eigen::Index n;
  Vector6d share;  // diagonal of A_h
  double object_mass;
  Eigen::Matrix3d object_inertia;
  Eigen::Vector3d poi;
  std::vector<int> rows;
  VectorXd q;
  MatrixXd mass;
};

ShareModel::ShareModel(const ModelArrays& branch, const Vector6d& share, double object_mass,
                       const Eigen::Matrix3d& object_inertia, const Eigen::Vector3d& poi,
                       std::vector<int> rows)
    : branch_(std::make_unique<Branch>(branch, share, object_mass, object_inertia, poi,
                                       std::move(rows))) {}

ShareModel::~ShareModel() = default;

int ShareModel::joints() const { return static_cast<int>(branch_->n); }

DistributedQuantities ShareModel::distributed(const Matrix3Ref& rotation_in,
                                              const Vector3Ref& position_in,
                                              const VectorRef& theta) {
  Branch& b = *branch_;
  const Eigen::Index n = b.n;
  const Eigen::Matrix3d rotation = rotation_in, zero = Eigen::Matrix3d::Zero();
  const Eigen::Vector3d position = position_in;
  b.mass_matrix(rotation, position, theta);
  const MatrixXd& mass = b.mass;
  // T (local momentum → [P; L]) and B = diag(Rᵀ, Rᵀ) (ξ_0 → local twist).
  const Matrix6d t = blocks(rotation, zero, pinocchio::skew(position) * rotation, rotation);
  const Matrix6d base = blocks(rotation.transpose(), zero, zero, rotation.transpose());
  DistributedQuantities out;
  // (43): H_hs = T M_rr B, H_hm = T M_rj with the columns back in θʰ order.
  const Matrix6d h_hs = t * mass.topLeftCorner<6, 6>() * base;
  out.h_hm = t * mass.topRightCorner(6, n).rowwise().reverse();
  // (45)(46): H̃_hs = H_hs + A_h H_0s, Jʰ = −J_cs H̃_hs⁻¹ H_hm.
  const Matrix6d share_object = b.share.asDiagonal() * b.object_coefficient(rotation, position);
  out.h_tilde = h_hs + share_object;
  const Matrix6d poi_matrix =
      blocks(Eigen::Matrix3d::Identity(), -pinocchio::skew(Eigen::Vector3d(rotation * b.poi)),
             zero, Eigen::Matrix3d::Identity());
  out.full = -poi_matrix * out.h_tilde.partialPivLu().solve(out.h_hm);
  out.gjm.resize(static_cast<Eigen::Index>(b.rows.size()), n);
  for (std::size_t i = 0; i < b.rows.size(); ++i) out.gjm.row(i) = out.full.row(b.rows[i]);
  out.determinant = out.gjm.rows() == out.gjm.cols() ? out.gjm.determinant()
                                                     : std::numeric_limits<double>::quiet_NaN();
  out.smallest_singular = singular_values(out.gjm).minCoeff();
  // H*ʰ = M_jj − M_jr (M_rr + T⁻¹ A_h H_0s B⁻¹)⁻¹ M_rj, B⁻¹ = diag(R, R), in θʰ order.
  const Matrix6d base_inverse = blocks(rotation, zero, zero, rotation);
  const Matrix6d root =
      mass.topLeftCorner<6, 6>() + t.partialPivLu().solve(share_object) * base_inverse;
  MatrixXd reduced = mass.bottomRightCorner(n, n) -
                     mass.bottomLeftCorner(n, 6) * root.partialPivLu().solve(mass.topRightCorner(6, n));
  reduced = reduced.colwise().reverse().rowwise().reverse().eval();
  out.reduced_inertia = 0.5 * (reduced + reduced.transpose());
  return out;
}

ShareQuantities ShareModel::share_model(const Matrix3Ref& rotation_in,
                                        const Vector3Ref& position_in, const VectorRef& twist,
                                        const VectorRef& theta, const VectorRef& theta_dot) {
  Branch& b = *branch_;
  const Eigen::Index n = b.n;
  check_size("twist", twist.size(), 6);
  check_size("theta_dot", theta_dot.size(), n);
  const Eigen::Matrix3d rotation = rotation_in;
  b.mass_matrix(rotation, position_in, theta);
  // The branch's ν = S ζ, S = diag(Rᵀ, Rᵀ, P); Ṡ ζ = [−ω_loc × v_loc; 0; 0].
  const Eigen::Vector3d local_linear = rotation.transpose() * twist.head<3>();
  const Eigen::Vector3d local_angular = rotation.transpose() * twist.segment<3>(3);
  VectorXd v(6 + n), a = VectorXd::Zero(6 + n);
  v << local_linear, local_angular, theta_dot.reverse();
  a.head<3>() = -local_angular.cross(local_linear);
  const VectorXd& bias_local =
      pinocchio::rnea(b.model, b.data, VectorRef(b.q), VectorRef(v), VectorRef(a));
  // Sᵀ M S and Sᵀ rnea, blockwise.
  Eigen::Matrix<double, 6, 6> s = Eigen::Matrix<double, 6, 6>::Zero();
  s.topLeftCorner<3, 3>() = s.bottomRightCorner<3, 3>() = rotation.transpose();
  ShareQuantities out;
  out.inertia.resize(6 + n, 6 + n);
  out.inertia.topLeftCorner<6, 6>() = s.transpose() * b.mass.topLeftCorner<6, 6>() * s;
  out.inertia.topRightCorner(6, n) =
      s.transpose() * b.mass.topRightCorner(6, n).rowwise().reverse();
  out.inertia.bottomLeftCorner(n, 6) = out.inertia.topRightCorner(6, n).transpose();
  out.inertia.bottomRightCorner(n, n) =
      b.mass.bottomRightCorner(n, n).colwise().reverse().rowwise().reverse();
  out.bias.resize(6 + n);
  out.bias.head<6>() = s.transpose() * bias_local.head<6>();
  out.bias.tail(n) = bias_local.tail(n).reverse();
  // The share A_h of the object's Newton–Euler equations about its CoM, world axes.
  const Eigen::Matrix3d world_inertia = rotation * b.object_inertia * rotation.transpose();
  Matrix6d body = Matrix6d::Zero();
  body.topLeftCorner<3, 3>() = b.object_mass * Eigen::Matrix3d::Identity();
  body.bottomRightCorner<3, 3>() = world_inertia;
  out.inertia.topLeftCorner<6, 6>() += b.share.asDiagonal() * body;
  const Eigen::Vector3d omega = twist.segment<3>(3);
  out.bias.segment<3>(3) +=
      b.share.tail<3>().cwiseProduct(omega.cross(Eigen::Vector3d(world_inertia * omega)));
  out.inertia = (0.5 * (out.inertia + out.inertia.transpose())).eval();
  out.velocity.resize(6 + n);
  out.velocity << twist, theta_dot;
  return out;
}

struct CoopServoRK4::Tree {
  explicit Tree(const ModelArrays& arrays) : data(build(model, arrays)), n(model.nv - 6) {}

  /// The root rows of M at q: M_rr (symmetric) and M_rj. At the configuration of the last
  /// call (bit for bit the same q, so the same M), where the next T1 starts, the CRBA is
  /// skipped: two CRBAs fewer of six a T1.
  void root_rows(const VectorXd& q) {
    if (last_q.size() == q.size() && last_q == q) return;
    pinocchio::crba(model, data, VectorRef(q), pinocchio::Convention::WORLD);
    rr = data.M.topLeftCorner<6, 6>().selfadjointView<Eigen::Upper>();
    last_q = q;
  }

  /// ν_r = M_rr⁻¹ (h_loc − M_rj θ̇), h_loc = [Rᵀ P; Rᵀ (L − r_0 × P)].
  VectorXd velocity(const VectorXd& q, const VectorXd& rates, const Vector6d& momentum) {
    root_rows(q);
    const Eigen::Matrix3d rotation_t =
        Eigen::Quaterniond(q.segment<4>(3)).toRotationMatrix().transpose();
    const Eigen::Vector3d linear = momentum.head<3>();
    Vector6d local;
    local << rotation_t * linear,
        rotation_t * (momentum.tail<3>() - q.head<3>().cross(linear));
    VectorXd v(model.nv);
    v.head<6>() = rr.partialPivLu().solve(local - data.M.topRightCorner(6, n) * rates);
    v.tail(n) = rates;
    return v;
  }

  /// d[P; L]/dt = [F; τ + r_0 × F] at q.
  static Vector6d momentum_rate(const VectorXd& q, const Vector6d& wrench) {
    Vector6d rate;
    rate << wrench.head<3>(), wrench.tail<3>() + q.head<3>().cross(wrench.head<3>());
    return rate;
  }

  pinocchio::Model model;  // filled by build() before data is made from it
  pinocchio::Data data;
  Eigen::Index n;
  Eigen::Matrix<double, 6, 6> rr;
  VectorXd last_q;  ///< where data.M and rr were computed (empty: nowhere yet)
};

CoopServoRK4::CoopServoRK4(const ModelArrays& tree) : tree_(std::make_unique<Tree>(tree)) {}

CoopServoRK4::~CoopServoRK4() = default;

Vector6d CoopServoRK4::momentum(const VectorRef& q_in, const VectorRef& v) {
  Tree& t = *tree_;
  check_size("q", q_in.size(), t.model.nq);
  check_size("v", v.size(), t.model.nv);
  const VectorXd q = q_in;
  t.root_rows(q);
  const Vector6d local = t.rr * v.head<6>() + t.data.M.topRightCorner(6, t.n) * v.tail(t.n);
  const Eigen::Matrix3d rotation = Eigen::Quaterniond(q.segment<4>(3)).toRotationMatrix();
  const Eigen::Vector3d linear = rotation * local.head<3>();
  Vector6d out;
  out << linear, q.head<3>().cross(linear) + rotation * local.tail<3>();
  return out;
}

VectorXd CoopServoRK4::velocity(const VectorRef& q, const VectorRef& rates,
                                const Vector6d& momentum) {
  Tree& t = *tree_;
  check_size("q", q.size(), t.model.nq);
  check_size("rates", rates.size(), t.n);
  return t.velocity(q, rates, momentum);
}

std::pair<VectorXd, VectorXd> CoopServoRK4::advance(const VectorRef& q0, const VectorRef& v0,
                                                    const VectorRef& rates_in,
                                                    const Vector6d& wrench, double step,
                                                    int steps) {
  Tree& t = *tree_;
  check_size("rates", rates_in.size(), t.n);
  if (steps < 1) throw std::invalid_argument("steps must be at least 1");
  Vector6d x = momentum(q0, v0);
  const VectorXd rates = rates_in;
  const bool wrench_free = wrench.isZero(0.0);
  const Eigen::Index nv = t.model.nv;
  VectorXd q = q0, stage(t.model.nq), theta(nv), k1, k2, k3, k4;
  auto rate = [&](const VectorXd& at) -> Vector6d {
    return wrench_free ? Vector6d::Zero() : Tree::momentum_rate(at, wrench);
  };
  auto integrate = [&](const VectorXd& dq) {
    pinocchio::integrate(t.model, q, dq, stage);
    return stage;
  };
  // RKMK4, the steps of gjmctl.integrator.lie_rk4_step with ξ = ν(q, θ̇, [P; L]).
  for (int i = 0; i < steps; ++i) {
    k1 = step * t.velocity(q, rates, x);
    const Vector6d f1 = rate(q);
    theta = 0.5 * k1;
    const Vector6d x2 = x + 0.5 * step * f1;
    VectorXd at = integrate(theta);
    k2 = step * algebra_rate(theta, t.velocity(at, rates, x2));
    const Vector6d f2 = rate(at);
    theta = 0.5 * k2;
    const Vector6d x3 = x + 0.5 * step * f2;
    at = integrate(theta);
    k3 = step * algebra_rate(theta, t.velocity(at, rates, x3));
    const Vector6d f3 = rate(at);
    theta = k3;
    const Vector6d x4 = x + step * f3;
    at = integrate(theta);
    k4 = step * algebra_rate(theta, t.velocity(at, rates, x4));
    const Vector6d f4 = rate(at);
    q = integrate((k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0);
    x = x + step / 6.0 * (f1 + 2.0 * f2 + 2.0 * f3 + f4);
  }
  return {q, t.velocity(q, rates, x)};
}

std::pair<VectorXd, VectorXd> CoopServoRK4::interval(const VectorRef& q0, const VectorRef& v0,
                                                     const VectorRef& rates_in,
                                                     const Vector6d& wrench, double duration,
                                                     const StepControl& control,
                                                     StepCount& count) {
  Tree& t = *tree_;
  check_size("rates", rates_in.size(), t.n);
  if (!control.adaptive) {
    const int steps = equal_steps(duration, control.max_step);
    count.accepted += steps;
    return advance(q0, v0, rates_in, wrench, duration / steps, steps);
  }
  const VectorXd rates = rates_in;
  const bool wrench_free = wrench.isZero(0.0);
  auto rate = [&](const VectorXd& at) -> Vector6d {
    return wrench_free ? Vector6d::Zero() : Tree::momentum_rate(at, wrench);
  };
  VectorXd q = q0, q_next(t.model.nq), stage(t.model.nq), theta;
  Vector6d x = momentum(q0, v0), x_next, f1 = rate(q), f5;
  VectorXd xi1 = t.velocity(q, rates, x), xi5;
  // gjmctl.integrator.lie_rk4_pair with ξ = ν(q, θ̇, [P; L]), in its arithmetic.
  auto attempt = [&](double step) {
    const VectorXd k1 = step * xi1;
    theta = 0.5 * k1;
    const Vector6d x2 = x + 0.5 * step * f1;
    pinocchio::integrate(t.model, q, theta, stage);
    const VectorXd k2 = step * algebra_rate(theta, t.velocity(stage, rates, x2));
    const Vector6d f2 = rate(stage);
    theta = 0.5 * k2;
    const Vector6d x3 = x + 0.5 * step * f2;
    pinocchio::integrate(t.model, q, theta, stage);
    const VectorXd k3 = step * algebra_rate(theta, t.velocity(stage, rates, x3));
    const Vector6d f3 = rate(stage);
    theta = k3;
    const Vector6d x4 = x + step * f3;
    pinocchio::integrate(t.model, q, theta, stage);
    const VectorXd k4 = step * algebra_rate(theta, t.velocity(stage, rates, x4));
    const Vector6d f4 = rate(stage);
    theta = (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
    pinocchio::integrate(t.model, q, theta, q_next);
    x_next = x + step / 6.0 * (f1 + 2.0 * f2 + 2.0 * f3 + f4);
    xi5 = t.velocity(q_next, rates, x_next);
    f5 = rate(q_next);
    const VectorXd k5 = step * algebra_rate(theta, xi5);
    return std::max((k4 - k5).cwiseAbs().maxCoeff() / 6.0,
                    step * (f4 - f5).cwiseAbs().maxCoeff() / 6.0);
  };
  step_interval(duration, control, count, attempt, [&](double) {
    q.swap(q_next);
    x = x_next;
    xi1.swap(xi5);
    f1 = f5;
  });
  return {q, xi1};  // the last try was the accepted one: xi1 is ν at its end
}

CoopServoPeriod::CoopServoPeriod(const ModelArrays& tree, const std::vector<ModelArrays>& branches,
                                 const std::vector<Vector6d>& shares,
                                 const std::vector<std::vector<int>>& v_indices,
                                 const std::vector<Eigen::Matrix<double, 6, 6>>& nominal_inertias,
                                 double object_mass, const Eigen::Matrix3d& object_inertia,
                                 const Eigen::Vector3d& poi, std::vector<int> rows, double decay,
                                 double fast_period, int substeps,
                                 const StepControl& control)
    : plant_(std::make_unique<CoopServoRK4>(tree)),
      v_indices_(v_indices),
      nominal_(nominal_inertias),
      mask_(Vector6d::Zero()),
      decay_(decay),
      fast_period_(fast_period),
      substeps_(substeps),
      control_(control),
      n_(0) {
  const std::size_t count = branches.size();
  if (shares.size() != count || v_indices.size() != count || nominal_inertias.size() != count) {
    throw std::invalid_argument("need one branch, share, index list and H̄_0 per robot");
  }
  if (substeps < 1) throw std::invalid_argument("substeps must be >= 1");
  if (!(control.max_step > 0.0) || (control.adaptive && !(control.tolerance > 0.0))) {
    throw std::invalid_argument("max_step and tolerance must be > 0");
  }
  count_.proposal = control.max_step;
  for (std::size_t h = 0; h < count; ++h) {
    models_.push_back(std::make_unique<ShareModel>(branches[h], shares[h], object_mass,
                                                   object_inertia, poi, rows));
    check_size("v_indices", static_cast<Eigen::Index>(v_indices[h].size()),
               models_.back()->joints());
    n_ += models_.back()->joints();
  }
  for (int row : rows) mask_[row] = 1.0;  // rows checked by ShareModel
}

CoopServoPeriod::~CoopServoPeriod() = default;

ObjectMotion object_motion(const VectorXd& q, const VectorXd& v) {
  ObjectMotion out;
  out.rotation = Eigen::Quaterniond(q.segment<4>(3)).toRotationMatrix();
  out.twist << out.rotation * v.head<3>(), out.rotation * v.segment<3>(3);
  return out;
}

std::pair<VectorXd, VectorXd> robot_joints(const std::vector<int>& v_indices,
                                           const VectorRef& q, const VectorRef& v) {
  const Eigen::Index n = static_cast<Eigen::Index>(v_indices.size());
  VectorXd theta(n), theta_dot(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    theta[i] = q[v_indices[i] + 1];
    theta_dot[i] = v[v_indices[i]];
  }
  return {std::move(theta), std::move(theta_dot)};
}

ShareQuantities CoopServoPeriod::measured_model(std::size_t h, const VectorXd& q,
                                                const VectorXd& v, const ObjectMotion& object) {
  const auto [theta, theta_dot] = robot_joints(v_indices_[h], q, v);
  return models_[h]->share_model(object.rotation, q.head<3>(), object.twist, theta, theta_dot);
}

void CoopServoPeriod::update(std::size_t h, const ShareQuantities& model,
                             ObserverState& observer) const {
  if (!observer.has_last) return;  // the first instant only stores its model
  const ShareQuantities& last = observer.last;
  const VectorXd rate = (model.velocity - last.velocity) / fast_period_;
  const MatrixXd inertia = 0.5 * (model.inertia.topRows<6>() + last.inertia.topRows<6>());
  const Vector6d residual = inertia * rate + 0.5 * (model.bias.head<6>() + last.bias.head<6>());
  const Vector6d hand = rate.head<6>() - nominal_[h].partialPivLu().solve(residual);
  const Vector6d acceleration =
      (model.velocity.head<6>() - last.velocity.head<6>()) / fast_period_;
  const Vector6d mismatch = nominal_[h] * (acceleration - hand);
  observer.estimate = decay_ * observer.estimate + (1.0 - decay_) * mismatch.cwiseProduct(mask_);
}


MatrixXd CoopServoPeriod::observe(const VectorRef& q_in, const VectorRef& v_in,
                                  std::vector<ObserverState>& observers) {
  const std::size_t count = models_.size();
  if (observers.size() != count) throw std::invalid_argument("need one observer per robot");
  const VectorXd q = q_in, v = v_in;
  const ObjectMotion object = object_motion(q, v);
  MatrixXd estimates(count, 6);
  for (std::size_t h = 0; h < count; ++h) {
    ShareQuantities model = measured_model(h, q, v, object);
    update(h, model, observers[h]);
    estimates.row(static_cast<Eigen::Index>(h)) = observers[h].estimate.transpose();
    observers[h].last = std::move(model);
    observers[h].has_last = true;
  }
  return estimates;
}

std::tuple<VectorXd, VectorXd, VectorXd, MatrixXd> CoopServoPeriod::run(
    const VectorRef& q0, const VectorRef& v0, const std::vector<VectorXd>& torques,
    std::vector<ObserverState>& observers, const Vector6d& wrench) {
  const std::size_t count = models_.size();
  if (torques.size() != count || observers.size() != count) {
    throw std::invalid_argument("need one torque and one observer per robot");
  }
  VectorXd q = q0, v = v0, rates(n_), first(n_);
  MatrixXd estimates(count, 6);
  std::vector<MatrixXd> inverses(count);
  for (int k1 = 0; k1 < substeps_; ++k1) {
    // Every robot's measurement at this T1 instant: the object (A4) and its own joints.
    const ObjectMotion object = object_motion(q, v);
    Eigen::Index offset = 0;
    for (std::size_t h = 0; h < count; ++h) {
      const std::vector<int>& index = v_indices_[h];
      const Eigen::Index n = static_cast<Eigen::Index>(index.size());
      check_size("torque", torques[h].size(), n);
      ShareQuantities model = measured_model(h, q, v, object);
      // H(k) is held over the period: inverted at kT (TwoRateConverter.command).
      if (k1 == 0) inverses[h] = model.inertia.inverse();
      // (50) on the model residual over the last T1 (ShareObserver.observe).
      ObserverState& observer = observers[h];
      update(h, model, observer);
      // (48): ζ_d = ζ − T1 H⁻¹(k) (c − [f̂; τ_d]); its joint rows are the command.
      VectorXd u(6 + n);
      u << observer.estimate, torques[h];
      const VectorXd step = inverses[h] * (model.bias - u);
      const VectorXd command = model.velocity.tail(n) - fast_period_ * step.tail(n);
      for (Eigen::Index i = 0; i < n; ++i) rates[index[i] - 6] = command[i];
      if (k1 == 0) {
        first.segment(offset, n) = command;
        estimates.row(static_cast<Eigen::Index>(h)) = observer.estimate.transpose();
      }
      offset += n;
      observer.last = std::move(model);
      observer.has_last = true;
    }
    std::tie(q, v) = plant_->interval(q, v, rates, wrench, fast_period_, control_, count_);
  }
  return {q, v, first, estimates};
}

struct RobotViews::Models {
  pinocchio::Model tree;
  pinocchio::Data tree_data;
  std::vector<pinocchio::Model> robots;
  std::vector<pinocchio::Data> datas;
  std::vector<pinocchio::JointIndex> base_joints;
  std::vector<pinocchio::SE3> base_placements;
  std::vector<std::vector<int>> v_indices;
};

RobotViews::RobotViews(const ModelArrays& tree, const std::vector<ModelArrays>& robots,
                       const std::vector<int>& base_joints,
                       const std::vector<Eigen::Matrix4d>& base_placements,
                       const std::vector<std::vector<int>>& v_indices)
    : models_(std::make_unique<Models>()) {
  Models& m = *models_;
  const std::size_t count = robots.size();
  if (base_joints.size() != count || base_placements.size() != count ||
      v_indices.size() != count) {
    throw std::invalid_argument("need one model, base joint, placement and index list a robot");
  }
  m.tree_data = pinocchio::Data(build(m.tree, tree));
  m.robots.resize(count);
  for (std::size_t h = 0; h < count; ++h) {
    m.datas.emplace_back(build(m.robots[h], robots[h]));
    check_size("v_indices", static_cast<Eigen::Index>(v_indices[h].size()), m.robots[h].nv - 6);
    if (base_joints[h] < 1 || base_joints[h] >= m.tree.njoints) {
      throw std::invalid_argument("a base joint is not a joint of the tree");
    }
    m.base_joints.push_back(static_cast<pinocchio::JointIndex>(base_joints[h]));
    m.base_placements.emplace_back(base_placements[h]);
  }
  m.v_indices = v_indices;
}

RobotViews::~RobotViews() = default;

std::tuple<std::vector<VectorXd>, std::vector<VectorXd>, MatrixXd> RobotViews::at(
    const VectorRef& q, const VectorRef& v) {
  Models& m = *models_;
  check_size("q", q.size(), m.tree.nq);
  check_size("v", v.size(), m.tree.nv);
  pinocchio::forwardKinematics(m.tree, m.tree_data, q, v);
  const std::size_t count = m.robots.size();
  std::vector<VectorXd> qs(count), vs(count);
  MatrixXd momenta(count, 6);
  for (std::size_t h = 0; h < count; ++h) {
    const std::vector<int>& index = m.v_indices[h];
    const Eigen::Index n = static_cast<Eigen::Index>(index.size());
    // The robot's root (its model's free flyer) in I, and its twist in its own frame.
    const pinocchio::JointIndex joint = m.base_joints[h];
    const pinocchio::SE3& placement = m.base_placements[h];
    const pinocchio::SE3 root = m.tree_data.oMi[joint] * placement;
    const pinocchio::Motion twist = placement.actInv(m.tree_data.v[joint]);
    qs[h].resize(7 + n);
    vs[h].resize(6 + n);
    qs[h].head<3>() = root.translation();
    qs[h].segment<4>(3) = Eigen::Quaterniond(root.rotation()).coeffs();
    vs[h].head<6>() = twist.toVector();
    const auto [theta, theta_dot] = robot_joints(index, q, v);
    qs[h].tail(n) = theta;
    vs[h].tail(n) = theta_dot;
    // Its momentum about the origin: Σ_i oMi (I_i v_i) over its own bodies.
    const pinocchio::Model& model = m.robots[h];
    pinocchio::Data& data = m.datas[h];
    pinocchio::forwardKinematics(model, data, VectorRef(qs[h]), VectorRef(vs[h]));
    pinocchio::Force total = pinocchio::Force::Zero();
    for (pinocchio::JointIndex i = 1; i < static_cast<pinocchio::JointIndex>(model.njoints); ++i) {
      total += data.oMi[i].act(model.inertias[i] * data.v[i]);
    }
    momenta.row(static_cast<Eigen::Index>(h)) = total.toVector().transpose();
  }
  return {qs, vs, momenta};
}

std::vector<std::pair<int, int>> RobotViews::sizes() const {
  std::vector<std::pair<int, int>> out;
  for (const pinocchio::Model& model : models_->robots) out.emplace_back(model.nq, model.nv);
  return out;
}

}  // namespace gjmctl
