// The Pinocchio side of gjmctl._native's model (see model.hpp).
//
// The model is rebuilt with Model::addJoint, instantiated in the pin wheel's
// libpinocchio_default like every algorithm the module calls: no translation
// unit of the module instantiates Pinocchio's algorithms itself, which keeps
// its compile short.

#include "model.hpp"

#include <pinocchio/spatial/motion.hpp>

#include <cstddef>
#include <stdexcept>

namespace gjmctl {

namespace {

/// The joint of Pinocchio short name ``kind`` (``axis``: RevoluteUnaligned's).
pinocchio::JointModel joint_model(const std::string& kind, const Eigen::Vector3d& axis) {
  if (kind == "JointModelFreeFlyer") return pinocchio::JointModelFreeFlyer();
  if (kind == "JointModelRX") return pinocchio::JointModelRX();
  if (kind == "JointModelRY") return pinocchio::JointModelRY();
  if (kind == "JointModelRZ") return pinocchio::JointModelRZ();
  if (kind == "JointModelRevoluteUnaligned") return pinocchio::JointModelRevoluteUnaligned(axis);
  throw std::invalid_argument("joint type " + kind +
                              " is not supported (free-flyer and revolute joints only)");
}

}  // namespace

std::string pinocchio_version() { return PINOCCHIO_VERSION; }

void check_size(const char* name, Eigen::Index size, Eigen::Index expected) {
  if (size != expected) {
    throw std::invalid_argument(std::string(name) + " has " + std::to_string(size) +
                                " entries, expected " + std::to_string(expected));
  }
}

const pinocchio::Model& build(pinocchio::Model& model, const ModelArrays& arrays,
                              bool free_flyers) {
  const std::size_t n = arrays.kinds.size();
  if (arrays.parents.size() != n || arrays.axes.size() != n || arrays.placements.size() != n ||
      arrays.masses.size() != n || arrays.levers.size() != n || arrays.inertias.size() != n) {
    throw std::invalid_argument("the joint lists differ in length");
  }
  if (n == 0 || arrays.kinds[0] != "JointModelFreeFlyer") {
    throw std::invalid_argument("the model has no free-flyer base");
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0 && arrays.kinds[i] == "JointModelFreeFlyer" && !free_flyers) {
      // The RK4 loop's Lie-group correction acts on the root's twist only.
      throw std::invalid_argument("only the root joint may be a free flyer");
    }
    const int parent = arrays.parents[i];
    if (parent < 0 || static_cast<std::size_t>(parent) > i) {
      throw std::invalid_argument("every joint's parent must come before it");
    }
    const auto id = model.addJoint(
        static_cast<pinocchio::JointIndex>(parent), joint_model(arrays.kinds[i], arrays.axes[i]),
        pinocchio::SE3(arrays.placements[i]), "joint" + std::to_string(i + 1));
    // Assigned, not appended (appendBodyToJoint would recompute the lever as m·c/m).
    model.inertias[id] = pinocchio::Inertia(arrays.masses[i], arrays.levers[i],
                                            pinocchio::Symmetric3(arrays.inertias[i]));
  }
  check_size("armature", arrays.armature.size(), model.nv);
  model.armature = arrays.armature;
  model.gravity = pinocchio::Motion(arrays.gravity);
  return model;
}

VectorXd algebra_rate(const VectorXd& theta, const VectorXd& velocity) {
  return algebra_rate(theta, velocity, {0});
}

VectorXd algebra_rate(const VectorXd& theta, const VectorXd& velocity,
                      const std::vector<int>& flyers) {
  VectorXd rate = velocity;
  for (const int start : flyers) {
    const pinocchio::Motion base(theta.segment<6>(start));
    const pinocchio::Motion once = base.cross(pinocchio::Motion(velocity.segment<6>(start)));
    rate.segment<6>(start) += 0.5 * once.toVector() + base.cross(once).toVector() / 12.0;
  }
  return rate;
}

}  // namespace gjmctl
