"""The ``gjmctl`` command line: a thin layer over the Python API.

Every subcommand is a few calls into :mod:`gjmctl`; ``main(argv)`` returns the
exit status so tests can call it directly. A :class:`gjmctl.GjmctlError` is
printed as one line (``gjmctl: error: ...``) with exit status 2, never as a
traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np

from gjmctl.exceptions import GjmctlError
from gjmctl.robot import Robot, load_robot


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
    robot = load_robot(arguments.model, frame=arguments.frame)
    print(describe(robot))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gjmctl``."""
    parser = argparse.ArgumentParser(
        prog="gjmctl", description="Transpose-GJM control of free-floating space robots."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    info = commands.add_parser("info", help="describe a robot model")
    info.add_argument(
        "model", help="bundled model name (sixdof, planar3, planar3_arm) or URDF path"
    )
    info.add_argument("--frame", help="controlled frame (default: the model's)")
    info.set_defaults(handler=_info)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    arguments = build_parser().parse_args(argv)
    try:
        return arguments.handler(arguments)
    except GjmctlError as exc:
        print(f"gjmctl: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
