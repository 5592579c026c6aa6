"""Checks of state inputs at the public boundary (``Robot.state``, ``state_at``, ``state_from_qv``).

They run once per call of a public constructor, never in the simulation's
per-period path (which makes its states with ``Robot.dynamics``, unchecked):

* a vector is a flat list or 1-D array of real numbers of the right length —
  not nested, complex, boolean or text (nothing is flattened or truncated);
* it is finite;
* the base quaternion ``q[3:7]`` has unit norm within
  :data:`QUATERNION_TOLERANCE` (Pinocchio would otherwise use a scaled
  rotation and give a wrong frame pose);
* joint rates above :data:`RATE_CHECKED` [rad/s] are accepted only while the
  kinetic energy stays finite.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gjmctl.exceptions import StateError

#: Largest | ‖quat‖ − 1 | accepted in a configuration q (``pin.integrate`` keeps it at ~1e-16).
QUATERNION_TOLERANCE = 1e-9
#: Joint rates [rad/s] above which a state's kinetic energy is checked to be finite.
RATE_CHECKED = 1e3


def real_vector(values: Any, size: int, name: str, what: str = "") -> np.ndarray:
    """``values`` as a float vector of ``size`` entries (itself when it already is one).

    Raises:
        StateError: Not a flat sequence of ``size`` real numbers (the message
            says what it is instead).
    """
    if isinstance(values, np.ndarray) and values.dtype == np.float64 and values.shape == (size,):
        return values
    try:
        array = np.asarray(values)
    except (ValueError, TypeError) as exc:  # ragged nesting
        raise StateError(
            f"{name} must be a list of {size} numbers{what}, got a ragged list"
        ) from exc
    if array.dtype.kind not in "iuf":
        kind = {"c": "complex", "b": "boolean", "U": "text", "S": "bytes", "O": "object"}.get(
            array.dtype.kind, array.dtype.name
        )
        raise StateError(f"{name} must be real numbers{what}, got {kind} entries")
    if array.ndim != 1:
        raise StateError(
            f"{name} must be a flat list of {size} numbers{what}, got an array of shape "
            f"{array.shape}"
        )
    if array.shape != (size,):
        raise StateError(f"{name} must have {size} entries{what}, got {array.size}")
    return array.astype(float, copy=False)


def finite_vector(vector: np.ndarray, name: str) -> np.ndarray:
    """``vector`` itself, after checking that it holds no NaN or ±inf.

    Raises:
        StateError: Names the first non-finite entry.
    """
    values = vector.tolist()
    if not all(map(math.isfinite, values)):
        index = next(i for i, x in enumerate(values) if not math.isfinite(x))
        raise StateError(f"{name} has non-finite entries: {name}[{index}] = {values[index]}")
    return vector


def unit_quaternion(q: np.ndarray, name: str = "q") -> np.ndarray:
    """``q`` itself, after checking that its base quaternion ``q[3:7]`` has unit norm.

    Raises:
        StateError: | ‖q[3:7]‖ − 1 | > :data:`QUATERNION_TOLERANCE` (the norm is given).
    """
    x, y, z, w = q[3:7].tolist()
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        raise StateError(
            f"{name}[3:7] = [{x:.6g}, {y:.6g}, {z:.6g}, {w:.6g}] (the base quaternion x, y, z, "
            f"w) has norm {norm:.12g}; it must be a unit quaternion (within "
            f"{QUATERNION_TOLERANCE:g}): divide it by its norm"
        )
    return q


def finite_energy(state: Any, rates: np.ndarray | None) -> Any:
    """``state`` itself, after checking its kinetic energy where the rates are large.

    Raises:
        StateError: Rates above :data:`RATE_CHECKED` whose kinetic energy is not finite.
    """
    largest = max(map(abs, rates.tolist()), default=0.0) if rates is not None else 0.0
    if largest > RATE_CHECKED:  # (a Python max: 0.3 µs, np.abs(...).max() 1.5 µs)
        energy = state.kinetic_energy
        if not math.isfinite(energy):
            raise StateError(
                f"joint rates up to {largest:.3g} rad/s give a kinetic energy of {energy}: "
                "too large to compute"
            )
    return state
