"""A common scale of a transpose-type law's gains that keeps its damping ratio (§design).

Dampings are multiplied by s and stiffnesses by s²: K_L, K_A, D → sK and
k_L, k_A → s²k. Under zero momentum and no external force the closed loop with
the gains scaled by s at period T is the loop with the original gains at
period sT, run s times faster (θ(t) ↦ θ(st) scales θ̇ by s and θ̈, c*, τ by s²),
so the largest stable scale at T is T_max / T.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gjmctl.sim.sections import ControllerSpec

#: ``[controller]`` keys of the transpose-type laws scaled by s (dampings) and by s² (stiffnesses).
DAMPING_KEYS = ("KL", "KA", "joint_damping")
STIFFNESS_KEYS = ("kL", "kA")


def scaled_gains(spec: ControllerSpec, scale: float) -> dict[str, Any]:
    """``{"controller.key": value}`` overrides that scale ``spec``'s gains by s (module doc).

    Args:
        spec: The scenario's ``[controller]`` section (a transpose-type law).
        scale: The common scale s > 0 [-].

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
