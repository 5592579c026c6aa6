// The Pinocchio and coal side of the compiled compliant plant (see contact_rk4.hpp).
//
// Each stage, as gjmctl.capture.plant.CompliantScenePlant's field: forward kinematics
// at q, coal's signed distance of each (hand shape, target) pair with GJK and EPA
// stopping at the pair's tolerance; for each pair that overlaps the force of
// gjmctl.capture.contact at the nearest points' midpoint (a sphere) or the contact
// patch's area centroid (a flat shape), applied through the relative point Jacobian;
// then ABA with the held torques and the contact's joint force. The RK4 stages and
// the error estimate are gjmctl.integrator.lie_rk4_pair's, with both free flyers'
// brackets; the steps are the plants' one rule (step_control.hpp).

#include "contact_rk4.hpp"
#include "model.hpp"

#include <coal/collision.h>
#include <coal/contact_patch.h>
#include <coal/distance.h>
#include <coal/shape/geometric_shapes.h>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gjmctl {

using Eigen::Vector3d;

/// A shape placed on its joint, and (a hand's) coal's requests for its pair with the target.
struct PlacedShape {
  std::shared_ptr<coal::CollisionGeometry> geometry;
  bool sphere;
  pinocchio::JointIndex joint;
  pinocchio::SE3 placement;
  coal::DistanceRequest distance;
  coal::CollisionRequest collision{coal::CONTACT, 1};
};

namespace {

/// coal's geometry of a ShapeSpec.
std::shared_ptr<coal::CollisionGeometry> geometry(const ShapeSpec& spec) {
  if (spec.kind == "box") return std::make_shared<coal::Box>(spec.size);
  if (spec.kind == "sphere") return std::make_shared<coal::Sphere>(spec.size[0]);
  if (spec.kind == "cylinder") return std::make_shared<coal::Cylinder>(spec.size[0], spec.size[1]);
  throw std::invalid_argument("shape " + spec.kind + " is not supported (box, sphere, cylinder)");
}

/// ``spec`` on its joint; GJK and EPA to stop at ``tolerance`` [m] on its pair.
PlacedShape placed(const ShapeSpec& spec, int njoints, double tolerance) {
  if (spec.joint < 0 || spec.joint >= njoints) {
    throw std::invalid_argument("a shape's joint " + std::to_string(spec.joint) +
                                " is not one of the model's");
  }
  PlacedShape out{geometry(spec), spec.kind == "sphere",
                  static_cast<pinocchio::JointIndex>(spec.joint), pinocchio::SE3(spec.placement)};
  out.distance.gjk_tolerance = out.distance.epa_tolerance = tolerance;
  out.collision.enable_contact = true;  // as coal's Python default, for the patches
  out.collision.distance_upper_bound = std::numeric_limits<double>::infinity();
  out.collision.gjk_tolerance = out.collision.epa_tolerance = tolerance;
  return out;
}

coal::Transform3s transform(const pinocchio::SE3& placement) {
  return coal::Transform3s(placement.rotation(), placement.translation());
}

}  // namespace

struct ContactRK4::Scene {
  Scene(const ModelArrays& arrays, const std::vector<ShapeSpec>& hand_specs,
        const ShapeSpec& target_spec, const ContactLawSpec& contact_law,
        const std::vector<double>& tolerances)
      : data(build(model, arrays, true)),
        target(placed(target_spec, model.njoints, 0.0)),
        law(contact_law),
        force(VectorXd::Zero(model.nv)),
        jacobian(Eigen::MatrixXd::Zero(6, model.nv)),
        relative(Eigen::MatrixXd::Zero(3, model.nv)) {
    if (tolerances.size() != hand_specs.size()) {
      throw std::invalid_argument("one tolerance for each hand shape's pair with the target");
    }
    for (std::size_t i = 0; i < hand_specs.size(); ++i) {
      hand.push_back(placed(hand_specs[i], model.njoints, tolerances[i]));
    }
    for (int j = 1; j < model.njoints; ++j) {
      if (model.nvs[j] == 6) flyers.push_back(model.idx_vs[j]);
    }
  }

  /// Where the force of an overlapping pair acts (gjmctl.capture.contact._patch_centre).
  Vector3d patch_centre(const PlacedShape& shape, const coal::Transform3s& at,
                        const coal::Transform3s& target_at, const Vector3d& nearest) const {
    coal::CollisionResult collision;
    coal::collide(shape.geometry.get(), at, target.geometry.get(), target_at, shape.collision,
                  collision);
    if (!collision.isCollision()) return nearest;  // touching at rounding level
    coal::ContactPatchResult patches(patch_request);
    coal::computeContactPatch(shape.geometry.get(), at, target.geometry.get(), target_at,
                              collision, patch_request, patches);
    if (patches.numContactPatches() == 0) return nearest;
    const coal::ContactPatch& patch = patches.getContactPatch(0);
    const std::size_t n = patch.size();
    if (n < 2) return nearest;
    Vector3d mean = Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i) mean += patch.getPoint(i);
    mean /= static_cast<double>(n);
    if (n == 2) return mean;
    const Vector3d origin = patch.getPoint(0);
    double area = 0.0;
    Vector3d moment = Vector3d::Zero();
    for (std::size_t i = 1; i + 1 < n; ++i) {  // the fan of triangles from the first corner
      const Vector3d a = patch.getPoint(i), b = patch.getPoint(i + 1);
      const double piece = (a - origin).cross(b - origin).norm();
      area += piece;
      moment += piece * ((origin + a + b) / 3.0);
    }
    if (!(area > 0.0)) return mean;  // the corners on one line
    return moment / area;
  }

  /// Σ Jᵢᵀ Fᵢ into ``pushed`` and Σ Fᵢ into ``total`` at (q, v) (gjmctl.capture.contact).
  void contact(const VectorXd& q, const Eigen::Ref<const VectorXd>& v, VectorXd& pushed,
               Vector3d& total) {
    pinocchio::forwardKinematics(model, data, q);
    const coal::Transform3s target_at = transform(data.oMi[target.joint] * target.placement);
    pushed.setZero(model.nv);
    total.setZero();
    bool jacobians = false;
    for (const PlacedShape& shape : hand) {
      const coal::Transform3s at = transform(data.oMi[shape.joint] * shape.placement);
      coal::DistanceResult result;
      const double distance = coal::distance(shape.geometry.get(), at, target.geometry.get(),
                                             target_at, shape.distance, result);
      if (!(distance < 0.0)) continue;  // apart: no force
      if (!jacobians) {
        pinocchio::computeJointJacobians(model, data, q);
        jacobians = true;
      }
      Vector3d point = 0.5 * (result.nearest_points[0] + result.nearest_points[1]);
      const Vector3d normal = -result.normal;  // coal's runs from the hand into the target
      if (!shape.sphere) point = patch_centre(shape, at, target_at, point);
      relative.setZero();
      for (const auto& [body, sign] : {std::pair{shape.joint, 1.0}, std::pair{target.joint, -1.0}}) {
        jacobian.setZero();
        pinocchio::getJointJacobian(model, data, body, pinocchio::LOCAL_WORLD_ALIGNED, jacobian);
        const Vector3d lever = point - data.oMi[body].translation();
        relative += sign * (jacobian.topRows<3>() - pinocchio::skew(lever) * jacobian.bottomRows<3>());
      }
      const Vector3d u = relative * v;
      const double approach = normal.dot(u);
      const double pushing =
          std::max(0.0, law.stiffness * -distance - law.damping * approach);
      const Vector3d sliding = u - approach * normal;
      const double speed = std::sqrt(sliding.dot(sliding) + law.slip * law.slip);
      const Vector3d f = pushing * normal - law.friction * pushing * sliding / speed;
      pushed += relative.transpose() * f;
      total += f;
    }
  }

  /// rate = [v̇; F] at (q, x = [v; ∫F dt]); the field of CompliantScenePlant.strike.
  void field(const VectorXd& q, const VectorXd& x, VectorXd& rate) {
    const Eigen::Index nv = model.nv;
    contact(q, x.head(nv), pushed, total);
    generalized = force + pushed;
    rate.resize(nv + 3);
    rate.head(nv) = pinocchio::aba(model, data, VectorRef(q), VectorRef(x.head(nv)),
                                   VectorRef(generalized), pinocchio::Convention::WORLD);
    rate.tail<3>() = total;
  }

  /// One RKMK4 step and its error estimate (gjmctl.integrator.lie_rk4_pair).
  double pair(const VectorXd& q, const VectorXd& x, const VectorXd& rate1, double step,
              VectorXd& q_out, VectorXd& x_out, VectorXd& rate_out) {
    const Eigen::Index nv = model.nv;
    k1 = step * x.head(nv);
    theta = 0.5 * k1;
    pinocchio::integrate(model, q, theta, stage);
    x2 = x + 0.5 * step * rate1;
    field(stage, x2, rate2);
    k2 = step * algebra_rate(theta, x2.head(nv), flyers);
    theta = 0.5 * k2;
    pinocchio::integrate(model, q, theta, stage);
    x3 = x + 0.5 * step * rate2;
    field(stage, x3, rate3);
    k3 = step * algebra_rate(theta, x3.head(nv), flyers);
    theta = k3;
    pinocchio::integrate(model, q, theta, stage);
    x4 = x + step * rate3;
    field(stage, x4, rate4);
    k4 = step * algebra_rate(theta, x4.head(nv), flyers);
    theta = (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
    pinocchio::integrate(model, q, theta, q_out);
    x_out = x + step / 6.0 * (rate1 + 2.0 * rate2 + 2.0 * rate3 + rate4);
    field(q_out, x_out, rate_out);
    k5 = step * algebra_rate(theta, x_out.head(nv), flyers);
    return std::max((k4 - k5).cwiseAbs().maxCoeff() / 6.0,
                    step * (rate4 - rate_out).cwiseAbs().maxCoeff() / 6.0);
  }

  /// Check the sizes and hold the torque: force = [0; torque; 0].
  void hold(const VectorRef& q, const VectorRef& v, const VectorRef& torque) {
    check_size("q", q.size(), model.nq);
    check_size("v", v.size(), model.nv);
    check_size("torque", torque.size(), model.nv - 12);
    force.setZero();
    force.segment(6, torque.size()) = torque;
  }

  pinocchio::Model model;  // filled by build() before data is made from it
  pinocchio::Data data;
  std::vector<PlacedShape> hand;
  PlacedShape target;
  ContactLawSpec law;
  std::vector<int> flyers;  // where each free flyer's six coordinates start in v
  coal::ContactPatchRequest patch_request;
  VectorXd force, pushed, generalized;  // [0; τ; 0], Σ Jᵢᵀ Fᵢ, their sum
  Vector3d total;
  Eigen::MatrixXd jacobian, relative;  // one joint's Jacobian (6, nv); the pair's J (3, nv)
  VectorXd stage, theta, k1, k2, k3, k4, k5, x2, x3, x4, rate2, rate3, rate4;  // pair()'s
};

ContactRK4::ContactRK4(const ModelArrays& scene, const std::vector<ShapeSpec>& hand,
                       const ShapeSpec& target, const ContactLawSpec& law,
             const std::vector<double>& tolerances)
    : scene_(std::make_unique<Scene>(scene, hand, target, law, tolerances)) {}

ContactRK4::~ContactRK4() = default;

std::pair<VectorXd, Eigen::Vector3d> ContactRK4::field(const VectorRef& q, const VectorRef& v,
                                                       const VectorRef& torque) {
  Scene& s = *scene_;
  s.hold(q, v, torque);
  VectorXd x(s.model.nv + 3), rate;
  x << v, Eigen::Vector3d::Zero();
  s.field(q, x, rate);
  return {rate.head(s.model.nv), rate.tail<3>()};
}

ContactInterval ContactRK4::interval(const VectorRef& q0, const VectorRef& v0,
                                     const VectorRef& torque, double duration,
                                     const StepControl& control, StepCount& count) {
  Scene& s = *scene_;
  s.hold(q0, v0, torque);
  const Eigen::Index nv = s.model.nv;
  s.stage.resize(s.model.nq);
  VectorXd q = q0, x(nv + 3), rate, q_next(s.model.nq), x_next, rate_next;
  x << v0, Eigen::Vector3d::Zero();
  s.field(q, x, rate);
  double peak = 0.0;
  const auto accept = [&](double) {
    q.swap(q_next);
    x.swap(x_next);
    rate.swap(rate_next);
    peak = std::max(peak, rate.tail<3>().norm());  // F at the accepted step's end
  };
  step_interval(
      duration, control, count,
      [&](double step) { return s.pair(q, x, rate, step, q_next, x_next, rate_next); }, accept);
  return {q, x.head(nv), x.tail<3>(), peak};
}

}  // namespace gjmctl
