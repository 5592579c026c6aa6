// The Pinocchio side of model_arrays.hpp: a pinocchio::Model rebuilt from the
// arrays (Pinocchio translation units only).

#pragma once

#include "model_arrays.hpp"

#include <pinocchio/multibody/model.hpp>

#include <vector>

namespace gjmctl {

/// Fill ``model`` (default-constructed) from ``arrays``: free-flyer root,
/// free-flyer and revolute joints; returns it.
///
/// Throws std::invalid_argument for lists of unequal length, a model without
/// a free-flyer base, a joint whose parent comes after it, a free flyer other
/// than the root unless ``free_flyers`` (a capture scene's target: the caller's
/// RK4 corrects each flyer's twist), or a joint kind other than these.
const pinocchio::Model& build(pinocchio::Model& model, const ModelArrays& arrays,
                              bool free_flyers = false);

/// Θ̇ = ξ + ½[Θ, ξ] + (1/12)[Θ, [Θ, ξ]] on the root free flyer (the first six
/// entries, se(3), bracket = Motion::cross), ξ on the joints: the rate of the
/// Lie-algebra coordinates that RKMK4 integrates (gjmctl.integrator.algebra_rate).
VectorXd algebra_rate(const VectorXd& theta, const VectorXd& velocity);

/// The same on each free flyer whose six coordinates start at an entry of ``flyers``.
VectorXd algebra_rate(const VectorXd& theta, const VectorXd& velocity,
                      const std::vector<int>& flyers);

}  // namespace gjmctl
