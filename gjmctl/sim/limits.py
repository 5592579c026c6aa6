"""Joint limits: the plant does not enforce them, so a run notes and warns when it leaves them.

A free-floating arm in space has joint limits like any arm (its URDF's
``<limit lower upper>``), but gjmctl's plants integrate the free dynamics and
never stop a joint. After a run, :func:`note_joint_limits` looks at the
recorded angles once (not in the per-period loop): the record's
``meta["joint_limits"]`` gets, for each joint that left its limits, the first
time it did and its angle then, and one :class:`JointLimitWarning` per joint
says so. Continuous joints (±1e9 rad) never count.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from gjmctl.record import RunRecord
from gjmctl.robot import Robot

#: Angles this far past a limit [rad] still count as inside (rounding of the integrator).
TOLERANCE = 1e-9


class JointLimitWarning(UserWarning):
    """A run took a joint outside its URDF limits (the plant does not enforce them)."""


def system_robots(system: Any) -> list[tuple[str, Robot, slice]]:
    """(joint-name prefix, robot, its slice of the record's ``q``) for each robot of a system.

    A system with several robots says so itself (``robot_slices()``, as
    :class:`~gjmctl.coop.robots_system.CoopRobotsSystem` does); one robot is the whole ``q``.
    """
    robot = getattr(system, "robot", None)
    if robot is not None:
        return [("", robot, slice(0, robot.model.nq))]
    return system.robot_slices()


def joint_limit_excursions(
    time: np.ndarray, q: np.ndarray, robots: list[tuple[str, Robot, slice]]
) -> dict[str, dict[str, float]]:
    """Each joint that left its limits -> first time [s], its angle then, the limits [rad]."""
    found: dict[str, dict[str, float]] = {}
    for prefix, robot, columns in robots:
        theta = np.asarray(q)[:, columns][:, 7:]
        lower = robot.model.lowerPositionLimit[7:]
        upper = robot.model.upperPositionLimit[7:]
        outside = (theta < lower - TOLERANCE) | (theta > upper + TOLERANCE)  # NaN: inside
        for j in np.flatnonzero(outside.any(axis=0)):
            k = int(np.argmax(outside[:, j]))
            found[prefix + robot.joint_names[j]] = {
                "time": float(time[k]),
                "angle": float(theta[k, j]),
                "lower": float(lower[j]),
                "upper": float(upper[j]),
            }
    return found


def note_joint_limits(record: RunRecord, system: Any) -> None:
    """Record (``meta["joint_limits"]``) and warn, once per joint, where a run left the limits.

    Warns:
        JointLimitWarning: One per joint that left its limits.
    """
    if record.steps == 0 or "q" not in record.channels:
        return
    found = joint_limit_excursions(record["time"], record["q"], system_robots(system))
    record.meta["joint_limits"] = found
    name = record.meta.get("scenario_name", "run")
    for joint, where in found.items():
        warnings.warn(
            f"{name}: joint {joint!r} left its URDF limits [{where['lower']:g}, "
            f"{where['upper']:g}] rad at t = {where['time']:.3f} s (θ = {where['angle']:.4g} rad); "
            "the plant does not enforce joint limits",
            JointLimitWarning,
            stacklevel=4,
        )
