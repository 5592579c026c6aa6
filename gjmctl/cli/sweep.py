"""``gjmctl sweep SCENARIO`` and ``gjmctl sweep-plot DIR``: a grid of runs on Dask, its plot.

A sweep's ``--set FIELD=VALUES`` is read as ``gjmctl run --set`` (:mod:`gjmctl.cli.settings`):
one value is a field set for every point, several are an axis of the grid. Its arguments
are added when ``sweep`` is parsed (:class:`~gjmctl.cli.common.Parser`): the cap of
``--workers`` comes from :mod:`gjmctl.sweep.cluster`, which no other subcommand loads.
"""

from __future__ import annotations

import argparse

from gjmctl.cli.common import INTERRUPTED, Bounded, Commands, say
from gjmctl.cli.settings import split_settings


def _sweep(arguments: argparse.Namespace) -> int:
    from gjmctl.sweep import sweep

    sets = split_settings(arguments.set, "FIELD=VALUES", "controller.kL=1e4,5e4")
    try:
        table = sweep(
            arguments.scenario,
            sets,
            arguments.output,
            workers=arguments.workers,
            scheduler=arguments.scheduler,
            progress=not arguments.quiet,
        )
    except KeyboardInterrupt:
        say(
            f"gjmctl: interrupted; the finished points are kept in {arguments.output}: "
            "run the same command again to resume"
        )
        return INTERRUPTED
    failed = [row for row in table if row["status"] != "done"]
    print(
        f"{table.points} points: {len(table) - len(failed)} done, {len(failed)} failed; "
        f"table {table.directory / 'results.csv'}"
    )
    for row in failed[:5]:
        print(f"  failed {row['id']}: {row['message']}")
    if len(failed) > 5:
        print(f"  ... and {len(failed) - 5} more (see the table)")
    return 0


def _sweep_plot(arguments: argparse.Namespace) -> int:
    from gjmctl.viz import plot_sweep

    plot_sweep(arguments.sweep_dir, arguments.x, arguments.y, arguments.output)
    print(arguments.output)
    return 0


def add_sweep_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``gjmctl sweep``."""
    from gjmctl.sweep.cluster import MAX_WORKERS

    workers = Bounded("a number of process workers", 1, MAX_WORKERS, whole=True)
    parser.add_argument("scenario", help="bundled scenario name or TOML file")
    parser.add_argument(
        "--set",
        action="append",
        required=True,
        metavar="FIELD=VALUES",
        help="section.key=1e4,5e4 or =[0,0,0],[0.1,0,0] or =random:N:seed=S (repeat: grid)",
    )
    parser.add_argument(
        "--workers",
        type=workers,
        metavar="N",
        help=f"local process workers, {workers.range} (default: the CPUs)",
    )
    parser.add_argument("--scheduler", metavar="ADDRESS", help="use this Dask scheduler instead")
    parser.add_argument("-o", "--output", required=True, metavar="SWEEP_DIR", help="sweep folder")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def add_commands(commands: Commands) -> None:
    """``gjmctl sweep`` (its arguments added when it is parsed) and ``gjmctl sweep-plot``."""
    sweep = commands.add_parser(
        "sweep",
        help="run a scenario over a grid of field values on Dask process workers",
        description="Run a scenario at every point of a grid of field values, on Dask process\n"
        "workers, and write a results table. The same command resumes an interrupted sweep,\n"
        "running again the finished points whose records are missing or damaged.",
        arguments=add_sweep_arguments,
        examples=(
            "gjmctl sweep planar_case1 --set controller.kL=1e4,5e4 -o kl_sweep",
            "gjmctl sweep planar_case1 --set initial.theta=random:8:seed=1 -o starts -q",
        ),
    )
    sweep.set_defaults(handler=_sweep)
    plot = commands.add_parser(
        "sweep-plot",
        help="plot a sweep metric against a swept field",
        description="Plot a metric of a sweep's results against one of its swept fields.",
        examples=("gjmctl sweep-plot kl_sweep --x controller.kL --y settling_time -o kl.png",),
    )
    plot.add_argument("sweep_dir", help="a folder written by gjmctl sweep")
    plot.add_argument("--x", required=True, help="a swept field, e.g. controller.kL")
    plot.add_argument("--y", required=True, help="a metric, e.g. settling_time")
    plot.add_argument("-o", "--output", required=True, help="figure file (.png, .pdf or .svg)")
    plot.set_defaults(handler=_sweep_plot, outputs=("output",))
