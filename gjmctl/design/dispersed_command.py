"""``gjmctl design SCENARIO --dispersion N``: the design for N sampled plants (§dispersed-design).

A thin layer over :func:`~gjmctl.design.dispersed.design_dispersed` around
``gjmctl design`` (:mod:`gjmctl.design.command`): its arguments and
``--dispersion N``, ``--dispersion-figure FIG``; the scenario's ``[dispersion]``
and the figure's path are checked before any run.
"""

from __future__ import annotations

import argparse

from gjmctl.design import command
from gjmctl.design.dispersed import (
    DispersedDesign,
    check_models,
    design_dispersed,
    sampled_spreads,
)
from gjmctl.exceptions import ScenarioError
from gjmctl.files import check_output
from gjmctl.sim.spec import load_scenario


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


def add_design_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``gjmctl design`` (:mod:`gjmctl.design.command`) and ``--dispersion N``."""
    command.add_design_arguments(parser)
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


def run_dispersed_design(arguments: argparse.Namespace) -> None:
    """``gjmctl design`` (:func:`~gjmctl.design.command.run_design`), and :func:`report` after.

    The report is for ``--dispersion N`` sampled models, and only with it.

    Raises:
        ScenarioError: The scenario has no ``[dispersion]`` or N < 1 (before any run).
    """
    if arguments.dispersion is None:
        if arguments.dispersion_figure is not None:
            raise ScenarioError("--dispersion-figure FIG needs --dispersion N (the models drawn)")
        command.run_design(arguments)
        return
    scenario = load_scenario(arguments.scenario)
    sampled_spreads(scenario)
    check_models(arguments.dispersion)
    figure = arguments.dispersion_figure
    if figure is not None:
        check_output(figure, "figure", "figure.png")
    command.run_design(arguments)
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
