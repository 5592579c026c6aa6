"""The settling time gains predict from their start errors and slowest decay (§tuned-design).

A stationary target far away is first approached with saturated errors (34)(35), at about
the speed where the damping wrench balances the saturated stiffness wrench, then the
errors decay as the slowest mode of the frozen loops, at σ:

* position: ē_L = e_Lmax ê, so ξ_L ≈ k_L e_Lmax K_L⁻¹ ê and the distance shrinks at
  v_L = k_L e_Lmax êᵀ K_L⁻¹ ê until it is e_Lmax; then ln(e_Lmax / (F e_L(0))) / σ more
  to F e_L(0), F = :data:`~gjmctl.design.trials.SETTLING_FRACTION`;
* orientation, by the angle φ of the error: saturated while 2 sin(φ/2) > e_Amax, with
  ‖ē_A‖ = e_Amax cos(φ/2), so φ̇ ≈ −k_A e_Amax cos(φ/2) êᵀ K_A⁻¹ ê, which takes
  [G(φ(0)) − G(φ_s)] / (k_A e_Amax êᵀ K_A⁻¹ ê), G(φ) = 2 ln(sec(φ/2) + tan(φ/2)), down to
  φ_s = 2 asin(e_Amax/2); then ln(sin φ_s / (F ‖e_A‖_max)) / σ more.

The prediction is the later of the two. An error that is not saturated takes the decay
alone, ln(1/F)/σ, and one that is zero none; with no error at all at the start (a moving
target that starts at the frame) the decay alone, of the error the motion makes. It
ranks choices; the runs measure them (:mod:`gjmctl.design.trials`).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from gjmctl.control.task import task_error
from gjmctl.design.trials import SETTLING_FRACTION


class Approach(NamedTuple):
    """The start errors of a run and their saturations (module doc)."""

    linear: np.ndarray
    """e_L(0) on the task's linear axes [m]."""
    angular: np.ndarray
    """e_A(0) on the task's angular axes [-]."""
    angle: float
    """φ(0), the angle of the orientation error [rad]."""
    position_limit: float
    """e_Lmax of eq. (34) [m] (``inf``: none)."""
    orientation_limit: float
    """e_Amax of eq. (35) [-] (``inf``: none)."""


def start_approach(law: Any, state: Any, target: Any) -> Approach:
    """The start errors of ``law`` at ``state`` against ``target``, and its saturations."""
    errors = task_error(state, target, law.split)
    orientation = errors.error.orientation[list(law.split.angular_axes)]
    angle = 2.0 * math.asin(min(1.0, math.sqrt(errors.axes_squared / 8.0)))  # ‖E_A‖ = 2√2 sin(φ/2)
    return Approach(
        errors.error.position[list(law.split.linear_axes)],
        orientation,
        angle,
        float(law.eL_max),
        float(law.eA_max),
    )


def predicted_settling(
    approach: Approach,
    stiffness: tuple[float, float],
    linear_damping: np.ndarray,
    angular_damping: np.ndarray,
    rate: float,
) -> float:
    """The predicted settling time of the gains (module doc) [s]; ``inf`` for σ ≤ 0.

    Args:
        approach: The start errors and saturations.
        stiffness: k_L [N/m], k_A [N·m].
        linear_damping: K_L [N·s/m].
        angular_damping: K_A [N·m·s/rad].
        rate: σ, the slowest decay rate of the frozen loops [1/s].
    """
    if not rate > 0.0:
        return math.inf
    decay = -math.log(SETTLING_FRACTION) / rate  # an error not saturated: the decay alone
    distance, angle = float(np.linalg.norm(approach.linear)), approach.angle
    times = [decay if distance > 0.0 else 0.0, decay if angle > 0.0 else 0.0]
    if distance > approach.position_limit:
        speed = stiffness[0] * approach.position_limit * _along(linear_damping, approach.linear)
        tail = math.log(approach.position_limit / (SETTLING_FRACTION * distance)) / rate
        times[0] = (distance - approach.position_limit) / speed + tail
    if 2.0 * math.sin(angle / 2.0) > approach.orientation_limit:
        below = 2.0 * math.asin(approach.orientation_limit / 2.0)
        mobility = _along(angular_damping, approach.angular)
        speed = stiffness[1] * approach.orientation_limit * mobility
        largest = 1.0 if angle > math.pi / 2.0 else math.sin(angle)
        tail = math.log(max(math.sin(below) / (SETTLING_FRACTION * largest), 1.0)) / rate
        times[1] = (_secant_integral(angle) - _secant_integral(below)) / speed + tail
    return max(times) or decay  # no error at the start (a moving target): the one it makes


def _along(damping: np.ndarray, error: np.ndarray) -> float:
    """êᵀ K⁻¹ ê for the unit direction ê of ``error`` (a mobility along it) [1/(N·s/m)]."""
    length = float(np.linalg.norm(error))
    if length == 0.0:
        return float(1.0 / np.linalg.eigvalsh(damping)[-1])
    direction = error / length
    return float(direction @ np.linalg.solve(damping, direction))


def _secant_integral(angle: float) -> float:
    """G(φ) = ∫₀^φ sec(t/2) dt = 2 ln(sec(φ/2) + tan(φ/2)) [-]."""
    half = angle / 2.0
    return 2.0 * math.log(1.0 / math.cos(half) + math.tan(half))
