"""Caging: two hands close around a tumbling target and keep it between them.

The Tohoku debris-capture preset (Uchida, Uno, Yoshida, arXiv 2405.00943) cages its target
rather than grasping it. Here one robot with two hands (the bundled ``dualarm``: two 6-DOF
arms on one free-flying base, each hand a cup of a palm and four rims) closes its hands on
the target's starting centre, each along a straight line by the ``[controller]`` law; the
target tumbles and bounces between them through the compliant contact
(:class:`~gjmctl.capture.contact.CompliantContact`, both hands' shapes). Nothing closes a grasp.

The two hands' laws are the law of one task with both hands' rows: the transpose-GJM law of
the stacked task ``[J*_L; J*_R]`` is ``τ = J*_Lᵀ f_L + J*_Rᵀ f_R``, the sum of each hand's
law with that hand's GJM (each hand's J* has columns for the other arm's joints too: moving
either arm moves the base, and so both hands). Each hand's law is built on the robot seen at
that hand (:class:`HandLaw`); the system adds their torques (:meth:`CageSystem.stack`).

**The hands' envelope** (docs/experiments.md#caging): the cylinder whose axis joins the
two hand frames (the palms' faces) and whose radius is ``cage_radius``. The target is
*caged* at an instant when its centre lies in it: between the palms along the axis, within
``cage_radius`` of it. The run's outcome is ``"caged"`` when the centre stays in the envelope
from the moment the hands have closed (``approach_time``) to the end of the run and that is at
least :data:`CAGED_FOR` long, and ``"escaped"`` otherwise.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from gjmctl.capture.contact import CompliantContact
from gjmctl.capture.phases import CapturePhase
from gjmctl.capture.run_system import CaptureSystem
from gjmctl.control.base import Controller, ControlOutput, Target
from gjmctl.dynamics import State
from gjmctl.plant import PlantState
from gjmctl.robot import Robot
from gjmctl.sim.system import StepValues
from gjmctl.trajectory import StraightLine, Trajectory

#: How long the target must stay in the hands' envelope for the cage to hold [s] (the issue's
#: definition of caging success).
CAGED_FOR = 1.0


class HandsTarget(NamedTuple):
    """Both hands' targets at one instant."""

    left: Target
    """The first hand's (the robot's controlled frame)."""
    right: Target
    """The second hand's."""


class CageTrajectory(Trajectory):
    """Both hands along straight lines: each from where it starts to its side of the cage.

    Args:
        left: The first hand's line.
        right: The second hand's line.
    """

    def __init__(self, left: StraightLine, right: StraightLine) -> None:
        self.lines = (left, right)

    def target(self, t: float) -> HandsTarget:
        """Both hands' targets at t."""
        return HandsTarget(*(line.target(t) for line in self.lines))

    @property
    def max_linear_speed(self) -> float:
        """The faster hand's v_dmax [m/s]."""
        return max(line.max_linear_speed for line in self.lines)

    @property
    def max_angular_speed(self) -> float:
        """ω_dmax: the hands keep their orientation [rad/s]."""
        return max(line.max_angular_speed for line in self.lines)

    @property
    def duration(self) -> float:
        """How long the hands take to close [s]."""
        return max(line.end_time for line in self.lines)


class HandLaw(Controller):
    """One hand's law in a two-hand run: the law on the robot seen at that hand (module doc).

    Args:
        law: The law, built on the robot whose controlled frame is this hand.
        hand: 0 for the first hand, 1 for the second: which of the :class:`HandsTarget` it
            follows.
    """

    def __init__(self, law: Controller, hand: int) -> None:
        self.law, self.hand = law, hand

    def begin(self) -> None:
        """Start a run: the law starts afresh."""
        self.law.begin()

    def command(self, state: State, target: HandsTarget) -> ControlOutput:
        """This hand's law's torque on every joint, toward this hand's target."""
        return self.law.command(state, target[self.hand])

    def damping_margin(
        self, state: State, period: float, target: HandsTarget | None = None
    ) -> float:
        """This hand's law's μ(k)."""
        return self.law.damping_margin(state, period, None if target is None else target[self.hand])


class CageSystem(CaptureSystem):
    """A robot with two hands caging the target (module doc).

    Args:
        contact: Both hands' and the target's contact.
        phase: The run's phase (no grasp closes in it).
        hands: The robot seen at each hand (same model, controlled frames the two hands).
        radius: ``cage_radius``, the envelope's radius [m].
        closed: When the hands have closed, ``approach_time`` [s].

    The record's ``damping_margin`` is μ_L + μ_R, which bounds the stacked task's μ from
    above (Weyl's inequality: both terms are similar to symmetric matrices through H*^½).
    """

    def __init__(
        self,
        contact: CompliantContact,
        phase: CapturePhase,
        hands: tuple[Robot, Robot],
        radius: float,
        closed: float,
    ) -> None:
        super().__init__(contact, phase, grasp_speed=None)
        self.hands, self.radius, self.closed = hands, radius, closed
        self.count = 2  # two controllers, one per hand

    def measure(self, state: PlantState) -> tuple[State, State]:
        """The robot's joints measured at each hand."""
        q, v = state.q[self.scene.robot_q], state.v[self.scene.robot_v]
        return tuple(hand.dynamics.state(q, v) for hand in self.hands)

    def measurements(self, measured: tuple[State, State]) -> list[State]:
        """Each hand's law sees the robot at its hand."""
        return list(measured)

    def stack(self, commands: list[np.ndarray]) -> np.ndarray:
        """The stacked task's torque: the sum of the hands' (module doc)."""
        return commands[0] + commands[1]

    def row(self, t: float, measured: Any, target: HandsTarget, values: StepValues) -> dict:
        """The first hand's row with the summed torque, the second hand, and ``caged``."""
        left, right = measured
        row = super().row(t, left, target.left, values)
        pose = right.frame_pose
        applied = values.applied  # the loop's, hand by hand (NaN, one hand's size, at the end)
        row.update(
            torque_command=self.stack([output.torque for output in values.outputs]),
            torque_applied=applied if applied.size == self.n else self.stack(np.split(applied, 2)),
            lyapunov=sum(output.lyapunov for output in values.outputs),
            damping_margin=sum(values.margins),
            hand2_position=pose.position,
            hand2_rotation=pose.rotation,
            hand2_target_position=target.right.position,
        )
        held = inside(left.frame_pose.position, pose.position, row["object_position"], self.radius)
        row["caged"] = (float(held),)
        return row

    def closing_meta(self, record: Any) -> dict[str, Any]:
        """``meta["capture"]`` with the cage's outcome (module doc) and how long it held."""
        time = np.asarray(record["time"], dtype=float)
        caged = np.asarray(record["caged"], dtype=float)[:, 0] > 0.5
        after = time >= self.closed - 1e-9
        outside = np.flatnonzero(after & ~caged)
        until = float(time[outside[0]]) if outside.size else float(time[-1])
        held = max(0.0, until - self.closed)
        outcome = "caged" if not outside.size and held >= CAGED_FOR - 1e-9 else "escaped"
        self.phase.cage = {
            "outcome": outcome,
            "caged_for": held,
            "radius": self.radius,
            "closed": self.closed,
        }
        return super().closing_meta(record)


def inside(left: np.ndarray, right: np.ndarray, point: np.ndarray, radius: float) -> bool:
    """Whether ``point`` lies in the envelope of hands at ``left`` and ``right`` (module doc).

    Args:
        left: The first hand frame's origin (its palm's face), inertial frame [m].
        right: The second's [m].
        point: The target's centre [m].
        radius: The envelope's radius [m].
    """
    axis = right - left
    length = float(np.linalg.norm(axis))
    along = float(axis @ (point - left)) / length
    across = float(np.linalg.norm(point - left - along * axis / length))
    return 0.0 <= along <= length and across <= radius
