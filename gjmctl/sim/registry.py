"""The systems, laws and plants a scenario can name: small registries, one entry each.

A new law is one module in :mod:`gjmctl.control` plus one :class:`LawEntry` here; a new plant
one module plus one :class:`PlantEntry` (its builders named by ``"module:function"``, for one
robot and for cooperative robots); a new kind of system (as ``[coop]`` is) one builder plus one
:class:`SystemEntry`. Builders are named, not imported: :mod:`gjmctl.sim` never imports the
packages above it (:mod:`gjmctl.coop`), and a run loads only the builders it uses. The
scenario spec takes its allowed ``law`` and ``plant`` words and each law's gain keys from these
tables, so validation and building cannot disagree.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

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


#: How a run's control periods may be taken (``[simulation] route``, :mod:`gjmctl.sim.compiled`).
ROUTES = ("auto", "python", "compiled")


def load(path: str) -> Callable[..., Any]:
    """The function a registry names as ``"module:function"``, imported on first use."""
    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


class PlantParts(NamedTuple):
    """What a plant builder gives the setup: the controllers it drives, itself, its T1."""

    controllers: Sequence[Any]
    """One controller per robot (the laws, or the two-rate converters wrapping them)."""
    plant: Any
    """The plant (:class:`~gjmctl.plant.Plant`)."""
    rate_period: float | None = None
    """T1 [s] of velocity servos, ``None`` for torque plants."""
    meta: dict[str, Any] = {}  # noqa: RUF012 -- a NamedTuple default, never mutated
    """Entries the plant adds to the record's ``meta``."""


@dataclass(frozen=True)
class PlantEntry:
    """A plant a scenario can name.

    Attributes:
        command: What the plant takes: ``"torque"`` or ``"rate"`` (joint-rate
            commands at T1 from a two-rate converter, eq. (40) / (48)).
        needs_rate_period: Whether ``[simulation] rate_period`` T1 is required.
        doc: One line for listings.
        single: ``"module:function"`` building it for one robot:
            ``f(scenario, robot, plant_robot, law) -> PlantParts``.
        coop: ``"module:function"`` building it for a ``[coop]`` run
            (``f(scenario, plant_tree, laws, faults) -> PlantParts``), ``""`` if it has none.
    """

    command: str
    needs_rate_period: bool
    doc: str
    single: str
    coop: str = ""

    @property
    def cooperative(self) -> bool:
        """Whether a ``[coop]`` run can use it."""
        return bool(self.coop)

    def builder(self, cooperative: bool) -> Callable[..., PlantParts]:
        """The builder for one robot or for cooperative robots."""
        return load(self.coop if cooperative else self.single)


#: Plant name -> entry.
PLANTS: dict[str, PlantEntry] = {
    "torque": PlantEntry(
        "torque",
        False,
        "held torque, RK4 on Pinocchio's ABA",
        single="gjmctl.sim.build:torque_plant",
        coop="gjmctl.coop.build:torque_plant",
    ),
    "velocity_servo": PlantEntry(
        "rate",
        True,
        "joint velocity servos fed by the two-rate conversion",
        single="gjmctl.sim.build:velocity_servo_plant",
        coop="gjmctl.coop.build:velocity_servo_plant",
    ),
    "discrete_model": PlantEntry(
        "torque",
        False,
        "the paper's implicit discrete analysis model (7)",
        single="gjmctl.sim.build:discrete_model_plant",
    ),
}


@dataclass(frozen=True)
class SystemEntry:
    """A kind of simulated system.

    Attributes:
        section: The scenario section that selects it (``"coop"``); ``None`` for the
            default, one robot.
        build: ``"module:function"`` building the whole setup from the scenario.
    """

    section: str | None
    build: str

    def builder(self) -> Callable[..., Any]:
        """The setup builder, ``f(scenario) -> Setup``."""
        return load(self.build)


#: System kind -> entry; the first whose section the scenario has, else the one without.
SYSTEMS: dict[str, SystemEntry] = {
    "coop": SystemEntry("coop", "gjmctl.coop.build:build_cooperative"),
    "capture": SystemEntry("capture", "gjmctl.capture.build:build_capture"),
    "robot": SystemEntry(None, "gjmctl.sim.build:build_single"),
}
