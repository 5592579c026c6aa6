// The capture scene's compliant plant, compiled (gjmctl.capture.plant.CompliantScenePlant):
// robot and free target in one model with two free flyers, the joint torques held, the
// hand's shapes pressing on the target's by a spring–damper with smoothed Coulomb
// friction (gjmctl.capture.contact, docs/theory.md#compliant-contact), integrated by
// the plants' error-controlled RKMK4 with the impulse ∫F dt carried beside v.
//
// The same arithmetic as the Python plant, stage by stage: Pinocchio's ABA and
// integrate, coal's distance, collision and contact patch for each pair (hand shape,
// target), the patch's area centroid as the point of a flat contact. In Python each
// RK4 stage pays some thirty small NumPy calls per overlapping shape; here it is one
// C++ call per interval.

#pragma once

#include "model_arrays.hpp"
#include "step_control.hpp"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace pybind11 {
class module_;
}  // namespace pybind11

namespace gjmctl {

/// One collision shape: a box (``size``: its full sides), a sphere (``size[0]``: its
/// radius) or a cylinder (``size[0]``: radius, ``size[1]``: length along its z) [m],
/// on the model's joint ``joint`` at ``placement`` (homogeneous 4×4) in its frame.
struct ShapeSpec {
  std::string kind;
  Eigen::Vector3d size;
  int joint;
  Eigen::Matrix4d placement;
};

/// The contact law (gjmctl.capture.contact.ContactLaw): k [N/m], c [N·s/m], μ, ε [m/s].
struct ContactLawSpec {
  double stiffness, damping, friction, slip;
};

/// One hold interval through the contact (gjmctl.capture.plant.Strike).
struct ContactInterval {
  VectorXd q, v;
  Eigen::Vector3d impulse;  ///< ∫ F dt on the hand over the interval [N·s]
  double peak_force;        ///< the largest |F| at the accepted steps' ends [N]
};

/// RKMK4 of the scene: q̇ = q·v, v̇ = ABA(q, v, [0; τ; 0] + Σ Jᵢᵀ Fᵢ), İ = Σ Fᵢ.
class ContactRK4 {
 public:
  /// ``scene``: the scene's model (its root and the target free flyers, revolute joints);
  /// ``hand``, ``target``: the shapes; ``tolerances``: where GJK and EPA stop for each
  /// pair (hand shape, target) [m] (gjmctl.capture.contact.geometry_tolerance).
  ContactRK4(const ModelArrays& scene, const std::vector<ShapeSpec>& hand,
             const ShapeSpec& target, const ContactLawSpec& law,
             const std::vector<double>& tolerances);
  ~ContactRK4();
  ContactRK4(const ContactRK4&) = delete;
  ContactRK4& operator=(const ContactRK4&) = delete;

  /// (v̇, F): the scene's acceleration and the contact's force on the hand [N] at (q, v)
  /// with the joint ``torque`` held.
  std::pair<VectorXd, Eigen::Vector3d> field(const VectorRef& q, const VectorRef& v,
                                             const VectorRef& torque);

  /// One hold interval of ``duration`` [s] from (q, v) with ``torque`` held, its steps
  /// error-controlled by ``control`` (step_control.hpp; the plant's are always adaptive);
  /// ``count`` carries the proposal in and out.
  ContactInterval interval(const VectorRef& q, const VectorRef& v, const VectorRef& torque,
                           double duration, const StepControl& control, StepCount& count);

 private:
  struct Scene;  // the pinocchio::Model and Data and coal's shapes, in contact_rk4.cpp
  std::unique_ptr<Scene> scene_;
};

/// Adds ContactRK4 to gjmctl._native (contact_bindings.cpp).
void bind_contact(pybind11::module_& module);

}  // namespace gjmctl
