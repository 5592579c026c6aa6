"""Detumbling a grasped target with the transpose-GJM law, and what it costs the base.

After the grasp (:mod:`gjmctl.capture.grasp`) the target is part of the hand, and the robot
carries the momentum the target brought. The linear momentum P keeps the centre of mass
moving at ``P / m``; the angular momentum cannot be taken out, only moved: the law holds the
hand's (and so the target's) attitude and moves the target's spin into the base and the arm
(docs/theory.md#detumbling). The law is the basic transpose-GJM law (18) on the grasped
robot, its target the hand's pose at the grasp carried along at the centre of mass's
velocity, on the held-torque plant; the run records what the capture's metrics need.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.control.base import Controller, Target
from gjmctl.plant import PlantState, TorquePlant
from gjmctl.robot import Robot


class Detumbling(NamedTuple):
    """A detumbling run, sampled at the control instants."""

    time: np.ndarray
    """kT, shape (steps + 1,) [s]."""
    object_rate: np.ndarray
    """|ω| of the hand and the target it holds, inertial frame [rad/s]."""
    base_rotation: np.ndarray
    """The base's rotation angle from its attitude at the grasp [rad]."""
    base_rate: np.ndarray
    """|ω_B| [rad/s]."""
    torque: np.ndarray
    """τ(k), shape (steps, n) [N·m]."""
    momentum_drift: float
    """The largest change of the linear or angular momentum over the run [kg·m/s, kg·m²/s]."""

    def detumbled_at(self, rate: float) -> float:
        """The first instant from which the object's rate stays below ``rate`` [s]; NaN if never."""
        return still_from(self.time, self.object_rate, rate)


def still_from(time: np.ndarray, rate: np.ndarray, still: float) -> float:
    """The first of the instants ``time`` from which ``rate`` stays below ``still``.

    Returns:
        That instant [s]; NaN if the last sample is not below (a NaN rate counts as not).
    """
    above = np.flatnonzero(~(np.asarray(rate) < still))
    if above.size == 0:
        return float(time[0])
    last = int(above[-1])
    return float(time[last + 1]) if last + 1 < len(time) else float("nan")


def carried_target(robot: Robot, state: PlantState) -> tuple[pin.SE3, np.ndarray]:
    """The hand's placement now and the centre of mass's velocity P/m [m/s]."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, state.q)
    centroidal = pin.computeCentroidalMomentum(robot.model, data, state.q, state.v)
    return data.oMf[robot.frame_id].copy(), centroidal.linear / robot.total_mass


def detumble(
    robot: Robot, state: PlantState, law: Controller, period: float, duration: float
) -> Detumbling:
    """Run ``law`` on ``robot`` from ``state`` for ``duration`` [s] at the period T [s].

    Args:
        robot: The grasped robot (:func:`~gjmctl.capture.grasp.grasped_robot`).
        state: Its state just after the grasp.
        law: A transpose-GJM law on ``robot``.
        period: T [s].
        duration: How long [s].
    """
    plant = TorquePlant(robot)
    hold, drift = carried_target(robot, state)
    steps = round(duration / period)
    data = robot.model.createData()
    base_start = pin.Quaternion(state.q[6], *state.q[3:6]).toRotationMatrix()
    rates, rotations, base_rates, torques = [], [], [], []
    start = robot_momentum(robot, state, data)
    drift_seen = 0.0
    for k in range(steps + 1):
        pin.forwardKinematics(robot.model, data, state.q, state.v)
        twist = pin.getFrameVelocity(robot.model, data, robot.frame_id, pin.LOCAL_WORLD_ALIGNED)
        rates.append(float(np.linalg.norm(twist.angular)))
        base = pin.Quaternion(state.q[6], *state.q[3:6]).toRotationMatrix()
        rotations.append(float(np.linalg.norm(pin.log3(base_start.T @ base))))
        base_rates.append(float(np.linalg.norm(state.v[3:6])))
        drift_seen = max(
            drift_seen, float(np.abs(robot_momentum(robot, state, data) - start).max())
        )
        if k == steps:
            break
        target = Target(hold.rotation, hold.translation + drift * (k * period), drift, np.zeros(3))
        torque = law.command(robot.state_from_qv(state.q, state.v), target).torque
        torques.append(torque)
        state = plant.advance(state, torque, period)
    time = period * np.arange(len(rates))
    return Detumbling(
        time,
        np.array(rates),
        np.array(rotations),
        np.array(base_rates),
        np.array(torques),
        drift_seen,
    )


def robot_momentum(robot: Robot, state: PlantState, data: pin.Data | None = None) -> np.ndarray:
    """[P; L about the inertial origin] of a robot's state, shape (6,) [kg·m/s, kg·m²/s]."""
    data = robot.model.createData() if data is None else data
    centroidal = pin.computeCentroidalMomentum(robot.model, data, state.q, state.v)
    return np.concatenate(
        [centroidal.linear, centroidal.angular + np.cross(data.com[0], centroidal.linear)]
    )
