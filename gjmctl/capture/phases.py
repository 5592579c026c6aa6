"""A capture run's two phases, approach and hold, and what switches them: the grasp.

One :class:`CapturePhase` is shared by the parts of a capture run with an approach
(:mod:`gjmctl.capture.run_system`): the system closes the grasp in it, the plant then
carries the target on the hand, the trajectory turns from the approach's grasp frame to the
hold, and the law from the ``[approach]`` law to the ``[controller]`` law. Before the grasp
it gathers what the contact did — first touch, ∫ F dt, the peak force — for the record.
"""

from __future__ import annotations

import numpy as np

from gjmctl.capture.approach import GraspApproach
from gjmctl.capture.contact import ContactForce
from gjmctl.capture.grasp import Grasp
from gjmctl.control.base import Controller, ControlOutput, Target
from gjmctl.dynamics import State
from gjmctl.robot import Robot
from gjmctl.trajectory import Trajectory


class CapturePhase:
    """Where a capture run is: approaching (no grasp yet) or holding (module doc).

    Attributes:
        held: The robot holding the target once the grasp closed, else ``None``.
        grasp: The plastic closure (:class:`~gjmctl.capture.grasp.Grasp`), else ``None``.
        grasp_time: When it closed [s] (NaN before).
        hold: The hand's pose at the grasp, and the centre of mass's velocity P/m [m/s].
        first_contact: The first control instant the shapes touched at [s] (NaN before).
        impulse: ∫ F dt on the hand before the grasp, inertial frame [N·s].
        peak_force: The largest |F| before the grasp [N].
        contact: The contact at the last control instant.
        cage: A cage's outcome, how long it held [s] and its envelope's radius [m], set as
            the run ends (:class:`~gjmctl.capture.cage.CageSystem`); ``None`` otherwise.
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Back to the start of a run: approaching, nothing touched."""
        self.held: Robot | None = None
        self.grasp: Grasp | None = None
        self.grasp_time = float("nan")
        self.hold: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.first_contact = float("nan")
        self.impulse = np.zeros(3)
        self.peak_force = 0.0
        self.contact: ContactForce | None = None
        self.cage: dict | None = None

    @property
    def outcome(self) -> str:
        """``"grasped"``, ``"bounced"`` (touched, no grasp), ``"missed"`` (never touched).

        A cage's: ``"caged"`` or ``"escaped"``.
        """
        if self.cage is not None:
            return self.cage["outcome"]
        if self.held is not None:
            return "grasped"
        return "missed" if np.isnan(self.first_contact) else "bounced"


class PhasedLaw(Controller):
    """The approach's law until the grasp, the hold's law after it.

    Both are laws of the robot's joints and task; each reads the measured state it is given
    (the robot's before the grasp, the robot holding the target after), so one built for the
    robot runs on the grasped robot too.
    """

    def __init__(self, phase: CapturePhase, approach: Controller, hold: Controller) -> None:
        self.phase, self.approach, self.hold = phase, approach, hold

    def active(self) -> Controller:
        """The law in use now."""
        return self.approach if self.phase.held is None else self.hold

    def begin(self) -> None:
        """Start a run: both laws start afresh."""
        self.approach.begin()
        self.hold.begin()

    def command(self, state: State, target: Target) -> ControlOutput:
        """The active law's command."""
        return self.active().command(state, target)

    def damping_margin(self, state: State, period: float, target: Target | None = None) -> float:
        """The active law's μ(k)."""
        return self.active().damping_margin(state, period, target)


class CaptureTrajectory(Trajectory):
    """The approach's grasp frame until the grasp; then the hand's pose at the grasp, carried.

    After the grasp the hand is held where the grasp closed, the target moving with the
    centre of mass at P/m (the one motion the law cannot and need not stop).
    """

    def __init__(self, phase: CapturePhase, guide: GraspApproach) -> None:
        self.phase, self.guide = phase, guide
        self._speeds = guide.max_speeds()

    def target(self, t: float) -> Target:
        """The grasp frame at t before the grasp, the carried hold after (class doc)."""
        phase = self.phase
        if phase.hold is None:
            return self.guide.at(round(t / self.guide.period))
        rotation, position, drift = phase.hold
        return Target(rotation, position + drift * (t - phase.grasp_time), drift, np.zeros(3))

    @property
    def max_linear_speed(self) -> float:
        """v_dmax of the approach's prediction [m/s]."""
        return self._speeds[0]

    @property
    def max_angular_speed(self) -> float:
        """ω_dmax of the approach's prediction [rad/s]."""
        return self._speeds[1]

    @property
    def duration(self) -> float:
        """How long the standoff closes [s]; the target moves on beyond it."""
        return self.guide.duration
