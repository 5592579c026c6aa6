"""``gjmctl info MODEL``: a robot model described."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

import numpy as np

from gjmctl.cli.common import Commands

if TYPE_CHECKING:
    from gjmctl.robot import Robot


def _format_matrix(matrix: np.ndarray) -> str:
    return np.array2string(matrix, precision=4, suppress_small=True, max_line_width=120)


def describe(robot: Robot) -> str:
    """A human-readable summary: bodies, masses, joints, frame, J* and H* at θ = 0."""
    model = robot.model
    lines = [f"model {robot.name} ({robot.source})", f"  sha256 {robot.urdf_sha256}", "bodies:"]
    for index in range(1, model.njoints):
        inertia = model.inertias[index]
        lines.append(
            f"  {model.names[index]:<24} mass {inertia.mass:10.3f} kg   "
            f"inertia diag {np.array2string(np.diag(inertia.inertia), precision=3)} kg·m²"
        )
    lines.append(f"total mass {robot.total_mass:.3f} kg")
    lines.append(f"base link {robot.base_link} (free flyer)")
    lines.append(f"arm joints ({robot.n}): {', '.join(robot.joint_names)}")
    lines.append(f"controlled frame {robot.frame_name}, {robot.task} task")
    state = robot.state(np.zeros(robot.n))
    lines.append("GJM J* at θ = 0:")
    lines.append(_format_matrix(state.gjm))
    lines.append("reduced inertia H* at θ = 0 [kg·m²]:")
    lines.append(_format_matrix(state.reduced_inertia))
    return "\n".join(lines)


def _info(arguments: argparse.Namespace) -> int:
    from gjmctl.robot import load_robot

    robot = load_robot(arguments.model, frame=arguments.frame)
    print(describe(robot))
    return 0


def add_commands(commands: Commands) -> None:
    """``gjmctl info``."""
    info = commands.add_parser(
        "info",
        help="describe a robot model",
        description="Describe a robot model: bodies, masses, joints, frame, J* and H* at θ = 0.",
        examples=(
            "gjmctl info sixdof",
            "gjmctl info planar3 --frame link2",
            "gjmctl info my_robot.urdf",
        ),
    )
    info.add_argument(
        "model", help="bundled model name (sixdof, planar3, planar3_arm) or URDF path"
    )
    info.add_argument("--frame", help="controlled frame (default: the model's)")
    info.set_defaults(handler=_info)
