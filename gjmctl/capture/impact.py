"""The impulsive impact of the hand on the target: a map from the velocity before to after.

At the instant of contact the configuration q stays and the velocity jumps by
``Δv = M⁻¹ Jᵀ Λ``, ``Λ`` the impulse on the hand at the contact point (the target takes
``−Λ``), ``J`` the relative point Jacobian of :meth:`CaptureScene.point_jacobian`. Seen at
the contact, the relative velocity jumps by ``G Λ`` with ``G = J M⁻¹ Jᵀ`` (the Delassus
matrix: the inverse of the inertia the two bodies present to each other there). With the
contact normal n (from the target towards the hand), Newton's restitution e and Coulomb's
friction μ (docs/theory.md#impact):

* the sticking impulse ``Λ₀ = G⁻¹ (u⁺ − u⁻)`` with ``u⁺ = −e (n·u⁻) n``: the points leave
  each other at e times the speed they met, and do not slide;
* if ``Λ₀`` lies outside the friction cone ``|Λ_t| ≤ μ Λ_n``, the points slide: the impulse
  is ``λ (n + μ d)`` on the cone's edge, d the unit direction of Λ₀'s tangential part (the
  friction opposes the sliding as the sticking impulse does, but no more than μ Λ_n), λ
  from the same normal restitution. (Λ stays in the plane of n and Λ₀: the sliding
  direction is taken as fixed through the impact, not integrated as Routh's method does.)

An impulse is internal: the scene's momentum does not change (tested to 1e-12). Without
friction and with e = 1 the kinetic energy does not change either; with e < 1 it loses
``½ (1 − e²) (n·u⁻)² / (nᵀ G n)``. A plastic impact (e = 0) never makes energy, sliding or
not. Newton's restitution with friction can (Kane's paradox: where G couples the normal and
tangential directions, restoring the normal velocity also drives the tangential one): of
2500 random strikes of robot A on the box with e in (0, 1), μ in (0, 1.5), 127 gained
energy (``tests/test_capture_impact.py`` shows one). A grasp is
plastic; give e > 0 with friction only where that is understood.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.capture.scene import CaptureScene
from gjmctl.exceptions import StateError
from gjmctl.plant import PlantState


class Impact(NamedTuple):
    """What an impact did."""

    after: PlantState
    """The scene's state just after: the same q, the new v."""
    impulse: np.ndarray
    """Λ, the impulse on the hand at the contact point, inertial frame, shape (3,) [N·s]."""
    approach: float
    """n·u⁻, the normal relative velocity before [m/s] (negative: the points approach)."""
    sliding: bool
    """The sticking impulse left the friction cone, so the points slide."""


def impulsive_impact(
    scene: CaptureScene,
    state: PlantState,
    point: np.ndarray,
    normal: np.ndarray,
    restitution: float = 0.0,
    friction: float = 0.3,
) -> Impact:
    """The velocity jump of an impact at ``point`` (module doc).

    Args:
        scene: The robot and the target.
        state: The scene's state just before.
        point: The contact point in the inertial frame, shape (3,) [m].
        normal: The contact normal from the target towards the hand, shape (3,) (normalized
            here).
        restitution: Newton's coefficient e in [0, 1].
        friction: Coulomb's coefficient μ ≥ 0.

    Returns:
        The impact; where the points do not approach (n·u⁻ ≥ 0) there is none: the
        impulse is zero and the state unchanged.

    Raises:
        StateError: ``normal`` is zero or not finite, ``restitution`` outside [0, 1] or
            ``friction`` negative.
    """
    normal = np.asarray(normal, dtype=float)
    length = float(np.linalg.norm(normal))
    if not (np.isfinite(length) and length > 0.0):
        raise StateError(f"the contact normal must be a finite nonzero 3-vector, got {normal!r}")
    if not 0.0 <= restitution <= 1.0:
        raise StateError(f"restitution e lies in [0, 1], got {restitution!r}")
    if not friction >= 0.0:
        raise StateError(f"friction mu is nonnegative, got {friction!r}")
    normal = normal / length
    jacobian = scene.point_jacobian(state.q, np.asarray(point, dtype=float))
    inverse = pin.computeMinverse(scene.model, scene.data, state.q)
    inverse = np.triu(inverse) + np.triu(inverse, 1).T  # Pinocchio fills the upper triangle
    before = jacobian @ state.v
    approach = float(normal @ before)
    if approach >= 0.0:
        return Impact(state, np.zeros(3), approach, False)
    delassus = jacobian @ inverse @ jacobian.T
    impulse = np.linalg.solve(delassus, -restitution * approach * normal - before)
    normal_part = float(normal @ impulse)
    tangential = impulse - normal_part * normal
    sliding = float(np.linalg.norm(tangential)) > friction * normal_part
    if sliding:
        edge = normal + friction * tangential / np.linalg.norm(tangential)
        impulse = edge * (-(1.0 + restitution) * approach / float(normal @ delassus @ edge))
    after = PlantState(state.q, state.v + inverse @ (jacobian.T @ impulse))
    return Impact(after, impulse, approach, sliding)
