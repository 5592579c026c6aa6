"""A capture in sequence: the target drifts into the hand, the contact, then the grasp or not.

The robot holds its hand where it is, or follows a guide such as the approach's grasp frame
(:class:`~gjmctl.capture.approach.GraspApproach`), by a law of the caller's (or no joint torque
at all) while the target comes in on the compliant plant (:mod:`gjmctl.capture.plant`). Each
control period the grasp condition is read: the shapes touch and the hand's contact point moves
relative to the target's by less than ``grasp_speed`` — the hand is on the target and no longer
sliding over or bouncing off it. Then the grasp closes
(:func:`~gjmctl.capture.grasp.close_grasp`) and the given law detumbles the grasped robot
(:func:`~gjmctl.capture.detumble.detumble`). A contact that ends does not end the run: the
target may come back, or meet another of the hand's shapes (a finger, then the palm). If the
grasp never closed, the target bounced off (it touched) or was missed (it never touched).
Either is an outcome, recorded, not an error
(docs/experiments.md#sequence).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from gjmctl.capture.contact import CompliantContact
from gjmctl.capture.detumble import Detumbling, detumble, robot_momentum
from gjmctl.capture.grasp import close_grasp, grasped_robot
from gjmctl.capture.plant import CompliantScenePlant
from gjmctl.capture.target import Momentum
from gjmctl.control.base import Controller, Target
from gjmctl.plant import PlantState
from gjmctl.robot import Robot

#: The outcomes of a capture in sequence.
OUTCOMES = ("grasped", "bounced", "missed")


class Sequence(NamedTuple):
    """What happened, period by period until the grasp (or the end), then the detumbling."""

    outcome: str
    """One of :data:`OUTCOMES`."""
    first_contact: float
    """The first control instant at which the shapes touched [s]; NaN if never."""
    grasp_time: float
    """When the grasp closed [s]; NaN if it did not."""
    impulse: np.ndarray
    """∫ F dt on the hand until the grasp or the end [N·s], inertial frame."""
    peak_force: float
    """The largest contact force before the grasp [N]."""
    time: np.ndarray
    """The control instants until the grasp or the end [s]."""
    contact_speed: np.ndarray
    """|u|, the hand point's speed relative to the target's at the contact, at each instant
    (NaN while apart) [m/s]."""
    gap: np.ndarray
    """The distance between the hand's and the target's shapes at each instant (negative:
    overlapping) [m]."""
    detumbling: Detumbling | None
    """The run after the grasp (its time from the grasp); ``None`` without one."""
    momentum_drift: float
    """The largest change of a P or L component from the start, through the contact, the
    grasp and the detumbling [kg·m/s, kg·m²/s]."""


def strike_and_grasp(
    contact: CompliantContact,
    state: PlantState,
    law: Callable[[Robot], Controller],
    period: float,
    duration: float,
    grasp_speed: float = 0.01,
    holding: Controller | None = None,
    guide: Callable[[int], Target] | None = None,
) -> Sequence:
    """Run a capture in sequence (module doc).

    Args:
        contact: The hand's and the target's contact (its scene holds robot and target).
        state: The scene's state at the start, the target still apart from the hand.
        law: Makes the detumbling law for the grasped robot.
        period: T [s], at which the grasp condition is read and the law runs.
        duration: The whole run [s].
        grasp_speed: The relative speed at the contact below which the grasp closes [m/s].
        holding: A law on the robot (not yet holding the target) that moves its hand until
            the grasp; by default no torque.
        guide: The target of ``holding`` at the control instant k; by default the hand's
            pose at the start, held.
    """
    scene, robot = contact.scene, contact.scene.robot
    plant = CompliantScenePlant(contact)
    joints = np.zeros(robot.n)
    start = robot.state_from_qv(state.q[scene.robot_q], state.v[scene.robot_v]).frame_pose
    hold = Target(start.rotation, start.position, np.zeros(3), np.zeros(3))
    times, speeds, gaps, impulse, peak = [], [], [], np.zeros(3), 0.0
    first, steps = float("nan"), round(duration / period)
    origin, drift = _stacked(scene.momentum(state)), 0.0
    for k in range(steps + 1):
        drift = max(drift, float(np.abs(_stacked(scene.momentum(state)) - origin).max()))
        now = contact.at(state.q, state.v)
        times.append(k * period)
        gaps.append(-now.depth)
        if now.depth > 0.0:
            speeds.append(float(np.linalg.norm(now.relative)))
            if np.isnan(first):
                first = k * period
            if speeds[-1] < grasp_speed:
                grasp = close_grasp(scene, state)
                held, after = grasped_robot(scene, grasp.after)
                drift = max(drift, float(np.abs(robot_momentum(held, after) - origin).max()))
                rest = detumble(held, after, law(held), period, duration - k * period)
                return Sequence(
                    "grasped", first, k * period, impulse, peak, np.array(times),
                    np.array(speeds), np.array(gaps), rest, drift + rest.momentum_drift,
                )  # fmt: skip
        else:
            speeds.append(float("nan"))
        if k == steps:
            break
        if holding is not None:
            measured = robot.state_from_qv(state.q[scene.robot_q], state.v[scene.robot_v])
            joints = holding.command(measured, hold if guide is None else guide(k)).torque
        strike = plant.strike(state, joints, period)
        state, impulse = strike.state, impulse + strike.impulse
        peak = max(peak, strike.peak_force)
    return Sequence(
        "missed" if np.isnan(first) else "bounced", first, float("nan"), impulse, peak,
        np.array(times), np.array(speeds), np.array(gaps), None, drift,
    )  # fmt: skip


def _stacked(momentum: Momentum) -> np.ndarray:
    return np.concatenate([momentum.linear, momentum.angular])
