"""The ``[capture]`` section: a tumbling target the robot's hand grasps at the start.

A scenario with ``[capture]`` is a capture run (``gjmctl.capture.build``): the target is put
beside the hand at the ``[initial]`` pose, the grasp closes at t = 0 (a plastic impulse,
docs/theory.md#grasp), and the ``[controller]`` law then runs on the robot holding it, to
the ``[target]`` pose (``theta = [initial] theta`` holds the target where it was grasped).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from gjmctl.exceptions import ScenarioError
from gjmctl.sim.section_key import key


@dataclass(frozen=True)
class CaptureSpec:
    """``[capture]``: the target a capture run grasps at t = 0."""

    shape: str = field(metadata=key("the target's shape", choices=("box", "cylinder")))
    """``"box"`` (edges along its body axes) or ``"cylinder"`` (axis along body z)."""
    size: tuple[float, ...] = field(
        metadata=key("the box's [x, y, z] or the cylinder's [radius, length] in m", positive=True)
    )
    """The box's edges, or the cylinder's radius and length [m]."""
    mass: float = field(metadata=key("the target's mass in kg", positive=True))
    """Mass of the uniform target [kg]."""
    offset: tuple[float, ...] = field(
        metadata=key("the target's centre from the hand, [x, y, z] in m, inertial axes", size=3)
    )
    """Where the target's centre is from the hand frame's origin at t = 0 [m]; the hand must
    be on the target's surface (within 1 cm), where the grasp closes."""
    rpy: tuple[float, ...] = field(
        default=(0.0, 0.0, 0.0), metadata=key("the target's roll, pitch, yaw in rad", size=3)
    )
    """The target's body axes at t = 0 [rad]."""
    spin: tuple[float, ...] = field(
        default=(0.0, 0.0, 0.0),
        metadata=key("the target's angular velocity [x, y, z] in rad/s, inertial axes", size=3),
    )
    """The target's tumble at t = 0 [rad/s]."""
    velocity: tuple[float, ...] = field(
        default=(0.0, 0.0, 0.0),
        metadata=key("the target's centre velocity [x, y, z] in m/s, inertial axes", size=3),
    )
    """The target's centre velocity at t = 0 [m/s]."""


def check_capture(where: str, sections: dict[str, Any]) -> None:
    """A capture run's rules: one robot, the held-torque plant, a size that fits the shape.

    The other plants assume zero momentum (the velocity servos' base, the discrete model's
    reduced dynamics), which a grasped tumbling target brings.

    Raises:
        ScenarioError: A rule is broken (named).
    """
    capture = sections.get("capture")
    if capture is None:
        return
    for other in ("coop", "dispersion"):
        if other in sections:
            raise ScenarioError(f"{where}: [capture] is a run of one robot without [{other}]")
    plant = sections["simulation"].plant
    if plant != "torque":
        raise ScenarioError(
            f"{where}: [capture] needs [simulation] plant = 'torque', not {plant!r}: the grasped "
            "target brings momentum, which the other plants assume zero"
        )
    lengths = {"box": ("x", "y", "z"), "cylinder": ("radius", "length")}[capture.shape]
    if len(capture.size) != len(lengths):
        raise ScenarioError(
            f"{where}: [capture] size of a {capture.shape} is {len(lengths)} lengths "
            f"[{', '.join(lengths)}] in m, got {len(capture.size)}"
        )
