// A Pinocchio model as plain arrays: what gjmctl.native.model_arrays reads off
// a pin.Model, and what the compiled classes rebuild their own model from
// (gjmctl._native links Pinocchio's library, not its Python bindings, so a
// pin.Model cannot be passed as it is).
//
// This header names no Pinocchio type, so that the files without Pinocchio
// (the bindings, the laws and periods) compile in a unit of their own, in
// parallel with the Pinocchio files and without their headers (CMakeLists.txt).

#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace gjmctl {

using Eigen::VectorXd;
using VectorRef = Eigen::Ref<const VectorXd>;

/// Joints 1.. of a Pinocchio model (joint 0 is the universe), entry i of each
/// list for joint i + 1.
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

/// Throws std::invalid_argument unless ``size == expected``.
void check_size(const char* name, Eigen::Index size, Eigen::Index expected);

}  // namespace gjmctl
