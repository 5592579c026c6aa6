"""``gjmctl plot RUN...``: run records as time histories, or one run's motion figure."""

from __future__ import annotations

import argparse

from gjmctl.cli.common import Bounded, Commands
from gjmctl.exceptions import GjmctlError


def _plot(arguments: argparse.Namespace) -> int:
    from gjmctl.viz import load_run, plot_motion, plot_run

    runs = [load_run(path) for path in arguments.runs]
    if arguments.motion:
        if len(runs) != 1:
            raise GjmctlError(f"--motion draws one run, got {len(runs)}")
        plot_motion(runs[0], arguments.output, at=arguments.at)
    elif arguments.at is not None:
        raise GjmctlError("--at gives the motion figure's snapshot times; use it with --motion")
    else:
        plot_run(runs, arguments.output, labels=arguments.label)
    print(arguments.output)
    return 0


def add_commands(commands: Commands) -> None:
    """``gjmctl plot``."""
    plot = commands.add_parser(
        "plot",
        help="plot run records (time histories or top view)",
        description="Plot run records: time histories (several overlay), or one run's motion.",
        examples=(
            "gjmctl plot sixdof_basic.npz -o basic.png",
            "gjmctl plot slow.npz fast.npz --label slow --label fast -o both.pdf",
            "gjmctl plot coop_tracking.npz --motion --at 4 --at 8 -o motion.svg",
        ),
    )
    moment = Bounded("a time in s", 0.0, 1e9)
    plot.add_argument("runs", nargs="+", help="run records (.npz); several overlay")
    plot.add_argument("-o", "--output", required=True, help="figure file (.png, .pdf or .svg)")
    plot.add_argument(
        "--motion",
        action="store_true",
        help="motion figure of one run (3-D for a spatial task, else seen from above)",
    )
    plot.add_argument(
        "--at",
        action="append",
        type=moment,
        metavar="S",
        help=f"with --motion: outline the robots at this time [s], {moment.range}, instead of "
        "the start and the end (repeat; at most the run's length)",
    )
    plot.add_argument("--label", action="append", help="legend name of each run, in order (repeat)")
    plot.set_defaults(handler=_plot, outputs=("output",))
