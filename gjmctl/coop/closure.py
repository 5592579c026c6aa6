"""The team's grasp closing on a moving object: the plastic closure into the tree (§closure).

Before the grasp the object flies free, tumbling at the twist ξ⁻ (its centre's velocity and
its angular velocity), and the robots are at rest. The grasp welds every hand to the object
at once; the weld's impulse is internal, so the momentum of every body together is kept,
and it is plastic: no body keeps a velocity the welds do not allow. Among the motions of
the cooperative tree (its velocity u, the object's twist then the joint rates,
:mod:`gjmctl.coop.system`) the one the impulse gives is the one nearest the motion before
in the kinetic-energy metric, and it has the generalized momentum of the motion before:

    M(q) u⁺ = Σ_b J_bᵀ h_b⁻ = [I_o ξ⁻_o; 0],

h_b⁻ each body's momentum before (the object's alone: I_o ξ⁻_o, its spatial inertia and
twist in its own frame; the robots are still), J_b the tree Jacobian of body b (the
object's is [E 0], the tree's root), M the tree's joint-space inertia. The tree's momentum
after is the object's before; the kinetic energy the closure takes is
½ ξ⁻ᵀ I_o ξ⁻ − ½ u⁺ᵀ M u⁺ ≥ 0. For one robot this is the single robot's grasp
(:func:`gjmctl.capture.grasp.close_grasp`); ``tests/test_coop_closure.py`` checks it is.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.coop.system import CooperativeSystem
from gjmctl.dynamics import inverse_mass_matrix


class TeamClosure(NamedTuple):
    """The tree's velocity after the team's grasp closed on the moving object."""

    v: np.ndarray
    """u⁺: the object's twist (its frame, LOCAL) then the joint rates, tree order."""
    energy_lost: float
    """Kinetic energy the plastic closure took [J]."""
    object_twist: np.ndarray
    """The object's twist after, [v; ω] in world axes [m/s, rad/s]."""


def close_on_moving_object(
    tree: CooperativeSystem, q: np.ndarray, velocity: np.ndarray, spin: np.ndarray
) -> TeamClosure:
    """The plastic closure of the team's grasp on the object at ``q`` (module doc).

    Args:
        tree: The cooperative tree (the grasps it holds are the welds).
        q: Its configuration at the closure.
        velocity: The object's centre's velocity before, world axes [m/s].
        spin: Its angular velocity before, world axes [rad/s].
    """
    model, data = tree.model, tree.model.createData()
    rotation = pin.XYZQUATToSE3(q[:7]).rotation
    before = np.concatenate([rotation.T @ np.asarray(velocity), rotation.T @ np.asarray(spin)])
    inertia = tree.obj.spatial_inertia.matrix()  # about the object's CoM, its frame
    momentum = np.zeros(model.nv)
    momentum[:6] = inertia @ before
    after = inverse_mass_matrix(model, data, q) @ momentum
    # ½ u⁺ᵀ M u⁺ = ½ u⁺ᵀ p, since M u⁺ = p
    lost = 0.5 * float(before @ inertia @ before) - 0.5 * float(after @ momentum)
    twist = np.concatenate([rotation @ after[:3], rotation @ after[3:6]])
    return TeamClosure(after, lost, twist)
