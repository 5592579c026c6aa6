"""A generated ring of M identical robots around one disc (for benchmarks and tests).

Import it as ``from benchmarks.ring import ring_of_robots`` (the repository
root is on pytest's ``pythonpath``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from gjmctl.coop import OBJECT_531, CooperativeSystem, ObjectBody, assemble, rim_grasp
from gjmctl.exceptions import GraspError
from gjmctl.pose import Pose
from gjmctl.robot import Robot, load_robot


class Ring(NamedTuple):
    """A generated ring of robots around one object."""

    system: CooperativeSystem
    """The cooperative system."""
    thetas: list[np.ndarray]
    """Initial joint angles of each robot [rad]."""
    object_pose: Pose
    """Initial object pose (identity: object CoM at the origin)."""


def ring_of_robots(
    count: int,
    robot: str | Robot = "planar3_arm",
    obj: ObjectBody = OBJECT_531,
    theta: Sequence[float] = (-0.8, 1.5, 0.8),
) -> Ring:
    """M copies of one robot evenly spaced around a disc, hands on the rim pointing inwards.

    Robot h grasps at polar angle ``2π h / M`` (:func:`~gjmctl.coop.rim_grasp`);
    every robot starts at the same joint angles. For large M the robots'
    bodies overlap in space; the dynamics do not care (no collisions are
    modelled).

    Args:
        count: Number of robots M ≥ 1.
        robot: A bundled model name or a :class:`~gjmctl.Robot` (default: the
            paper's planar arm, robot B without the disc).
        obj: The object; default the 3.0 m, 100 kg disc of experiment 5.3.1.
        theta: Joint angles of every robot [rad].

    Raises:
        GraspError: ``count`` < 1.
    """
    if int(count) != count or count < 1:
        raise GraspError(f"a ring needs a positive whole number of robots, got {count}")
    model = load_robot(robot) if isinstance(robot, str) else robot
    grasps = [rim_grasp(2.0 * np.pi * h / count, obj.radius) for h in range(int(count))]
    system = assemble([model] * int(count), obj, grasps)
    thetas = [np.asarray(theta, dtype=float).copy() for _ in range(int(count))]
    return Ring(system, thetas, Pose())
