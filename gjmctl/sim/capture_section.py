"""The ``[capture]`` section: a tumbling target the hand grasps, at once or after an approach.

A scenario with ``[capture]`` is a capture run (``gjmctl.capture.build``). Without
``approach_time`` the target is put against the hand at the ``[initial]`` pose, the grasp
closes at t = 0 (a plastic impulse, docs/theory.md#grasp), and the ``[controller]`` law then
runs on the robot holding it, to the ``[target]`` pose (``theta = [initial] theta`` holds
the target where it was grasped). With ``approach_time`` the target starts apart from the
hand; the ``[approach]`` law closes the hand on it (docs/theory.md#approach) through
compliant contact; the grasp closes when the hand is on the target and no longer sliding
(``grasp_speed``), and the ``[controller]`` law then holds it where it was grasped
(``[target] motion = "grasp"``). A grasp that never closes is an outcome, not an error.

A cage (``[target] motion = "cage"``, ``gjmctl.capture.cage``) needs a robot with two hands
(the bundled ``dualarm``): its controlled frame and ``second_hand``. The target starts at
``offset`` from the hands' midpoint; over ``approach_time`` both hands close on its starting
centre along straight lines, each by the ``[controller]`` law, to ``cage_width`` apart; the
run records whether the target stayed in the hands' envelope (``cage_radius``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from gjmctl.exceptions import ScenarioError
from gjmctl.sim.section_key import key


@dataclass(frozen=True)
class CaptureSpec:
    """``[capture]``: the target a capture run grasps at t = 0."""

    offset: tuple[float, ...] = field(
        metadata=key("the target's centre from the hand, [x, y, z] in m, inertial axes", size=3)
    )
    """Where the target's centre is from the hand frame's origin at t = 0 [m] (a cage's: from
    the midpoint of its two hands); without an approach the hand must be on the target's
    surface (within 1 cm), where the grasp closes."""
    shape: str | None = field(
        default=None, metadata=key("the target's shape", choices=("box", "cylinder"))
    )
    """``"box"`` (edges along its body axes) or ``"cylinder"`` (axis along body z); with
    ``size`` and ``mass``, a uniform body (or give ``urdf``)."""
    size: tuple[float, ...] | None = field(
        default=None,
        metadata=key("the box's [x, y, z] or the cylinder's [radius, length] in m", positive=True),
    )
    """The box's edges, or the cylinder's radius and length [m]."""
    mass: float | None = field(default=None, metadata=key("the target's mass in kg", positive=True))
    """Mass of the uniform target [kg]."""
    urdf: str | None = field(
        default=None, metadata=key("a one-link URDF file of the target (instead of shape)")
    )
    """The target from a URDF (``gjmctl.capture.urdf_target``): one link, its mass and
    inertia (not necessarily uniform), one box or cylinder ``<collision>`` centred on its
    centre of mass; relative to the scenario's folder."""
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
    approach_time: float | None = field(
        default=None, metadata=key("the approach's closing time in s", positive=True)
    )
    """With ``[approach]``: how long the hand's standoff from the grasp point takes to close
    [s] (a cage's: how long its hands take to close); without, the grasp closes at t = 0."""
    press: float | None = field(
        default=None, metadata=key("a depth in m (default 0.02)", nonnegative=True)
    )
    """How far past the target's surface the approach aims [m], about the law's lag."""
    grasp_speed: float | None = field(
        default=None, metadata=key("a speed in m/s (default 0.01)", positive=True)
    )
    """The grasp closes once the hand touches the target slower than this [m/s]."""
    contact_stiffness: float | None = field(
        default=None, metadata=key("a stiffness in N/m (default 1000, Tohoku)", positive=True)
    )
    """k of the compliant contact [N/m] (docs/theory.md#compliant-contact)."""
    contact_damping: float | None = field(
        default=None, metadata=key("a damping in N·s/m (default 20, Tohoku)", nonnegative=True)
    )
    """c of the compliant contact [N·s/m]."""
    friction: float | None = field(
        default=None, metadata=key("Coulomb's μ (default 0.3, Tohoku)", nonnegative=True)
    )
    """Coulomb's μ of the compliant contact."""
    second_hand: str | None = field(
        default=None, metadata=key("the frame of a cage's second hand (dualarm: 'right_hand')")
    )
    """A cage's second hand: a frame of the robot whose link carries collision shapes."""
    cage_width: float | None = field(
        default=None, metadata=key("the cage's palm-to-palm distance in m", positive=True)
    )
    """How far apart a cage's hand frames (the palms' faces) end [m]."""
    cage_radius: float | None = field(
        default=None, metadata=key("the hands' envelope's radius in m", positive=True)
    )
    """The radius of the cylinder between the hands that a caged target's centre stays in
    [m] (``gjmctl.capture.cage``)."""


#: The ``[capture]`` keys of a run with an approach only.
APPROACH_KEYS = ("press", "grasp_speed", "contact_stiffness", "contact_damping", "friction")
#: The ``[capture]`` keys of a cage, all needed; the contact's keys apply to it too.
CAGE_KEYS = ("second_hand", "cage_width", "cage_radius")


def check_capture(where: str, sections: dict[str, Any]) -> None:
    """A capture run's rules: one robot, the held-torque plant, a size that fits the shape.

    The other plants assume zero momentum (the velocity servos' base, the discrete model's
    reduced dynamics), which a grasped tumbling target brings.

    Raises:
        ScenarioError: A rule is broken (named).
    """
    capture, target = sections.get("capture"), sections["target"]
    if capture is None:
        for name, given in (("[approach]", "approach" in sections),
                            (f"[target] motion = {target.motion!r}",
                             target.motion in ("grasp", "cage"))):  # fmt: skip
            if given:
                raise ScenarioError(f"{where}: {name} belongs to a capture run ([capture])")
        return
    if target.motion == "cage":
        _check_cage(where, sections, capture, target)
    else:
        _check_approach(where, sections, capture, target)
    for other in ("coop", "dispersion"):
        if other in sections:
            raise ScenarioError(f"{where}: [capture] is a run of one robot without [{other}]")
    plant = sections["simulation"].plant
    if plant != "torque":
        raise ScenarioError(
            f"{where}: [capture] needs [simulation] plant = 'torque', not {plant!r}: the grasped "
            "target brings momentum, which the other plants assume zero"
        )
    uniform = [name for name in ("shape", "size", "mass") if getattr(capture, name) is not None]
    if capture.urdf is not None:
        if uniform:
            raise ScenarioError(
                f"{where}: [capture] urdf gives the target; {', '.join(uniform)} would give "
                "another: keep one"
            )
        return
    if len(uniform) != 3:
        missing = [name for name in ("shape", "size", "mass") if name not in uniform]
        raise ScenarioError(
            f"{where}: [capture] needs the target: shape, size and mass (missing "
            f"{', '.join(missing)}), or urdf"
        )
    lengths = {"box": ("x", "y", "z"), "cylinder": ("radius", "length")}[capture.shape]
    if len(capture.size) != len(lengths):
        raise ScenarioError(
            f"{where}: [capture] size of a {capture.shape} is {len(lengths)} lengths "
            f"[{', '.join(lengths)}] in m, got {len(capture.size)}"
        )


def _check_approach(where: str, sections: dict[str, Any], capture: Any, target: Any) -> None:
    """An approach needs all three of ``approach_time``, ``[approach]``, ``motion = 'grasp'``.

    Raises:
        ScenarioError: One without the others, a grasp target with a pose, or an approach
            key without an approach (named).
    """
    approach = capture.approach_time is not None
    if approach != ("approach" in sections):
        raise ScenarioError(
            f"{where}: [capture] approach_time and the [approach] section go together: the "
            "approach's law closes the hand on the target over approach_time"
        )
    if approach != (target.motion == "grasp"):
        raise ScenarioError(
            f"{where}: [target] motion = 'grasp' (hold the hand where the grasp closed) is the "
            f"target of a capture with an approach, and only of one; got {target.motion!r}"
        )
    if approach and (target.theta is not None or target.position is not None):
        raise ScenarioError(
            f"{where}: [target] motion = 'grasp' takes its pose from the grasp; remove "
            "'theta' and 'position'"
        )
    caging = [name for name in CAGE_KEYS if getattr(capture, name) is not None]
    if caging:
        raise ScenarioError(
            f"{where}: [capture] {', '.join(caging)} apply to a cage ([target] motion = 'cage')"
        )
    stray = [name for name in APPROACH_KEYS if getattr(capture, name) is not None]
    if stray and not approach:
        raise ScenarioError(
            f"{where}: [capture] {', '.join(stray)} apply to a capture with an approach "
            "(approach_time and [approach])"
        )


def _check_cage(where: str, sections: dict[str, Any], capture: Any, target: Any) -> None:
    """A cage needs ``approach_time`` and :data:`CAGE_KEYS`, and no approach, pose or effects.

    Raises:
        ScenarioError: A key missing or out of place (named).
    """
    missing = [name for name in ("approach_time", *CAGE_KEYS) if getattr(capture, name) is None]
    if missing:
        raise ScenarioError(
            f"{where}: [target] motion = 'cage' needs [capture] {', '.join(missing)}"
        )
    for name in ("approach", "digital"):
        if name in sections:
            raise ScenarioError(
                f"{where}: a cage ([target] motion = 'cage') has no [{name}] section: the "
                "[controller] law closes both hands, on their true state"
            )
    stray = [name for name in ("press", "grasp_speed") if getattr(capture, name) is not None]
    if target.theta is not None or target.position is not None:
        stray.append("[target] theta/position")
    if stray:
        raise ScenarioError(
            f"{where}: a cage ([target] motion = 'cage') closes no grasp and takes its hands' "
            f"targets from the target's centre: remove {', '.join(stray)}"
        )
