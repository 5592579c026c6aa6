"""The cooperative robots as the simulation loop sees them (a system of :mod:`gjmctl.sim.system`).

:class:`CoopRobotsSystem` is the system protocol of :mod:`gjmctl.sim.system` for M robots
rigidly holding one floating object: it measures the tree, gives each robot's controller its
own measurement (the object and its own joints), stacks their torques, applies breakdowns
(:mod:`gjmctl.coop.faults`) and writes the cooperative record row
(:data:`~gjmctl.record_schema.COOP_CHANNELS` beside :data:`gjmctl.record.CHANNELS`).
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

import numpy as np
import pinocchio as pin

from gjmctl.control.base import Target
from gjmctl.coop import compiled_period, compiled_servos
from gjmctl.coop.control import measure
from gjmctl.coop.faults import Fault, broken
from gjmctl.coop.robot_views import (
    RobotStates,
    RobotViews,
    robot_momenta,
    robot_views,
    single_robot_states,
)
from gjmctl.coop.state import CoopState
from gjmctl.coop.system import CooperativeSystem
from gjmctl.plant import PlantState
from gjmctl.pose_error import pose_error
from gjmctl.record import model_meta, peak
from gjmctl.sim.system import StepValues, target_row


class CoopRobotsSystem:
    """M robots rigidly holding one floating object, one distributed controller each.

    The record's joint vectors are robot 0's joints, then robot 1's, … (each
    in its own θ order); ``q`` and ``v`` hold each robot's own single-robot
    configuration and velocity ``[p_B, quat_B, θ]``, ``[v_B, ω_B, θ̇]``
    (``meta["robots"][h]["q_slice"]``, ``"v_slice"``) so that playback and
    plots draw every robot with its own model; the tree's own ``q``, ``v``
    are ``tree_q``, ``tree_v``.

    Args:
        tree: The assembled cooperative tree (the controllers' model).
        shares: A_h of each robot, 6×6 diagonal (for the record).
        faults: Validated breakdowns: from the first control instant at or
            after its time, a broken robot gets zero torque (``limp``) or is
            held rigid (``lock``).
    """

    def __init__(
        self, tree: CooperativeSystem, shares: list[np.ndarray], faults: tuple[Fault, ...]
    ) -> None:
        self.tree = tree
        self.shares = shares
        self.share_rows = np.array([np.diag(share) for share in shares])
        """Row h: the diagonal of A_h, shape (m, 6)."""
        self.faults = faults
        self.count = tree.count
        self.n = tree.n
        self.locked: set[int] = set()
        self._object_wrench = np.zeros(6)
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None
        self.plant_tree = tree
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
        return self.tree.state_from_qv(state.q, state.v)

    def measurements(self, measured: CoopState) -> list:
        """Robot h sees the object (pose, twist) and its own joints only."""
        return [measure(measured, h) for h in range(self.count)]

    def on_plant(self, measured: CoopState, controllers: list) -> list[tuple[Any, Any]]:
        """(law, measurement) pairs whose μ is the plant model's (§dispersion): none here."""
        return []

    def stack(self, commands: list[np.ndarray]) -> np.ndarray:
        """Per-robot commands (each robot's θ order) as the tree's joint vector."""
        return self.tree.stack(commands, "command")

    def closing_meta(self, record: Any) -> dict[str, Any]:
        """The record's ``meta`` entries read from the run at its end: none (the loop's own)."""
        return {}

    def meta(self) -> dict[str, Any]:
        """The record's model entries: the object and one model dict per robot."""
        tree = self.tree
        robots = []
        q_start = v_start = theta_start = 0
        for branch in tree.branches:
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
        obj = tree.obj
        names = sorted({robot.name for robot in tree.robots})
        top = model_meta(tree.robots[0])
        top.update(
            robot=f"cooperative ({tree.count} × {' + '.join(names)})",
            joint_names=[
                f"r{b.index}/{name}" for b in tree.branches for name in b.robot.joint_names
            ],
            frame="poi",
            task=tree.task,
        )
        return {
            **top,
            "coop": True,
            "robots": robots,
            "object": {
                "mass": obj.mass,
                "inertia": obj.inertia_tensor.tolist(),
                **(
                    {"size": list(obj.size)}  # the playback draws a box of this size
                    if obj.shape == "box"
                    else {
                        "radius": obj.radius,
                        "size": [2 * obj.radius, 2 * obj.radius, max(obj.thickness, 1e-3)],
                    }
                ),
            },
            "faults": [fault._asdict() for fault in self.faults],
        }

    def row(self, t: float, measured: CoopState, target: Target, values: StepValues) -> dict:
        """One record row (:data:`~gjmctl.record_schema.CHANNELS`, ``COOP_CHANNELS``)."""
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
            observed = self._share_wrench(t, states.momenta, measured.object_pose.translation)
            extra = {"estimated_wrench": values.estimates, "share_wrench": observed}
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
            **target_row(target),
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
            "kinetic_energy": tree.kinetic_energy,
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

    def robot_slices(self) -> list[tuple[str, Any, slice]]:
        """(joint-name prefix ``"r<h>/"``, robot h, its slice of the record's ``q``), each h."""
        slices, start = [], 0
        for branch in self.tree.branches:
            nq = branch.robot.model.nq
            slices.append((f"r{branch.index}/", branch.robot, slice(start, start + nq)))
            start += nq
        return slices

    def compiled_period(self, setup: Any) -> Any:
        """The whole control period compiled (:mod:`gjmctl.coop.compiled_period`), or why not."""
        return compiled_period.compiled_period(setup)

    def compiled_servo_period(self, setup: Any) -> Any:
        """The Python step's servo periods compiled (:mod:`gjmctl.coop.compiled_servos`)."""
        return compiled_servos.compiled_servo_period(setup)

    @cached_property
    def views(self) -> RobotViews | None:
        """The compiled robot views of this system's trees, ``None`` without the module."""
        return robot_views(self.tree, self.plant_tree)

    def _robot_states(self, measured: CoopState) -> RobotStates:
        """Each robot's own q, v and momentum: one compiled call where it is built."""
        if self.views is not None:
            return self.views.at(measured)
        qs, vs = single_robot_states(measured)
        return RobotStates(qs, vs, robot_momenta(self.plant_tree, qs, vs))

    def _share_wrench(self, t: float, momenta: np.ndarray, centre: np.ndarray) -> np.ndarray:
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
