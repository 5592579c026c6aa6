"""``gjmctl design SCENARIO``: its arguments, and the design printed and written (§design).

A thin layer over :func:`~gjmctl.design.suggest.design_scenario`: the outputs
are checked before the runs, the suggested scenario is written atomically, and
the boundaries, the bound used and the suggestion are printed.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np

from gjmctl.design.bounds import DEFAULT_MARGIN
from gjmctl.design.suggest import CHANGES, design_scenario, suggested_scenario, write_scenario
from gjmctl.files import check_output, plain_file_name
from gjmctl.sim.spec import load_scenario


def add_design_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``gjmctl design``."""
    parser.add_argument("scenario", help="bundled scenario name or TOML file")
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


def run_design(arguments: argparse.Namespace) -> None:
    """Design the scenario, write the suggestion (and the figure), print the result.

    Raises:
        GjmctlError: A bad scenario or output (checked before the runs).
        DivergenceError: Every run of the scenario diverged, even scaled down.
    """
    if arguments.delay_region:
        from gjmctl.design.region_command import run_delay_region

        run_delay_region(arguments)
        return
    scenario = load_scenario(arguments.scenario)
    output = arguments.output or plain_file_name(f"{scenario.name}_designed", ".toml")
    check_output(output, "suggested scenario", "designed.toml")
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


def _number(text: str, valid: str, accept: Callable[[float], bool]) -> float:
    """A finite number that ``accept`` takes (argparse type)."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (np.isfinite(value) and accept(value)):
        raise argparse.ArgumentTypeError(f"{text!r}: expected {valid}")
    return value


def _fraction(text: str) -> float:
    return _number(text, "a number in (0, 1]", lambda value: 0.0 < value <= 1.0)


def _nonnegative(text: str) -> float:
    return _number(text, "a number >= 0", lambda value: value >= 0.0)


def _seconds(text: str) -> float:
    return _number(text, "a time in s, > 0", lambda value: value > 0.0)
