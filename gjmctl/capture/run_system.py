"""A capture as a run of the simulation loop: its systems and the plant of an approach.

The registered ``[capture]`` system (:mod:`gjmctl.capture.build`) with ``approach_time``.
The plant's state is the scene's (robot and target, :class:`~gjmctl.capture.scene.CaptureScene`)
through the whole run, so the record keeps one layout:

* :class:`CaptureSystem` — at each control instant, before the law runs, reads the contact
  and closes the grasp once the hand touches the target slower than ``grasp_speed``
  (:func:`~gjmctl.capture.grasp.close_grasp`, the plastic impulse); measures the robot's
  joints with the robot's model before the grasp and the grasped robot's after; writes the
  scene's momentum (robot and target, conserved through contact and grasp) and the
  target's pose, twist and the contact force into each row; and at the end writes the
  outcome and the capture metrics into the record's ``meta["capture"]``;
* :class:`HeldTargetSystem` — a capture without an approach, the target held from t = 0: one
  robot's system that writes the capture metrics into the record at the end;
* :class:`CapturePlant` — the compliant contact plant until the grasp
  (:class:`~gjmctl.capture.plant.CompliantScenePlant`), the grasped robot's held-torque
  plant after it, the target then carried on the hand.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from gjmctl.capture.contact import CompliantContact
from gjmctl.capture.detumble import carried_target
from gjmctl.capture.grasp import close_grasp, grasped_robot
from gjmctl.capture.metrics import capture_metrics
from gjmctl.capture.phases import CapturePhase
from gjmctl.capture.plant import CompliantScenePlant
from gjmctl.dynamics import State
from gjmctl.plant import PlantState, TorquePlant
from gjmctl.record import model_meta
from gjmctl.sim.system import RobotSystem, StepValues


class CaptureSystem(RobotSystem):
    """The robot, the target and the grasp between them (module doc).

    Args:
        contact: The hand's and the target's contact (its scene holds both).
        phase: The run's phase, shared with its plant, law and trajectory.
        grasp_speed: The grasp closes once the hand touches the target slower than this
            [m/s]; ``None``: it never closes (a cage, :mod:`gjmctl.capture.cage`).

    Attributes:
        conserving_model: The scene's model, whose momentum the record's ``momentum_*`` are.
        dissipative: True: contact damping and the plastic grasp take energy, so the
            conservation monitor checks the momentum only.
    """

    dissipative = True

    def __init__(
        self, contact: CompliantContact, phase: CapturePhase, grasp_speed: float | None
    ) -> None:
        super().__init__(contact.scene.robot)
        self.scene, self.contact, self.phase = contact.scene, contact, phase
        self.grasp_speed = grasp_speed
        self.conserving_model = contact.scene.model
        self._state: PlantState | None = None

    def begin(self, plant: Any) -> None:
        """Start a run: approaching, nothing touched."""
        self.phase.reset()

    def prepare(self, state: PlantState, t: float, plant: Any) -> PlantState:
        """The scene's state at t: the grasp closed on it if its condition holds now."""
        phase = self.phase
        if phase.held is None:
            contact = self.contact.at(state.q, state.v)
            phase.contact = contact
            if contact.depth > 0.0:
                if np.isnan(phase.first_contact):
                    phase.first_contact = t
                if self._grasps(contact):
                    state = self._close(state, t)
        self._state = state
        return state

    def _grasps(self, contact: Any) -> bool:
        """Whether the grasp closes on a touching contact: slower than ``grasp_speed``."""
        return self.grasp_speed is not None and bool(
            np.linalg.norm(contact.relative) < self.grasp_speed
        )

    def _close(self, state: PlantState, t: float) -> PlantState:
        """Close the grasp at t: the plastic impulse, the robot holding the target, the hold."""
        phase = self.phase
        grasp = close_grasp(self.scene, state)
        held, robot_state = grasped_robot(self.scene, grasp.after)
        hand, drift = carried_target(held, robot_state)
        phase.held, phase.grasp, phase.grasp_time = held, grasp, t
        phase.hold = (hand.rotation, hand.translation, drift)
        phase.contact = None
        return grasp.after

    def measure(self, state: PlantState) -> State:
        """The robot's joints measured on the model of the phase (before or after the grasp)."""
        robot = self.robot if self.phase.held is None else self.phase.held
        return robot.dynamics.state(state.q[self.scene.robot_q], state.v[self.scene.robot_v])

    def meta(self) -> dict[str, Any]:
        """The robot's model (drawn without the target) and the target, drawn apart."""
        target = self.scene.target
        if target.shape == "box":
            drawn = {"size": list(target.size)}
        else:
            drawn = {"radius": target.size[0], "size": [0.0, 0.0, target.size[1]]}
        return {**model_meta(self.robot), "object": drawn}

    def row(self, t: float, measured: State, target: Any, values: StepValues) -> dict:
        """The robot's row, the scene's momentum and energy, the target and the contact."""
        row = super().row(t, measured, target, values)
        scene, state = self.scene, self._state
        momentum = scene.momentum(state)
        _, flying = scene.split(state)
        rotation = pin.Quaternion(flying.q[6], *flying.q[3:6]).toRotationMatrix()
        contact = self.phase.contact
        touching = contact is not None and contact.depth > 0.0
        row.update(
            momentum_linear=momentum.linear,
            momentum_angular=momentum.angular,
            center_of_mass=scene.data.com[0].copy(),  # left by scene.momentum
            kinetic_energy=scene.kinetic_energy(state),
            object_position=flying.q[:3],
            object_rotation=rotation,
            object_twist=np.concatenate([rotation @ flying.v[:3], rotation @ flying.v[3:]]),
            contact_point=contact.point if touching else np.full(3, np.nan),
            contact_force=contact.force if touching else np.zeros(3),
            grasped=(float(self.phase.held is not None),),
        )
        return row

    def closing_meta(self, record: Any) -> dict[str, Any]:
        """``meta["capture"]``: the outcome, what the contact and grasp did, the metrics."""
        phase = self.phase
        grasp = phase.grasp
        capture = {
            **record.meta.get("capture", {}),
            "outcome": phase.outcome,
            "first_contact": phase.first_contact,
            "grasp_time": phase.grasp_time,
            "strike_impulse": phase.impulse.tolist(),
            "peak_contact_force": phase.peak_force,
            "grasp_impulse": (np.zeros(6) if grasp is None else grasp.impulse).tolist(),
            "grasp_energy_lost": 0.0 if grasp is None else grasp.energy_lost,
            **(phase.cage or {}),
        }
        capture["metrics"] = capture_metrics(record, capture=capture)._asdict()
        return {"capture": capture}


class HeldTargetSystem(RobotSystem):
    """The robot holding the target from t = 0 (a capture without an approach).

    The grasped robot's own system; at the end it writes the capture metrics into the
    record's ``meta["capture"]``. It redefines none of the methods the compiled period
    replaces, so such a run keeps the compiled route.
    """

    def closing_meta(self, record: Any) -> dict[str, Any]:
        """``meta["capture"]`` with the capture metrics."""
        capture = record.meta.get("capture", {})
        metrics = capture_metrics(record, capture=capture)._asdict()
        return {"capture": {**capture, "metrics": metrics}}


class CapturePlant:
    """Compliant contact until the grasp, the grasped robot after it (module doc).

    Args:
        contact: The hand's and the target's contact.
        phase: The run's phase (:class:`~gjmctl.capture.phases.CapturePhase`).
        max_step: The longest RK4 step [s].
        tolerance: Bound on each coordinate's local error estimate per step.
    """

    implicit = False
    adaptive = True

    def __init__(
        self, contact: CompliantContact, phase: CapturePhase, max_step: float, tolerance: float
    ) -> None:
        self.robot, self.scene, self.phase = contact.scene.robot, contact.scene, phase
        self.compliant = CompliantScenePlant(contact, max_step, tolerance)
        self.max_step, self.tolerance = max_step, tolerance
        self._held: TorquePlant | None = None
        self._data: pin.Data | None = None

    def begin(self) -> None:
        """Start a run: no grasped robot yet."""
        self._held = None

    def advance(self, state: PlantState, torque: np.ndarray, duration: float) -> PlantState:
        """The scene's state after ``duration`` [s] with the joint ``torque`` [N·m] held."""
        phase, scene = self.phase, self.scene
        if phase.held is None:
            strike = self.compliant.strike(state, torque, duration)
            phase.impulse = phase.impulse + strike.impulse
            phase.peak_force = max(phase.peak_force, strike.peak_force)
            return strike.state
        if self._held is None or self._held.robot is not phase.held:
            self._held = TorquePlant(phase.held, self.max_step, self.tolerance)
            self._data = phase.held.model.createData()
        robot, _ = scene.split(state)
        after = self._held.advance(robot, torque, duration)
        model, data = phase.held.model, self._data
        frame = model.getFrameId("target")
        pin.forwardKinematics(model, data, after.q, after.v)
        placement = pin.updateFramePlacement(model, data, frame)
        twist = pin.getFrameVelocity(model, data, frame, pin.LOCAL)  # the free flyer's v
        carried = PlantState(pin.SE3ToXYZQUAT(placement), twist.vector)
        return scene.state(after, carried)
