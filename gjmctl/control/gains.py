"""Validation of controller gains, limits and periods.

Every control law validates its gains when it is made, with the helpers of
this module, so that a bad gain is reported once, by name, with what was
expected — never as a NaN torque many steps later.
"""

from __future__ import annotations

import math

import numpy as np

from gjmctl.exceptions import GainError

#: Largest |K − Kᵀ| accepted as symmetric, relative to max(1, max |K|).
SYMMETRY_TOLERANCE = 1e-9


def positive_scalar(value: float, name: str, unit: str = "") -> float:
    """A positive finite scalar gain.

    Args:
        value: The gain.
        name: Its name, for the message (e.g. ``"kL"``).
        unit: Its unit, for the message.

    Raises:
        GainError: ``value`` is not a real number, not finite or not > 0.
    """
    number = _real(value, name, "a positive finite scalar")
    if not (math.isfinite(number) and number > 0.0):
        raise GainError(f"gain {name} must be a positive finite scalar{_unit(unit)}, got {value!r}")
    return number


def nonnegative_scalar(value: float, name: str, unit: str = "") -> float:
    """A finite scalar ≥ 0 (e.g. α_L of eq. (38), a maximum speed).

    Raises:
        GainError: ``value`` is not a real number, not finite or negative.
    """
    number = _real(value, name, "a finite scalar >= 0")
    if not (math.isfinite(number) and number >= 0.0):
        raise GainError(f"{name} must be a finite scalar >= 0{_unit(unit)}, got {value!r}")
    return number


def unit_interval(value: float, name: str) -> float:
    """A scalar in [0, 1) (γ_L, γ_A of eq. (38)).

    Raises:
        GainError: ``value`` is not a real number in [0, 1).
    """
    number = _real(value, name, "a scalar in [0, 1)")
    if not (0.0 <= number < 1.0):
        raise GainError(f"{name} must satisfy 0 <= {name} < 1, got {value!r}")
    return number


def saturation_limit(value: float, name: str, unit: str = "") -> float:
    """A saturation limit e_Lmax or e_Amax (eq. (34)(35)): > 0, ``inf`` meaning none.

    Raises:
        GainError: ``value`` is not a real number > 0 (NaN included).
    """
    number = _real(value, name, "a positive number or inf")
    if not number > 0.0:
        raise GainError(f"{name} must be > 0 (inf: no saturation){_unit(unit)}, got {value!r}")
    return number


def spd_matrix(value: float | np.ndarray, name: str, size: int, unit: str = "") -> np.ndarray:
    """A symmetric positive definite gain matrix given as a scalar, a diagonal or a matrix.

    Args:
        value: A scalar s (meaning s E), a diagonal of length ``size`` or a
            ``size`` × ``size`` matrix.
        name: The gain's name, for the message (e.g. ``"KL"``).
        size: The task dimension it acts on (number of linear or angular rows).
        unit: Its unit, for the message.

    Returns:
        The matrix, shape (size, size), exactly symmetric.

    Raises:
        GainError: Wrong shape, not finite, not symmetric or not positive definite.
    """
    expected = (
        f"a positive scalar, a diagonal of length {size} or a symmetric positive definite "
        f"{size}x{size} matrix{_unit(unit)}"
    )
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GainError(f"gain {name} must be {expected}, got {value!r}") from exc
    if array.ndim == 0:
        matrix = float(array) * np.eye(size)
    elif array.shape == (size,):
        matrix = np.diag(array)
    elif array.shape == (size, size):
        matrix = array
    else:
        raise GainError(f"gain {name} must be {expected}; got an array of shape {array.shape}")
    if not np.all(np.isfinite(matrix)):
        raise GainError(f"gain {name} must be finite, got {value!r}")
    scale = max(1.0, float(np.abs(matrix).max(initial=0.0)))
    if np.abs(matrix - matrix.T).max(initial=0.0) > SYMMETRY_TOLERANCE * scale:
        raise GainError(f"gain {name} must be symmetric, got {matrix.tolist()}")
    matrix = 0.5 * (matrix + matrix.T)
    if size and float(np.linalg.eigvalsh(matrix)[0]) <= 0.0:
        raise GainError(
            f"gain {name} must be positive definite; its eigenvalues are "
            f"{np.linalg.eigvalsh(matrix).tolist()}"
        )
    return matrix


def _real(value: float, name: str, expected: str) -> float:
    if isinstance(value, bool):
        raise GainError(f"{name} must be {expected}, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise GainError(f"{name} must be {expected}, got {value!r}") from exc


def _unit(unit: str) -> str:
    return f" [{unit}]" if unit else ""
