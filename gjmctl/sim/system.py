"""What is simulated: the system protocol, and one robot (:class:`RobotSystem`).

A *system* is what the loop (:mod:`gjmctl.sim.loop`) needs to know about the
simulated bodies, and nothing about laws or plants (several robots holding one
object are :class:`gjmctl.coop.robots_system.CoopRobotsSystem`):

* ``measure(state)`` — the measured state object built from the plant's
  ``q``, ``v`` (a :class:`~gjmctl.State`, or a cooperative
  :class:`~gjmctl.coop.CoopState`);
* ``measurements(measured)`` — what each controller sees (the whole state for
  one robot; robot h's :class:`~gjmctl.coop.control.RobotMeasurement` — the
  object and its own joints — for a cooperative system);
* ``stack(commands)`` — the controllers' commands as the plant's one vector;
* ``locked`` — the robots held rigid (their applied torque is recorded as NaN);
* ``begin(plant)``, ``prepare(state, t, plant)`` — per-run bookkeeping (robot
  breakdowns of a cooperative run), ``broken(t)`` — the robots out of the loop;
* ``meta()`` and ``row(...)`` — the record's metadata and one record row
  (:data:`gjmctl.record.CHANNELS`, plus
  :data:`~gjmctl.record_schema.COOP_CHANNELS` for a cooperative system);
* ``closing_meta(record)`` — what the system adds to the finished (or partial) record's
  ``meta`` from the run itself (a capture run's outcome and metrics); nothing for these;
* optionally ``conserving_model`` — the model whose momentum the rows' ``momentum_*`` are,
  where it is not the robot's or the tree's (a capture's scene, robot and target), and
  ``dissipative = True`` where contact or a plastic grasp takes energy, so the conservation
  monitor (:mod:`gjmctl.sim.conservation`) checks the momentum only;
* optionally ``compiled_period(setup)`` and ``compiled_servo_period(setup)`` — the
  compiled routes that stand for its Python step, or why they do not
  (:mod:`gjmctl.sim.compiled`).

The loop computes the pose error and the controlled-frame twist it records
from the measurement and the target itself; from the controllers it takes only
what they alone know (the command, W and μ where they define them).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from gjmctl.control.base import ControlOutput, Target
from gjmctl.dynamics import State
from gjmctl.native import redefined
from gjmctl.plant import PlantState
from gjmctl.pose_error import pose_error
from gjmctl.record import model_meta
from gjmctl.robot import Robot
from gjmctl.sim.compiled import single
from gjmctl.sim.compiled.route import Declined, PeriodKernel

#: What a system does that the compiled periods replace.
COMPILED_METHODS = ("measure", "measurements", "row", "on_plant", "stack", "prepare", "broken")


class StepValues(NamedTuple):
    """What one control step produced besides the measurement, for the record row."""

    outputs: list[ControlOutput]
    """Each controller's output at kT."""
    torques: list[np.ndarray]
    """Each robot's torque as sent (zero for a broken robot) [N·m]."""
    applied: np.ndarray
    """Torque the plant received over [kT, (k+1)T) (NaN where none) [N·m]."""
    rates: np.ndarray
    """First T1 rate command of the period (NaN without velocity servos) [rad/s]."""
    margins: list[float]
    """μ(k) of each controller (NaN where a law states none or the robot is broken)."""
    estimates: np.ndarray | None
    """Each robot's observer estimate f̂ʰ(k), shape (m, 6), or ``None``."""
    plant_margins: list[float]
    """μ(k) of each robot on the plant's dispersed model (§dispersion); empty without one."""


class RobotSystem:
    """One free-floating robot with one controller.

    Args:
        robot: The robot.
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.count = 1
        self.n = robot.n
        self.locked: frozenset[int] = frozenset()
        """Robots held rigid: never any for a single robot."""

    def begin(self, plant: Any) -> None:
        """Start a run (a single robot keeps no per-run bookkeeping)."""

    def prepare(self, state: PlantState, t: float, plant: Any) -> PlantState:
        """The plant state to measure at t (unchanged for a single robot)."""
        return state

    def broken(self, t: float) -> dict[int, str]:
        """Robots out of the loop at t: none."""
        return {}

    def measure(self, state: PlantState) -> State:
        """The measured state at the plant's ``q``, ``v`` (one compiled pass where built).

        Unchecked: the plant's state has the right sizes, and the loop's
        divergence check catches a non-finite one.
        """
        return self.robot.dynamics.state(state.q, state.v)

    def measurements(self, measured: State) -> list[State]:
        """The one controller sees the whole state."""
        return [measured]

    def on_plant(self, measured: State, controllers: list) -> list[tuple[Any, State]]:
        """(law, measurement) pairs whose μ is the plant model's (§dispersion): none here."""
        return []

    def stack(self, commands: list[np.ndarray]) -> np.ndarray:
        """The plant's command: the one robot's."""
        return commands[0]

    def meta(self) -> dict[str, Any]:
        """The model's entries of the record's ``meta``."""
        return model_meta(self.robot)

    def closing_meta(self, record: Any) -> dict[str, Any]:
        """The record's ``meta`` entries read from the run at its end: none for one robot."""
        return {}

    def compiled_period(self, setup: Any) -> PeriodKernel | Declined:
        """The whole control period compiled (:mod:`gjmctl.sim.compiled.single`), or why not."""
        return single.compiled_period(setup, self._compiled_refusal(setup))

    def compiled_servo_period(self, setup: Any) -> Any:
        """The Python step's servo periods compiled (:mod:`gjmctl.sim.compiled.single`)."""
        return single.compiled_servo_period(setup, self._compiled_refusal(setup))

    def _compiled_refusal(self, setup: Any) -> str | None:
        """Why the compiled routes cannot stand for this system, or ``None``.

        The plant's model (a dispersed plant), or a subclass's redefinitions of
        :data:`COMPILED_METHODS`.
        """
        if setup.plant.robot is not self.robot:
            return "the plant's model is not the controller's (a dispersed plant, §dispersion)"
        changed = [name for name in redefined(self, (RobotSystem,))[1] if name in COMPILED_METHODS]
        if changed:
            return f"{type(self).__name__} redefines {', '.join(changed)} of RobotSystem"
        return None

    def row(self, t: float, measured: State, target: Target, values: StepValues) -> dict:
        """One record row (:data:`gjmctl.record.CHANNELS`)."""
        pose = measured.frame_pose
        singular = measured.singularity
        base = measured.base_pose
        momentum = measured.momentum
        error = pose_error(pose.rotation, pose.position, target.rotation, target.position)
        return {
            "time": t,
            "q": measured.q,
            "v": measured.v,
            "theta_dot": measured.theta_dot,
            "torque_command": values.outputs[0].torque,
            "torque_applied": values.applied,
            "rate_command": values.rates,
            **target_row(target),
            "frame_position": pose.position,
            "frame_rotation": pose.rotation,
            "frame_twist": measured.frame_twist,
            "position_error": error.position,
            "orientation_error": error.orientation,
            "lyapunov": values.outputs[0].lyapunov,
            "damping_margin": values.margins[0],
            "momentum_linear": momentum.linear,
            "momentum_angular": momentum.angular,
            "center_of_mass": measured.center_of_mass,
            "kinetic_energy": measured.kinetic_energy,
            "gjm_determinant": (singular.determinant,),
            "gjm_min_singular": (singular.smallest_singular_value,),
            "base_position": base.translation,
            "base_rotation": base.rotation,
        }


def target_row(target: Target) -> dict[str, np.ndarray]:
    """The record row's target channels at kT."""
    return {
        "target_position": target.position,
        "target_rotation": target.rotation,
        "target_linear_velocity": target.linear_velocity,
        "target_angular_velocity": target.angular_velocity,
    }
