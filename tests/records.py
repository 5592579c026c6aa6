"""Synthetic run records for the playback and plot tests.

The simulator is not needed: :func:`synthetic_record` moves a real robot's
joints along a smooth path, lets the base float with zero momentum (Euler
steps of ``pin.integrate``) and fills every channel of
:data:`gjmctl.record.CHANNELS` from the resulting states.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

import gjmctl
from gjmctl.pose_error import pose_error
from gjmctl.record import CHANNELS, FORMAT, META_KEYS, RunRecord, model_meta

#: Joint excursion of the synthetic motion per robot [rad].
EXCURSIONS = {
    "sixdof": np.array([1.2, -0.6, 0.9, 0.5, -0.8, 0.7]),
    "planar3": np.array([0.9, -1.1, 0.8]),
    "planar3_arm": np.array([0.9, -1.1, 0.8]),
}


def synthetic_record(
    robot: gjmctl.Robot | str = "sixdof",
    steps: int = 60,
    period: float = 0.05,
    complete: bool = True,
    status: str = "finished",
    rate_servo: bool = False,
) -> RunRecord:
    """A short run record of ``robot`` moving its joints along a cosine ramp.

    Args:
        robot: A robot or a bundled model name.
        steps: Number of control steps.
        period: Control period T [s].
        complete: The record's ``complete`` flag.
        status: The record's ``status`` message.
        rate_servo: Fill ``rate_command`` (velocity servos) instead of NaN.
    """
    if isinstance(robot, str):
        robot = gjmctl.load_robot(robot)
    duration = steps * period
    excursion = EXCURSIONS.get(robot.name, np.full(robot.n, 0.8))
    theta0 = np.linspace(0.2, -0.2, robot.n)
    q = robot.configuration(theta0)
    rows: dict[str, list[np.ndarray]] = {name: [] for name in CHANNELS}
    target_offset = np.array([0.05, -0.03, 0.02])
    for k in range(steps):
        t = k * period
        phase = np.pi * t / duration
        theta = theta0 + excursion * 0.5 * (1.0 - np.cos(phase))
        theta_dot = excursion * 0.5 * np.sin(phase) * np.pi / duration
        base = pin.XYZQUATToSE3(q[:7])
        state = robot.state(
            theta, theta_dot, base_pose=gjmctl.Pose(base.rotation, base.translation)
        )
        rotation, position = state.frame_pose
        decay = np.exp(-t / duration)
        target_position = position + decay * target_offset
        target_rotation = pin.exp3(decay * np.array([0.0, 0.0, 0.1])) @ rotation
        error = pose_error(rotation, position, target_rotation, target_position)
        torque = robot.reduced_inertia(state) @ (excursion * 0.5 * np.cos(phase))
        singular = state.singularity
        row = {
            "time": t,
            "q": state.q,
            "v": state.v,
            "theta_dot": state.theta_dot,
            "torque_command": torque,
            "torque_applied": 0.9 * torque,
            "rate_command": theta_dot if rate_servo else np.full(robot.n, np.nan),
            "target_position": target_position,
            "target_rotation": target_rotation,
            "target_linear_velocity": state.frame_twist[:3],
            "target_angular_velocity": state.frame_twist[3:],
            "frame_position": position,
            "frame_rotation": rotation,
            "frame_twist": state.frame_twist,
            "position_error": error.position,
            "orientation_error": error.orientation,
            "lyapunov": 0.5 * float(error.position @ error.position) + state.kinetic_energy,
            "damping_margin": 1.0 + 0.1 * np.sin(phase),
            "momentum_linear": state.momentum.linear,
            "momentum_angular": state.momentum.angular,
            "center_of_mass": state.center_of_mass,
            "kinetic_energy": state.kinetic_energy,
            "gjm_determinant": [singular.determinant],
            "gjm_min_singular": [singular.smallest_singular_value],
            "base_position": base.translation,
            "base_rotation": base.rotation,
        }
        for name, value in row.items():
            rows[name].append(np.asarray(value, dtype=float))
        q = pin.integrate(robot.model, state.q, state.v * period)
    channels = {name: np.array(values) for name, values in rows.items()}
    meta = {
        "format": FORMAT,
        "complete": complete,
        "status": status,
        "scenario_name": f"synthetic_{robot.name}",
        "scenario_text": "",
        **model_meta(robot),
        "period": period,
        "gjmctl_version": gjmctl.__version__,
        "pinocchio_version": pin.__version__,
    }
    missing = set(META_KEYS) - set(meta)
    assert not missing, missing
    return RunRecord(channels, meta)


def save_synthetic(path: Path, robot: gjmctl.Robot | str = "sixdof", **options) -> Path:
    """Write :func:`synthetic_record` to ``path`` and return the path."""
    return synthetic_record(robot, **options).save(path)


def record_with_edited_model(directory: Path, steps: int = 5) -> tuple[RunRecord, Path]:
    """A planar3 record whose ``model_source`` file has changed since it was recorded.

    Returns:
        The record and the edited URDF file (its hash differs from the record's).
    """
    run = synthetic_record("planar3", steps=steps)
    urdf = directory / "planar3.urdf"
    urdf.write_text(run.meta["model_urdf"].replace("<robot ", "<!-- edited -->\n<robot ", 1))
    run.meta["model_source"] = str(urdf)
    return run, urdf
