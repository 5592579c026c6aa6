"""``gjmctl design SCENARIO``: the design printed and written (§design).

A thin layer over :mod:`gjmctl.design`, in three forms:

* ``gjmctl design SCENARIO`` (:func:`run_design`, over
  :func:`~gjmctl.design.suggest.design_scenario`): the outputs are checked before the
  runs, the suggested scenario is written atomically, and the boundaries, the bound
  used and the suggestion are printed;
* ``--dispersion N`` (:func:`run_dispersed_design`, over
  :func:`~gjmctl.design.dispersed.design_dispersed`, §dispersed-design): the same, and
  the answer for N models sampled from the scenario's ``[dispersion]``
  (:func:`report`); the ``[dispersion]`` and the figure's path are checked before any run;
* ``--delay-region`` (:func:`run_delay_region`, over
  :func:`~gjmctl.design.delay_region.delay_region`, §delay-region): the stable region
  over T and the delay; the figure's path is checked before the runs, the boundaries
  are printed (the predicted, the damping loop's and the simulated one at each
  bisected delay, with their gap), and the figure is drawn.

The arguments are added when ``design`` is parsed (:class:`~gjmctl.cli.common.Parser`):
their defaults and choices come from :mod:`gjmctl.design`, which no other
subcommand loads.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from gjmctl.cli.common import RUN_FAILED, Commands, say, watch
from gjmctl.cli.settings import add_set_argument, load_with_settings

if TYPE_CHECKING:
    from gjmctl.design.dispersed import DispersedDesign


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``gjmctl design``, ``--dispersion N`` and ``--delay-region`` among them."""
    from gjmctl.design.bounds import DEFAULT_MARGIN
    from gjmctl.design.suggest import CHANGES

    parser.add_argument("scenario", help="bundled scenario name or TOML file")
    add_set_argument(parser)
    parser.add_argument("-o", "--output", help="suggested scenario (default NAME_designed.toml)")
    parser.add_argument("--figure", metavar="FIG", help="design figure (.png, .pdf or .svg)")
    parser.add_argument(
        "--margin",
        type=_fraction,
        default=DEFAULT_MARGIN,
        help=f"the suggestion's fraction of the boundary, in (0, 1] ({DEFAULT_MARGIN:g})",
    )
    parser.add_argument(
        "--delay", type=_nonnegative, help="computation delay in periods (the scenario's)"
    )
    parser.add_argument(
        "--duration", type=_seconds, help="length of the run read [s] (the scenario's)"
    )
    parser.add_argument(
        "--change",
        choices=CHANGES,
        default=CHANGES[0],
        help="what the suggested scenario sets: the gains at T, or T (gains)",
    )
    parser.add_argument(
        "--delay-region",
        action="store_true",
        help="instead: the stable region over T and the delay, runs against the predicted "
        "boundary (with --figure; about a minute)",
    )
    parser.add_argument(
        "--dispersion",
        type=int,
        metavar="N",
        help="also answer for N models sampled from the scenario's [dispersion] (seeds "
        "seed .. seed+N-1)",
    )
    parser.add_argument(
        "--dispersion-figure",
        metavar="FIG",
        help="with --dispersion: mu of every sampled model along the motion (.png, .pdf, .svg)",
    )


def run_design(arguments: argparse.Namespace) -> None:
    """Design the scenario, write the suggestion (and the figure), print the result.

    Raises:
        GjmctlError: A bad scenario or output (checked before the runs).
        DivergenceError: Every run of the scenario diverged, even scaled down.
    """
    if arguments.delay_region:
        run_delay_region(arguments)
        return
    from gjmctl.design.suggest import design_scenario, suggested_scenario, write_scenario
    from gjmctl.file_io import check_output, plain_file_name

    scenario = load_with_settings(arguments.scenario, arguments.set, "design")
    output = arguments.output or plain_file_name(f"{scenario.name}_designed", ".toml")
    check_output(output, "suggested scenario", "designed.toml")
    watch(output)
    if arguments.figure is not None:
        check_output(arguments.figure, "figure", "figure.png")
    result = design_scenario(scenario, arguments.margin, arguments.delay, arguments.duration)
    write_scenario(suggested_scenario(result, arguments.change), output)
    design, motion = result.design, result.motion
    by_mu, by_rho, suggested = design.by_damping_margin, design.by_radius, design.suggested
    if motion.diverged:
        print(
            f"{scenario.name}: {motion.diverged[0]}; the motion read is a run's with the "
            f"gains scaled by {motion.scale:.3g}"
        )
    print(
        f"{scenario.name}: T = {design.period:g} s, delay {design.delay:g} T, "
        f"{len(result.profile.time)} configurations over {motion.time[-1]:.2f} s"
    )
    print(
        f"  peak mu {design.peak_damping_margin:.3f} at t = {design.peak_time:.2f} s, "
        f"peak radius {design.peak_radius:.4f}"
    )
    print(
        f"  largest T {by_mu.period:.4g} s (s {by_mu.scale:.4g}) by mu < 2, "
        f"{by_rho.period:.4g} s (s {by_rho.scale:.4g}) by radius < 1; used: {design.bound}"
    )
    print(
        f"  suggested, margin {design.margin:g}: T {suggested.period:.4g} s "
        f"or s {suggested.scale:.4g}; scenario ({arguments.change} changed) {output}"
    )
    if arguments.figure is not None:
        from gjmctl.viz.design_plot import plot_design

        plot_design(result, arguments.figure)
        print(f"  figure {arguments.figure}")


def report(result: DispersedDesign) -> list[str]:
    """The lines ``gjmctl design --dispersion N`` prints."""
    worst, largest, suggested = result.worst, result.largest, result.suggested
    design = result.nominal.design
    verdict = "keep" if result.keeps_margin else "do not keep"
    return [
        f"  dispersion: T = {design.period:g} s and these gains {verdict} mu < 2 for all "
        f"{len(result.samples)} sampled models (peak mu {result.peak_damping_margin:.3f})",
        f"  worst sample: seed {worst.seed}, peak mu {worst.design.peak_damping_margin:.3f} at "
        f"t = {worst.design.peak_time:.2f} s; used: {worst.design.bound}",
        f"  largest T for all {largest.period:.4g} s (s {largest.scale:.4g}); suggested, "
        f"margin {design.margin:g}: T {suggested.period:.4g} s or s {suggested.scale:.4g}",
    ]


def run_dispersed_design(arguments: argparse.Namespace) -> None:
    """``gjmctl design`` (:func:`run_design`), and :func:`report` after.

    The report is for ``--dispersion N`` sampled models, and only with it.

    Raises:
        ScenarioError: The scenario has no ``[dispersion]`` or N < 1 (before any run).
    """
    from gjmctl.exceptions import ScenarioError

    if arguments.dispersion is None:
        if arguments.dispersion_figure is not None:
            raise ScenarioError("--dispersion-figure FIG needs --dispersion N (the models drawn)")
        run_design(arguments)
        return
    from gjmctl.design.dispersed import check_models, design_dispersed, sampled_spreads
    from gjmctl.file_io import check_output

    scenario = load_with_settings(arguments.scenario, arguments.set, "design")
    sampled_spreads(scenario)
    check_models(arguments.dispersion)
    figure = arguments.dispersion_figure
    if figure is not None:
        check_output(figure, "figure", "figure.png")
    run_design(arguments)
    result = design_dispersed(
        scenario,
        arguments.dispersion,
        arguments.margin,
        arguments.delay,
        arguments.duration,
    )
    for line in report(result):
        print(line)
    if figure is not None:
        from gjmctl.viz.dispersion_plot import plot_dispersed_design

        plot_dispersed_design(result, figure)
        print(f"  dispersion figure {figure}")


def run_delay_region(arguments: argparse.Namespace) -> None:
    """Simulate the region, print the boundaries, draw the figure (if ``--figure``).

    Raises:
        GjmctlError: A bad scenario or figure path (checked before the runs).
    """
    from gjmctl.design.delay_region import delay_region
    from gjmctl.file_io import check_output

    scenario = load_with_settings(arguments.scenario, arguments.set, "design")
    if arguments.figure is not None:
        check_output(arguments.figure, "figure", "figure.png")
    region = delay_region(scenario)
    runs = len(region.runs)
    stable = sum(run.stable for run in region.runs)
    print(
        f"{region.scenario}: mu {region.peak_damping_margin:.4g} at T = {region.period:g} s; "
        f"{runs} runs over T and the delay, {stable} stable"
    )
    print("  delay [T]  predicted T [s]  damping loop T [s]  simulated T [s]  gap")
    for delay, predicted, loop, simulated in zip(
        region.delays, region.predicted, region.damping_loop, region.simulated, strict=True
    ):
        if math.isfinite(simulated):
            print(
                f"  {delay:9.4g}  {predicted:15.5g}  {loop:18.5g}  {simulated:15.5g}  "
                f"{simulated / predicted - 1.0:+.2%}"
            )
    if arguments.figure is not None:
        from gjmctl.viz.delay_region_plot import plot_delay_region

        plot_delay_region(region, arguments.figure)
        print(f"  figure {arguments.figure}")


def _design(arguments: argparse.Namespace) -> int:
    from gjmctl.exceptions import DivergenceError

    try:
        run_dispersed_design(arguments)  # gjmctl design, and the answer for --dispersion N
    except DivergenceError as exc:  # every run of the scenario diverged, even scaled down
        say(f"gjmctl: error: {exc}")
        return RUN_FAILED
    return 0


def add_commands(commands: Commands) -> None:
    """``gjmctl design``; its arguments are added when it is parsed (module doc)."""
    design = commands.add_parser(
        "design",
        help="choose T and the gains from mu along a scenario's motion",
        arguments=add_arguments,
        examples=(
            "gjmctl design sixdof_basic -o basic_designed.toml --figure design.png",
            "gjmctl design sixdof_basic --set simulation.period=0.02 --change period",
            "gjmctl design sixdof_dispersed --dispersion 8",
        ),
    )
    design.set_defaults(handler=_design, outputs=("figure", "dispersion_figure"))


def _number(text: str, valid: str, accept: Callable[[float], bool]) -> float:
    """A finite number that ``accept`` takes (argparse type)."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (math.isfinite(value) and accept(value)):
        raise argparse.ArgumentTypeError(f"{text!r}: expected {valid}")
    return value


def _fraction(text: str) -> float:
    return _number(text, "a number in (0, 1]", lambda value: 0.0 < value <= 1.0)


def _nonnegative(text: str) -> float:
    return _number(text, "a number >= 0", lambda value: value >= 0.0)


def _seconds(text: str) -> float:
    return _number(text, "a time in s, > 0", lambda value: value > 0.0)
