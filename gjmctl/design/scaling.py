"""A common scale of a transpose-type law's gains that keeps its damping ratio (§design).

Dampings are multiplied by κ and stiffnesses by κ²: K_L, K_A, D → κK and
k_L, k_A → κ²k. Under zero momentum and no external force the closed loop with
the gains scaled by κ at period T is the loop with the original gains at
period κT, run κ times faster (θ(t) ↦ θ(κt) scales θ̇ by κ and θ̈, c*, τ by κ²),
so the largest stable scale at T is T_max / T.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gjmctl.sim.sections import ControllerSpec

#: ``[controller]`` keys of the transpose-type laws scaled by κ (dampings) and by κ² (stiffnesses).
DAMPING_KEYS = ("KL", "KA", "joint_damping")
STIFFNESS_KEYS = ("kL", "kA")


def scaled_gains(spec: ControllerSpec, scale: float) -> dict[str, Any]:
    """``{"controller.key": value}`` overrides that scale ``spec``'s gains by κ (module doc).

    Args:
        spec: The scenario's ``[controller]`` section (a transpose-type law).
        scale: The common scale κ > 0 [-].

    Returns:
        Overrides for :meth:`~gjmctl.sim.spec.Scenario.with_overrides`, for the
        keys the section gives (scalars stay scalars, lists and matrices keep
        their shape).
    """
    factors = {**dict.fromkeys(DAMPING_KEYS, scale), **dict.fromkeys(STIFFNESS_KEYS, scale**2)}
    overrides = {}
    for key, factor in factors.items():
        value = getattr(spec, key, None)
        if value is not None:
            scaled = np.asarray(value, dtype=float) * factor
            overrides[f"controller.{key}"] = scaled.item() if scaled.ndim == 0 else scaled.tolist()
    return overrides
