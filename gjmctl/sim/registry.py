"""The laws and plants a scenario can name: small registries, one entry each.

A new law is one module in :mod:`gjmctl.control` plus one :class:`LawEntry`
here; a new plant one module plus one :class:`PlantEntry`. The scenario spec
takes its allowed ``law`` and ``plant`` words and each law's gain keys from
these tables, so validation and building cannot disagree.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from gjmctl.control import InverseLaw, TrackingLaw, TransposeLaw
from gjmctl.control.base import Controller
from gjmctl.robot import Robot
from gjmctl.trajectory import Trajectory

#: Constructor arguments of a law that are not scenario keys (given by the builder).
BUILDER_ARGUMENTS = frozenset({"robot", "v_max", "w_max"})


@dataclass(frozen=True)
class LawEntry:
    """A control law a scenario can name.

    Attributes:
        cls: The law's class; its constructor's keyword arguments (less
            :data:`BUILDER_ARGUMENTS`) are the scenario's ``[controller]`` keys.
        make: ``make(robot, trajectory, **gains)`` builds the law.
        cooperative: Whether each robot of a ``[coop]`` run can use it (the
            distributed law wraps transpose-type laws only).
        equation: The paper's equation number, e.g. ``"(18)"`` (empty if none).
    """

    cls: type
    make: Callable[..., Controller]
    cooperative: bool
    equation: str = ""

    def label(self, name: str) -> str:
        """``'transpose' (18)``: the name and its equation, for messages."""
        return f"{name!r} {self.equation}".strip()

    @property
    def gain_keys(self) -> tuple[str, ...]:
        """The ``[controller]`` keys this law takes."""
        parameters = inspect.signature(self.cls).parameters
        return tuple(name for name in parameters if name not in BUILDER_ARGUMENTS)

    @property
    def required_keys(self) -> tuple[str, ...]:
        """The ``[controller]`` keys this law cannot do without (no default)."""
        parameters = inspect.signature(self.cls).parameters
        return tuple(
            name
            for name, parameter in parameters.items()
            if name not in BUILDER_ARGUMENTS and parameter.default is inspect.Parameter.empty
        )


def _transpose(robot: Robot, trajectory: Trajectory, **gains: Any) -> Controller:
    return TransposeLaw(robot, **gains)


def _inverse(robot: Robot, trajectory: Trajectory, **gains: Any) -> Controller:
    return InverseLaw(robot, **gains)


#: Law name -> entry: the basic law (18), the tracking law (38), the inverse-GJM law.
LAWS: dict[str, LawEntry] = {
    "transpose": LawEntry(TransposeLaw, _transpose, cooperative=True, equation="(18)"),
    "tracking": LawEntry(
        TrackingLaw, TrackingLaw.for_trajectory, cooperative=True, equation="(38)"
    ),
    "inverse": LawEntry(InverseLaw, _inverse, cooperative=False),
}


@dataclass(frozen=True)
class PlantEntry:
    """A plant a scenario can name.

    Attributes:
        command: What the plant takes: ``"torque"`` or ``"rate"`` (joint-rate
            commands at T1 from a two-rate converter, eq. (40) / (48)).
        needs_rate_period: Whether ``[simulation] rate_period`` T1 is required.
        cooperative: Whether a ``[coop]`` run can use it.
        doc: One line for listings.
    """

    command: str
    needs_rate_period: bool
    cooperative: bool
    doc: str


#: Plant name -> entry; the plants themselves are built in :mod:`gjmctl.sim.build`.
PLANTS: dict[str, PlantEntry] = {
    "torque": PlantEntry("torque", False, True, "held torque, RK4 on Pinocchio's ABA"),
    "velocity_servo": PlantEntry(
        "rate", True, True, "joint velocity servos fed by the two-rate conversion"
    ),
    "discrete_model": PlantEntry(
        "torque", False, False, "the paper's implicit discrete analysis model (7)"
    ),
}
