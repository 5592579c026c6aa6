"""A transpose-type law's gains as the blocks the tuned design chooses (§tuned-design).

The blocks are the stiffnesses k_L and k_A, each axis of the dampings K_L and K_A, and
— for a redundant arm, or where the scenario gives one — the joint damping D. A choice
is a vector of factors on the scenario's gains, one per parameter, used in logarithms
by the search:

* k_L → f k_L, k_A → f k_A;
* K_L → S K_L S with S = diag(√f_x, √f_y, √f_z) (a diagonal K_L has its axis i times
  f_i; a full matrix stays symmetric positive definite), K_A likewise;
* D → f D; for a redundant arm without one, D starts as diag(H*(θ(0))) / T times
  :data:`JOINT_DAMPING_START`, so that every joint's share of μ is about that much.

Blocks named in ``keep`` stay as the scenario has them. :meth:`GainBlocks.scaled` is the
common scale κ of :mod:`gjmctl.design.scaling` applied to the free blocks only.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, NamedTuple

import numpy as np

from gjmctl.control.task import TaskSplit
from gjmctl.exceptions import GainError, UnknownNameError

#: The blocks, as ``[controller]`` keys.
BLOCKS = ("kL", "kA", "KL", "KA", "joint_damping")
#: Blocks whose factors scale as κ² under a common scale (the rest as κ).
STIFFNESSES = ("kL", "kA")
#: A redundant arm's starting joint damping: T d_i / H*_ii (its share of μ) [-].
JOINT_DAMPING_START = 0.05
#: Significant digits of the gains written (and run).
DIGITS = 6
AXES = "xyz"


class TaskGainMatrices(NamedTuple):
    """One choice of gains as the task-space matrices of the frozen loop."""

    stiffness: np.ndarray
    """K_e = diag(k_L E, k_A E) in task-row order [N/m, N·m]."""
    damping: np.ndarray
    """K_d = diag(K_L, K_A) in task-row order [N·s/m, N·m·s/rad]."""
    joint_damping: np.ndarray | None
    """D, shape (n, n), or ``None`` when the law has none [N·m·s/rad]."""


class GainBlocks(NamedTuple):
    """The scenario's gains and which parameters the design may change (module doc)."""

    split: TaskSplit
    """The law's linear and angular task rows."""
    stiffness: tuple[float, float]
    """The scenario's k_L [N/m] and k_A [N·m]."""
    linear_damping: np.ndarray
    """The scenario's K_L [N·s/m]."""
    angular_damping: np.ndarray
    """The scenario's K_A [N·m·s/rad]."""
    joint_damping: np.ndarray | None
    """D's diagonal the factor multiplies, shape (n,), or ``None`` (no joint damping)."""
    keep: frozenset[str]
    """The blocks kept as the scenario has them."""
    given_joint_damping: bool
    """Whether the scenario gives ``joint_damping`` (else it is the design's start)."""

    @property
    def names(self) -> tuple[str, ...]:
        """Each parameter's name: ``kL``, ``kA``, ``KL[x]`` …, ``KA[z]`` …, ``joint_damping``."""
        linear = tuple(f"KL[{AXES[axis]}]" for axis in self.split.linear_axes)
        angular = tuple(f"KA[{AXES[axis]}]" for axis in self.split.angular_axes)
        joint = ("joint_damping",) if self.joint_damping is not None else ()
        return ("kL", "kA", *linear, *angular, *joint)

    @property
    def block_of(self) -> tuple[str, ...]:
        """Each parameter's block (a name of :data:`BLOCKS`)."""
        return tuple(name.split("[")[0] for name in self.names)

    @property
    def free(self) -> np.ndarray:
        """Which parameters the design may change, shape (parameters,) bool."""
        return np.array([block not in self.keep for block in self.block_of])

    @property
    def powers(self) -> np.ndarray:
        """Each parameter's power of κ under a common scale: 2 for k_L, k_A, else 1."""
        return np.array([2.0 if block in STIFFNESSES else 1.0 for block in self.block_of])

    def scaled(self, factors: np.ndarray, scale: float) -> np.ndarray:
        """``factors`` with the free blocks scaled by κ (stiffnesses κ², dampings κ)."""
        return np.where(self.free, factors * scale**self.powers, factors)

    def matrices(self, factors: np.ndarray) -> TaskGainMatrices:
        """K_e, K_d (task-row order) and D for ``factors`` (module doc)."""
        linear, angular = len(self.split.linear_rows), len(self.split.angular_rows)
        root = np.sqrt(factors)
        left = root[2 : 2 + linear]
        right = root[2 + linear : 2 + linear + angular]
        stiffness = self.split.block_diag(
            factors[0] * self.stiffness[0] * np.eye(linear),
            factors[1] * self.stiffness[1] * np.eye(angular),
        )
        damping = self.split.block_diag(
            left[:, None] * self.linear_damping * left[None, :],
            right[:, None] * self.angular_damping * right[None, :],
        )
        joint = None
        if self.joint_damping is not None:
            joint = np.diag(factors[-1] * self.joint_damping)
        return TaskGainMatrices(stiffness, damping, joint)

    def overrides(self, factors: np.ndarray) -> dict[str, Any]:
        """``{"controller.key": value}`` of the gains ``factors`` choose, rounded (:data:`DIGITS`).

        Diagonal dampings are written as lists of their diagonals (one number where the
        block has one axis), full ones as matrices; the joint damping as one number per joint.
        """
        gains = self.matrices(factors)
        linear, angular = self.split.linear, self.split.angular
        values: dict[str, Any] = {
            "kL": _rounded(gains.stiffness[linear, linear][0, 0]),
            "kA": _rounded(gains.stiffness[angular, angular][0, 0]),
            "KL": _damping_value(gains.damping[linear, linear]),
            "KA": _damping_value(gains.damping[angular, angular]),
        }
        if gains.joint_damping is not None:
            values["joint_damping"] = [_rounded(d) for d in np.diag(gains.joint_damping)]
        return {f"controller.{key}": value for key, value in values.items()}


def gain_blocks(
    law: Any, spec: Any, start_inertia: np.ndarray, period: float, keep: Iterable[str] = ()
) -> GainBlocks:
    """The blocks of a transpose-type law (module doc).

    Args:
        law: The scenario's law (:class:`~gjmctl.control.TransposeLaw` or a subclass).
        spec: The scenario's ``[controller]`` section (which keys it gives).
        start_inertia: H* at the start configuration (a redundant arm's starting D) [kg·m²].
        period: The control period T [s].
        keep: Blocks kept as the scenario has them (names of :data:`BLOCKS`).

    Raises:
        UnknownNameError: A name in ``keep`` that is not a block.
        GainError: ``joint_damping`` kept where the scenario gives none.
    """
    keep = frozenset(check_keep(keep))
    given = getattr(spec, "joint_damping", None) is not None
    if "joint_damping" in keep and not given:
        raise GainError(
            "--keep joint_damping: the scenario gives no [controller] joint_damping to keep"
        )
    scenario = np.diag(law.joint_damping).copy()
    joint = None
    if np.any(scenario > 0.0):
        joint = scenario
    elif start_inertia.shape[0] > law.split.size and "joint_damping" not in keep:
        joint = JOINT_DAMPING_START * np.diag(start_inertia) / period  # a redundant arm
    gains = law.gains
    return GainBlocks(
        split=law.split,
        stiffness=(gains.position_stiffness, gains.orientation_stiffness),
        linear_damping=np.asarray(gains.linear_damping, dtype=float),
        angular_damping=np.asarray(gains.angular_damping, dtype=float),
        joint_damping=joint,
        keep=keep,
        given_joint_damping=given,
    )


def check_keep(keep: Iterable[str]) -> tuple[str, ...]:
    """The block names of ``keep``, each one of :data:`BLOCKS`.

    Raises:
        UnknownNameError: A name that is not a block (the closest offered, the valid ones).
    """
    names = tuple(name.strip() for name in keep if name.strip())
    for name in names:
        if name not in BLOCKS:
            raise UnknownNameError("gain block", name, BLOCKS)
    return names


def _rounded(value: float) -> float:
    return float(f"{float(value):.{DIGITS}g}")


def _damping_value(matrix: np.ndarray) -> float | list[float] | list[list[float]]:
    """A damping block as the scenario writes it: a number, a diagonal or a matrix."""
    if matrix.shape == (1, 1):
        return _rounded(matrix[0, 0])
    if np.array_equal(matrix, np.diag(np.diag(matrix))):
        return [_rounded(value) for value in np.diag(matrix)]
    return [[_rounded(value) for value in row] for row in matrix]
