"""Choosing the arm's configuration before the strike: the one that disturbs the base least.

A hand that meets the target at a point leaves the arm free in the directions that do not
move that point: robot A's six joints and a point of contact leave three. Each configuration
that puts the hand there meets the same strike, but the impulse reaches the base through a
different arm, so the base's rate after the strike differs. :func:`least_disturbing`
finds such configurations (:func:`reach`, from several seeds) and predicts, with the
impulsive map (:func:`~gjmctl.capture.impact.impulsive_impact`), the base's rate after the
strike for each; the least is the choice (docs/theory.md#pre-impact-choice). A compliant run
of the strike confirms it (docs/experiments.md#pre-impact-choice).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.capture.impact import impulsive_impact
from gjmctl.capture.scene import CaptureScene
from gjmctl.plant import PlantState
from gjmctl.robot import Robot

#: How near the hand must come to the point for a configuration to count [m].
REACHED = 1e-10


class Candidate(NamedTuple):
    """One configuration that puts the hand at the point, and what the strike does to it."""

    theta: np.ndarray
    """The joint angles [rad]."""
    base_rate: float
    """|ω_B| just after the strike, predicted by the impulsive map [rad/s]."""


class Choice(NamedTuple):
    """The configurations tried, least disturbing first."""

    candidates: list[Candidate]

    @property
    def best(self) -> Candidate:
        """The configuration whose base turns slowest after the strike."""
        return self.candidates[0]


def reach(robot: Robot, point: np.ndarray, seed: np.ndarray, steps: int = 200) -> np.ndarray | None:
    """Joint angles that put the hand's frame origin at ``point``, the base where it is.

    Damped least squares on the hand position's Jacobian (the base fixed at the identity),
    from ``seed``; the angles wrapped into (−π, π]. ``None`` where it does not converge to
    :data:`REACHED` or ends outside the URDF's joint limits.
    """
    model, data = robot.model, robot.model.createData()
    theta = np.asarray(seed, dtype=float).copy()
    for _ in range(steps):
        q = robot.configuration(theta)
        pin.framesForwardKinematics(model, data, q)
        error = point - data.oMf[robot.frame_id].translation
        if np.linalg.norm(error) < REACHED:
            theta = np.mod(theta + np.pi, 2.0 * np.pi) - np.pi  # the same pose
            inside = (theta >= model.lowerPositionLimit[7:]) & (
                theta <= model.upperPositionLimit[7:]
            )
            return theta if inside.all() else None
        jacobian = pin.computeFrameJacobian(model, data, q, robot.frame_id, pin.LOCAL_WORLD_ALIGNED)
        arm = jacobian[:3, 6:]
        theta = theta + arm.T @ np.linalg.solve(arm @ arm.T + 1e-8 * np.eye(3), error)
    return None


def least_disturbing(
    scene: CaptureScene,
    target_state: PlantState,
    point: np.ndarray,
    normal: np.ndarray,
    seeds: Sequence[np.ndarray],
    hand_at: Callable[[np.ndarray], np.ndarray],
    restitution: float = 0.0,
    friction: float = 0.3,
) -> Choice:
    """The configurations that put the hand where it strikes, by the base's rate after it.

    Args:
        scene: The robot and the target.
        target_state: The target just before the strike (``FreeTarget.state``).
        point: The contact point, inertial frame [m].
        normal: The contact normal, from the target towards the hand.
        seeds: Joint angles to start :func:`reach` from.
        hand_at: Where the hand's frame origin must be for the contact at ``point`` (for a
            fingertip sphere of radius r: ``point + r n``) [m].
        restitution: Stronge's e of the strike.
        friction: Coulomb's μ of the strike.
    """
    robot = scene.robot
    goal = hand_at(np.asarray(point, dtype=float))
    candidates = []
    for seed in seeds:
        theta = reach(robot, goal, seed)
        if theta is None:
            continue
        q = robot.configuration(theta)
        before = scene.state(PlantState(q, np.zeros(robot.model.nv)), target_state)
        after = impulsive_impact(scene, before, point, normal, restitution, friction).after
        candidates.append(Candidate(theta, float(np.linalg.norm(after.v[3:6]))))
    return Choice(sorted(candidates, key=lambda c: c.base_rate))
