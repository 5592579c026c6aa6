"""Exceptions of the cooperative subpackage (all :class:`gjmctl.GjmctlError` subclasses)."""

from __future__ import annotations

from gjmctl.exceptions import GjmctlError, ModelError


class GraspError(ModelError):
    """A grasp pose does not put the robot's hand on the object (or there is one per robot)."""


class ShareError(GjmctlError, ValueError):
    """Object shares A_h (method.md §7, (44)–(46)) that are not diagonal or do not sum to E."""


class RobotIndexError(GjmctlError, IndexError):
    """A robot index that is not one of the cooperative system's robots.

    Attributes:
        index: The index asked for.
        count: Number of robots M; the valid indices are 0, …, M − 1.
    """

    def __init__(self, index: object, count: int) -> None:
        self.index = index
        self.count = count
        valid = ", ".join(str(h) for h in range(count))
        super().__init__(
            f"unknown robot index {index!r}; this system has {count} robot(s), "
            f"valid robot indices: {valid}"
        )


class FaultError(GjmctlError, ValueError):
    """A robot breakdown that cannot happen: time outside the run, unknown mode, repeated."""
