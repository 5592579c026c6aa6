"""Exceptions raised by gjmctl.

Every exception a user can trigger derives from :class:`GjmctlError`, names the
file, field or frame at fault and, where there is a finite set of valid
choices, lists them. Pinocchio's own exceptions never reach the user for a
user mistake: they are caught and re-raised as one of these, ``from`` the
original so the cause stays visible in a traceback.

The word *error* is kept for pose errors in the control sense (e_L, e_A);
Python errors are called *exceptions* in this package's documentation.
"""

from __future__ import annotations

from collections.abc import Iterable


class GjmctlError(Exception):
    """Base class of every exception gjmctl raises on purpose."""


class ModelFileError(GjmctlError):
    """A robot description file is missing, unreadable or malformed."""


class ModelError(GjmctlError):
    """A robot description is readable but not a valid free-floating robot."""


class UnknownNameError(GjmctlError, KeyError):
    """A name (model, frame, arm, scenario, field, ...) is not one of the valid ones.

    Attributes:
        kind: What was looked up, e.g. ``"frame"``.
        name: The name asked for.
        valid: The names that would have been accepted.
    """

    def __init__(self, kind: str, name: str, valid: Iterable[str], where: str = "") -> None:
        self.kind = kind
        self.name = name
        self.valid = sorted(valid)
        location = f" in {where}" if where else ""
        super().__init__(
            f"unknown {kind} {name!r}{location}; valid {kind} names: {', '.join(self.valid)}"
        )

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])


class StateError(GjmctlError, ValueError):
    """A state vector (joint angles, rates, base pose) has the wrong size or values."""


class GainError(GjmctlError, ValueError):
    """A controller parameter (gain, saturation limit, period) is invalid.

    The message names the parameter and says what was expected.
    """


class ControllerError(GjmctlError, RuntimeError):
    """A controller cannot compute a command (e.g. an exactly singular GJM, a missing hold)."""


class TrajectoryError(GjmctlError, ValueError):
    """A desired trajectory's parameters are invalid (shape, duration, rotation)."""
