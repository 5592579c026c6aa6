"""The impulsive impact of the hand on the target: a map from the velocity before to after.

At the instant of contact the configuration q stays and the velocity jumps by
``Δv = M⁻¹ Jᵀ Λ``, ``Λ`` the impulse on the hand at the contact point (the target takes
``−Λ``), ``J`` the relative point Jacobian of :meth:`CaptureScene.point_jacobian`. Seen at
the contact, the relative velocity u moves with the impulse as ``du = G dΛ``,
``G = J M⁻¹ Jᵀ`` (the Delassus matrix: the inverse of the inertia the two bodies present to
each other there). With the contact normal n (from the target towards the hand), Coulomb's
friction μ and Stronge's energetic restitution e (docs/theory.md#impact):

* the impact is followed along the normal impulse p (Routh's method): while the points
  slide, ``dΛ/dp = n − μ u_t/|u_t|`` (the friction opposes the sliding, at its limit); where
  they stick and the cone can keep them so, ``dΛ/dp = n + s`` with s the tangential rate that
  keeps u_t = 0; where it cannot, they start to slide in the direction d that the friction
  −μ d itself drives (Tᵀ G (n − μ d) parallel to d);
* it compresses until ``n·u = 0``, the normal force having done the work ``−W_c``; it
  restores until the normal force has given back ``e² W_c``.

Without friction this is ``Λ = −(1 + e)(n·u⁻)/(nᵀGn) n`` and e is also Newton's and
Poisson's coefficient. An impulse is internal: the scene's momentum does not change (tested to
1e-12); the energetic coefficient never makes energy (a frictionless strike loses
``½ (1 − e²)(n·u⁻)²/(nᵀGn)``), which Newton's restitution with friction can (Kane's
paradox). It is the rigid limit of a compliant contact with a normal spring and Coulomb
friction: a stiff run of :mod:`gjmctl.capture.contact` meets it (docs/experiments.md#impact).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from gjmctl.capture.scene import CaptureScene
from gjmctl.dynamics import inverse_mass_matrix
from gjmctl.exceptions import StateError
from gjmctl.plant import PlantState

#: Normal-impulse increments of Routh's integration (midpoint rule), per plastic frictionless
#: impulse (or per impulse that stops the sliding, if larger): robot A's strike on the box
#: moves by 2e-7 relative from 250 to 4000, 1.6e-8 at 1000.
STEPS = 500


#: A tangential speed below this fraction of |u| is the rounding a stick leaves, not a slide.
SLIDING = 1e-12


class Impact(NamedTuple):
    """What an impact did."""

    after: PlantState
    """The scene's state just after: the same q, the new v."""
    impulse: np.ndarray
    """Λ, the impulse on the hand at the contact point, inertial frame, shape (3,) [N·s]."""
    approach: float
    """n·u⁻, the normal relative velocity before [m/s] (negative: the points approach)."""
    sliding: bool
    """The points still slide as they separate (|u_t⁺| above 1e-6 of |n·u⁻|)."""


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
        restitution: Stronge's energetic coefficient e in [0, 1].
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
    inverse = inverse_mass_matrix(scene.model, scene.data, state.q)
    before = jacobian @ state.v
    approach = float(normal @ before)
    if approach >= 0.0:
        return Impact(state, np.zeros(3), approach, False)
    delassus = jacobian @ inverse @ jacobian.T
    if friction == 0.0:
        impulse = normal * (-(1.0 + restitution) * approach / float(normal @ delassus @ normal))
    else:
        impulse = ImpulseProcess(delassus, normal, friction).run(before, restitution)
    final = before + delassus @ impulse
    tangential = final - float(normal @ final) * normal
    sliding = friction > 0.0 and float(np.linalg.norm(tangential)) > 1e-6 * -approach
    after = PlantState(state.q, state.v + inverse @ (jacobian.T @ impulse))
    return Impact(after, impulse, approach, sliding)


class ImpulseProcess:
    """Routh's integration of an impact along its normal impulse (module doc).

    Args:
        delassus: G, shape (3, 3) [m/s per N·s].
        normal: n, unit.
        friction: μ > 0.
    """

    def __init__(self, delassus: np.ndarray, normal: np.ndarray, friction: float) -> None:
        self.delassus, self.normal, self.friction = delassus, normal, friction
        _, _, rows = np.linalg.svd(normal[None, :])
        self.tangent = rows[1:].T  # (3, 2): an orthonormal basis of the tangent plane
        self._tangent_inverse = np.linalg.inv(self.tangent.T @ delassus @ self.tangent)
        self._normal_drive = self.tangent.T @ delassus @ normal  # how n pushes u_t

    def rate(self, relative: np.ndarray, horizon: float) -> np.ndarray:
        """dΛ/dp at the relative velocity u, held over the next ``horizon`` of p [N·s]."""
        normal, friction, tangent = self.normal, self.friction, self.tangent
        sliding = tangent @ (tangent.T @ relative)  # u_t, in the plane to the last bit
        speed = float(np.linalg.norm(sliding))
        if speed > SLIDING * float(np.linalg.norm(relative)):  # not rounding left by a stick
            slide = normal - friction * sliding / speed
            ahead = sliding + horizon * (self.delassus @ slide)
            ahead -= float(normal @ ahead) * normal
            if float(ahead @ sliding) > 0.0:  # still sliding the same way after the horizon
                return slide
        # the tangential rate that brings u_t to zero at the horizon and keeps it there
        wanted = -self._normal_drive - (self.tangent.T @ relative) / horizon
        stick = self.tangent @ (self._tangent_inverse @ wanted)
        if float(np.linalg.norm(stick)) <= friction:
            return normal + stick
        return normal - friction * self.onset  # the cone cannot hold them: they start to slide

    @functools.cached_property
    def onset(self) -> np.ndarray:
        """Where sticking points start to slide when the cone cannot hold them.

        The direction d whose friction −μ d drives u_t along d itself,
        ``Tᵀ G (n − μ d) = λ Tᵀ d`` with λ > 0 (found on a circle of 3600 directions, then by
        bisection).
        """
        tangent, delassus = self.tangent, self.delassus

        def drive(angle: float) -> tuple[float, float]:
            """(d × g, d · g) in the tangent plane, g = Tᵀ G (n − μ d)."""
            plane = np.array([np.cos(angle), np.sin(angle)])
            g = tangent.T @ delassus @ (self.normal - self.friction * (tangent @ plane))
            return plane[0] * g[1] - plane[1] * g[0], float(plane @ g)

        angles = np.linspace(0.0, 2.0 * np.pi, 3601)
        values = [drive(a) for a in angles]
        for k in range(3600):
            (cross, along), (after, _) = values[k], values[k + 1]
            if along > 0.0 and cross * after <= 0.0:
                low, high = angles[k], angles[k + 1]
                for _ in range(50):
                    middle = 0.5 * (low + high)
                    if drive(low)[0] * drive(middle)[0] <= 0.0:
                        high = middle
                    else:
                        low = middle
                return tangent @ np.array([np.cos(low), np.sin(low)])
        # no such direction (not met in the tests): slide against the rate that would stick
        stick = tangent @ (self._tangent_inverse @ -self._normal_drive)
        return -stick / np.linalg.norm(stick)

    def run(self, before: np.ndarray, restitution: float) -> np.ndarray:
        """Λ for the relative velocity ``before`` and the energetic coefficient e [N·s]."""
        normal, delassus = self.normal, self.delassus
        # the impulse that stops the approach without friction, or the sliding, if larger:
        # a fast slide into a slow approach must be followed until it stops (it may first
        # drive the points together: the friction's share of G pushes along n)
        plastic = -float(normal @ before) / float(normal @ delassus @ normal)
        sliding = float(np.linalg.norm(before - float(normal @ before) * normal))
        step = max(plastic, sliding / float(np.linalg.eigvalsh(delassus)[-1])) / STEPS
        relative, impulse = before.astype(float).copy(), np.zeros(3)
        work, compression = 0.0, None  # ∫ (n·u) dp, and −W_c once compression ends
        for _ in range(100 * STEPS):
            half = relative + 0.5 * step * (delassus @ self.rate(relative, step))
            rate = self.rate(half, 0.5 * step)  # the midpoint rule
            after = relative + step * (delassus @ rate)
            closing, opening = float(normal @ relative), float(normal @ after)
            gained = 0.5 * step * (closing + opening)
            if compression is None and opening >= 0.0:  # n·u crosses zero inside this step
                crossing = closing / (closing - opening)
                compression = work + 0.5 * crossing * step * closing  # −W_c
                # the rest of the step restores, n·u rising from 0 to `opening`: its work to
                # a fraction f of the step is ½ opening (f − crossing)² step / (1 − crossing)
                owed = -(restitution**2) * compression  # e² W_c
                if opening == 0.0:
                    return impulse + crossing * step * rate
                reach = crossing + np.sqrt(2.0 * owed * (1.0 - crossing) / (opening * step))
                if reach <= 1.0:
                    return impulse + reach * step * rate
            goal = None if compression is None else (1.0 - restitution**2) * compression
            if goal is not None and work + gained >= goal:
                fraction = 1.0 if gained <= 0.0 else min(1.0, max(0.0, (goal - work) / gained))
                return impulse + fraction * step * rate
            work, relative, impulse = work + gained, after, impulse + step * rate
        raise StateError(f"the impact did not end within {100 * STEPS} steps of Routh's method")
