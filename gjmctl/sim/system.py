"""What is simulated: one robot, or several robots holding one object.

A *system* is what the loop (:mod:`gjmctl.sim.loop`) needs to know about the
simulated bodies, and nothing about laws or plants:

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
  :data:`COOP_CHANNELS` for a cooperative system).

The loop computes the pose error and the controlled-frame twist it records
from the measurement and the target itself; from the controllers it takes only
what they alone know (the command, W and μ where they define them).
"""

from __future__ import annotations

from functools import cached_property
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.control.base import ControlOutput, Target
from gjmctl.coop import CooperativeSystem, CoopState
from gjmctl.coop.control import measure
from gjmctl.coop.faults import Fault, broken
from gjmctl.coop.robot_views import (
    RobotStates,
    RobotViews,
    robot_momenta,
    robot_views,
    single_robot_states,
)
from gjmctl.dynamics import State
from gjmctl.plant import PlantState
from gjmctl.pose_error import pose_error
from gjmctl.record import model_meta, peak
from gjmctl.robot import Robot

#: Channels of a cooperative record beyond :data:`gjmctl.record.CHANNELS`
#: (name -> shape after the step axis, unit, meaning; ``m`` robots).
COOP_CHANNELS: dict[str, tuple[str, str, str]] = {
    "tree_q": ("nq_tree", "m, -, rad", "tree configuration [p_0, quat_0, joint angles]"),
    "tree_v": ("nv_tree", "m/s, rad/s", "tree velocity [v_0, ω_0 (object local), rates]"),
    "object_position": ("3", "m", "object CoM position r_0"),
    "object_rotation": ("3x3", "-", "object orientation"),
    "object_twist": ("6", "m/s, rad/s", "object CoM twist ξ_0, world axes"),
    "robot_lyapunov": ("m", "J", "Wʰ(k) of each robot's law (gjmctl.coop.control)"),
    "robot_damping_margin": ("m", "-", "μʰ(k) of each robot (NaN once broken)"),
    "robot_broken": ("m", "-", "1 once robot h has broken down, else 0"),
    "observer_wrench": (
        "m x 6",
        "N, N·m",
        "each robot's estimate f̂ʰ (50) at kT, world axes, about the object CoM "
        "(velocity-servo runs only)",
    ),
    "observed_wrench": (
        "m x 6",
        "N, N·m",
        "what f̂ʰ estimates: fʰ = w_h + A_h (F_ext − Σ_j w_j) (docs/theory.md#observed-wrench), "
        "averaged over the period ending at kT (NaN at k = 0); velocity-servo runs only",
    ),
}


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
            **_target_row(target),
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
            "gjm_determinant": (singular.determinant,),
            "gjm_min_singular": (singular.smallest_singular_value,),
            "base_position": base.translation,
            "base_rotation": base.rotation,
        }


class CoopRobotsSystem:
    """M robots rigidly holding one floating object, one distributed controller each.

    The record's joint vectors are robot 0's joints, then robot 1's, … (each
    in its own θ order); ``q`` and ``v`` hold each robot's own single-robot
    configuration and velocity ``[p_B, quat_B, θ]``, ``[v_B, ω_B, θ̇]``
    (``meta["robots"][h]["q_slice"]``, ``"v_slice"``) so that playback and
    plots draw every robot with its own model; the tree's own ``q``, ``v``
    are ``tree_q``, ``tree_v``.

    Args:
        system: The assembled cooperative tree.
        shares: A_h of each robot, 6×6 diagonal (for the record).
        faults: Validated breakdowns: from the first control instant at or
            after its time, a broken robot gets zero torque (``limp``) or is
            held rigid (``lock``).
    """

    def __init__(
        self, system: CooperativeSystem, shares: list[np.ndarray], faults: tuple[Fault, ...]
    ) -> None:
        self.system = system
        self.shares = shares
        self.share_rows = np.array([np.diag(share) for share in shares])
        """Row h: the diagonal of A_h, shape (m, 6)."""
        self.faults = faults
        self.count = system.count
        self.n = system.n
        self.locked: set[int] = set()
        self._object_wrench = np.zeros(6)
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None
        self.physical = system
        """The tree whose branches' momenta give the observed wrench (the plant's)."""

    def begin(self, plant: Any) -> None:
        """Start a run: no robot broken or locked yet."""
        self.locked = set()
        self._object_wrench = plant.object_wrench
        self._last = None
        if hasattr(plant, "release"):
            plant.release()

    def broken(self, t: float) -> dict[int, str]:
        """Robots broken at t -> their mode."""
        return broken(self.faults, t)

    def prepare(self, state: PlantState, t: float, plant: Any) -> PlantState:
        """Lock (an internal impulse, :meth:`CoopTorquePlant.lock`) robots that break at t."""
        newly = {h for h, mode in self.broken(t).items() if mode == "lock"} - self.locked
        if newly:
            state = plant.lock(state, newly)
            self.locked |= newly
        return state

    def measure(self, state: PlantState) -> CoopState:
        """The measured cooperative state at the tree's ``q``, ``v``."""
        return self.system.state_from_qv(state.q, state.v)

    def measurements(self, measured: CoopState) -> list:
        """Robot h sees the object (pose, twist) and its own joints only."""
        return [measure(measured, h) for h in range(self.count)]

    def on_plant(self, measured: CoopState, controllers: list) -> list[tuple[Any, Any]]:
        """(law, measurement) pairs whose μ is the plant model's (§dispersion): none here."""
        return []

    def stack(self, commands: list[np.ndarray]) -> np.ndarray:
        """Per-robot commands (each robot's θ order) as the tree's joint vector."""
        return self.system.stack(commands, "command")

    def meta(self) -> dict[str, Any]:
        """The record's model entries: the object and one model dict per robot."""
        system = self.system
        robots = []
        q_start = v_start = theta_start = 0
        for branch in system.branches:
            robot = branch.robot
            described = model_meta(robot)
            described["robot"] = f"r{branch.index}_{robot.name}"
            described["q_slice"] = [q_start, q_start + robot.model.nq]
            described["v_slice"] = [v_start, v_start + robot.model.nv]
            described["theta_slice"] = [theta_start, theta_start + branch.n]
            described["share"] = np.diag(self.shares[branch.index]).tolist()
            described["grasp_position"] = np.asarray(branch.grasp.p).tolist()
            robots.append(described)
            q_start += robot.model.nq
            v_start += robot.model.nv
            theta_start += branch.n
        obj = system.obj
        names = sorted({robot.name for robot in system.robots})
        top = model_meta(system.robots[0])
        top.update(
            robot=f"cooperative ({system.count} × {' + '.join(names)})",
            joint_names=[
                f"r{b.index}/{name}" for b in system.branches for name in b.robot.joint_names
            ],
            frame="poi",
            task=system.task,
        )
        return {
            **top,
            "coop": True,
            "robots": robots,
            "object": {
                "mass": obj.mass,
                "inertia": obj.inertia_tensor.tolist(),
                "radius": obj.radius,
                "size": [2 * obj.radius, 2 * obj.radius, max(obj.thickness, 1e-3)],
            },
            "faults": [fault._asdict() for fault in self.faults],
        }

    def row(self, t: float, measured: CoopState, target: Target, values: StepValues) -> dict:
        """One record row (:data:`gjmctl.record.CHANNELS` and :data:`COOP_CHANNELS`)."""
        status = self.broken(t)
        states = self._robot_states(measured)
        qs, vs = states.qs, states.vs
        tree = measured.tree
        pose = tree.frame_pose
        error = pose_error(pose.rotation, pose.position, target.rotation, target.position)
        bases = [pin.XYZQUATToSE3(q[:7]) for q in qs]
        robot_w = [out.lyapunov for out in values.outputs]
        obj = measured.object_pose
        extra = {}
        if values.estimates is not None:
            observed = self._observed_wrench(t, states.momenta, measured.object_pose.translation)
            extra = {"observer_wrench": values.estimates, "observed_wrench": observed}
        return {
            "time": t,
            "q": np.concatenate(qs),
            "v": np.concatenate(vs),
            "tree_q": tree.q,
            "tree_v": tree.v,
            "theta_dot": measured.theta_dot_c,
            "torque_command": np.concatenate(values.torques),
            "torque_applied": values.applied,
            "rate_command": values.rates,
            **_target_row(target),
            "frame_position": pose.position,
            "frame_rotation": pose.rotation,
            "frame_twist": tree.frame_twist,
            "position_error": error.position,
            "orientation_error": error.orientation,
            "lyapunov": float(np.sum([w for h, w in enumerate(robot_w) if h not in status])),
            "damping_margin": peak(values.margins),
            "momentum_linear": tree.momentum.linear,
            "momentum_angular": tree.momentum.angular,
            "center_of_mass": tree.center_of_mass,
            "gjm_determinant": [out.gjm.determinant for out in values.outputs],
            "gjm_min_singular": [out.gjm.smallest_singular_value for out in values.outputs],
            "base_position": [base.translation for base in bases],
            "base_rotation": [base.rotation for base in bases],
            "object_position": obj.translation,
            "object_rotation": obj.rotation,
            "object_twist": measured.object_twist,
            "robot_lyapunov": robot_w,
            "robot_damping_margin": values.margins,
            "robot_broken": [1.0 if h in status else 0.0 for h in range(self.count)],
            **extra,
        }

    @cached_property
    def views(self) -> RobotViews | None:
        """The compiled robot views of this system's trees, ``None`` without the module."""
        return robot_views(self.system, self.physical)

    def _robot_states(self, measured: CoopState) -> RobotStates:
        """Each robot's own q, v and momentum: one compiled call where it is built."""
        if self.views is not None:
            return self.views.at(measured)
        qs, vs = single_robot_states(measured)
        return RobotStates(qs, vs, robot_momenta(self.physical, qs, vs))

    def _observed_wrench(self, t: float, momenta: np.ndarray, centre: np.ndarray) -> np.ndarray:
        """fʰ of every robot over the period ending at t (docs/theory.md#observed-wrench).

        In space the grasp is the only way the object acts on robot h's
        branch (base and links), so the wrench w_h it exerts, averaged over a
        period, is the change of the branch's momentum about the inertial
        origin divided by the period, moved to the object's CoM (at the mean
        of its two end positions); the object's own balance gives the robots'
        wrench on it as F_ext − Σ_j w_j, of which share A_h is robot h's.
        """
        last, self._last = self._last, (t, momenta, centre.copy())
        if last is None:
            return np.full((self.count, 6), np.nan)
        start, previous, previous_centre = last
        wrench = (momenta - previous) / (t - start)  # [F; M about the origin]
        lever = 0.5 * (centre + previous_centre)
        wrench[:, 3:] -= np.cross(lever, wrench[:, :3])  # M about the object's CoM
        total = self._object_wrench - wrench.sum(axis=0)  # the robots' part of the object's
        return wrench + self.share_rows * total


def _target_row(target: Target) -> dict[str, np.ndarray]:
    return {
        "target_position": target.position,
        "target_rotation": target.rotation,
        "target_linear_velocity": target.linear_velocity,
        "target_angular_velocity": target.angular_velocity,
    }
