"""``gjmctl design SCENARIO``: the design printed and written (§design).

A thin layer over :mod:`gjmctl.design`, in three forms:

* ``gjmctl design SCENARIO`` (:func:`run_design`, over
  :func:`~gjmctl.design.suggest.design_scenario` and
  :func:`~gjmctl.design.verify.checked_suggestion`): the outputs are checked before the
  runs; the boundaries and the suggestion are printed, its run checked against the
  torque limits (the gains lowered where one binds, and what binds said) and its
  momentum drift against the scenario's run's, and the checked suggestion is written
  atomically (:func:`suggestion_lines`);
* ``--dispersion N`` (:func:`run_dispersed_design`, over
  :func:`~gjmctl.design.dispersed.design_dispersed`, §dispersed-design): the same, and
  the answer for N models sampled from the scenario's ``[dispersion]``
  (:func:`report`), and the scenario written is the one for all N; the ``[dispersion]``
  and the figure's path are checked before any run;
* ``--delay-region`` (:func:`run_delay_region`, over
  :func:`~gjmctl.design.delay_region.delay_region`, §delay-region): the stable region
  over T and the delay; the figure's path is checked before the runs, the boundaries
  are printed (the predicted, the damping loop's and the simulated one at each
  bisected delay, with their gap), and the figure is drawn.

The long work (the N models, the region's runs) shows a tqdm bar on stderr, none
with ``-q``; the results go to stdout.

The arguments (:mod:`gjmctl.cli.design_flags`, with the ranges of the numeric flags)
are added when ``design`` is parsed (:class:`~gjmctl.cli.common.Parser`): their
defaults and choices come from :mod:`gjmctl.design`, which no other subcommand loads.
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from gjmctl.cli.common import RUN_FAILED, Commands, keep, kept_elsewhere, say, watch
from gjmctl.cli.design_flags import (
    add_arguments,
    check_region_flags,
    check_run_flags,
    tuning_asked,
)
from gjmctl.cli.design_output import design_lines
from gjmctl.cli.design_output import newton_metres as _newton_metres
from gjmctl.cli.design_output import progress_bar as _progress_bar
from gjmctl.cli.settings import load_with_settings

if TYPE_CHECKING:
    from gjmctl.design.dispersed import DispersedDesign
    from gjmctl.design.verify import Suggestion


def run_design(arguments: argparse.Namespace) -> None:
    """Design the scenario, check and write the suggestion (and the figure), print the result.

    With ``--dispersion N`` the answer is for N sampled models, and so is the scenario
    written; with ``--delay-region`` the region instead (:func:`run_delay_region`); with
    ``--tune`` (or a constraint of it) the tuned design instead
    (:func:`~gjmctl.cli.design_tuned.run_tuned_design`).

    Raises:
        GjmctlError: A bad scenario, flag (:func:`~gjmctl.cli.design_flags.check_run_flags`)
            or output (checked before the runs).
        DivergenceError: Every run of the scenario diverged, even scaled down.
    """
    if tuning_asked(arguments):
        from gjmctl.cli.design_tuned import run_tuned_design

        run_tuned_design(arguments)
        return
    if arguments.delay_region:
        run_delay_region(arguments)
        return
    from gjmctl.design.bounds import DEFAULT_MARGIN
    from gjmctl.design.suggest import design_scenario, write_scenario
    from gjmctl.design.verify import checked_suggestion
    from gjmctl.file_io import check_output, plain_file_name

    scenario = load_with_settings(arguments.scenario, arguments.set, "design")
    check_run_flags(scenario, arguments.delay, arguments.duration)
    margin = DEFAULT_MARGIN if arguments.margin is None else arguments.margin
    models = arguments.dispersion
    if models is not None:
        from gjmctl.design.dispersed import sampled_spreads

        sampled_spreads(scenario)
    output = arguments.output or plain_file_name(f"{scenario.name}_designed", ".toml")
    check_output(output, "suggested scenario", "designed.toml")
    watch(output)
    for figure in (arguments.figure, arguments.dispersion_figure):
        if figure is not None:
            check_output(figure, "figure", "figure.png")
    dispersed = None
    if models is None:
        result = design_scenario(scenario, margin, arguments.delay, arguments.duration)
        designed, note = result, ""
    else:
        from gjmctl.design.dispersed import design_dispersed

        with _progress_bar(arguments.quiet, f"{scenario.name}: sampled models", "model") as bar:
            dispersed = design_dispersed(
                scenario,
                models,
                margin,
                arguments.delay,
                arguments.duration,
                progress=bar,
            )
        result, designed, note = dispersed.nominal, dispersed.for_all, dispersed.note
    for line in design_lines(result):
        print(line)
    if dispersed is not None:
        for line in report(dispersed):
            print(line)
    suggestion = checked_suggestion(designed, arguments.change, note)
    written = keep(output, "the scenario", write_scenario, suggestion.scenario)
    for line in suggestion_lines(suggestion, str(written), dispersed is not None):
        print(line)
    if arguments.figure is not None:
        from gjmctl.viz.design_plot import plot_design

        figure = keep(arguments.figure, "the figure", plot_design, result)
        print(f"  figure {figure}")
    if dispersed is not None and arguments.dispersion_figure is not None:
        from gjmctl.viz.dispersion_plot import plot_dispersed_design

        figure = keep(arguments.dispersion_figure, "the figure", plot_dispersed_design, dispersed)
        print(f"  dispersion figure {figure}")


def suggestion_lines(suggestion: Suggestion, output: str, for_all: bool = False) -> list[str]:
    """The lines ``gjmctl design`` prints on the checked suggestion and the file written.

    They say what binds (``bound by: damping margin``, ``bound by: effort limit of
    joint2 (100 N·m)``), the run's peak torque against its limit, and its momentum
    drift against the scenario's run's, with a warning where it grew.
    """
    run, first = suggestion.run, suggestion.margin_run
    joint = suggestion.binding_joint
    limit = suggestion.limits[joint]
    lines = []
    if suggestion.change == "gains" and suggestion.limited:
        worst = int((first.peak_torque / suggestion.limits).argmax())
        lines.append(
            f"  torques: gains ×{suggestion.margin_scale:.4g} ask {first.peak_torque[worst]:.4g} "
            f"N·m of {suggestion.joints[worst]} (limit {suggestion.limits[worst]:.4g} N·m); "
            + (
                f"×{suggestion.scale:.4g} keeps every limit ({suggestion.runs} runs)"
                if suggestion.within_limits
                else f"no scale of {suggestion.runs} runs kept them"
            )
        )
    what = (
        f"gains ×{suggestion.scale:.4g} at T = {suggestion.period:g} s"
        if suggestion.change == "gains"
        else f"T = {suggestion.period:.4g} s, the gains kept"
    )
    delay = getattr(suggestion.scenario.digital, "delay", 0.0) or 0.0
    if delay:
        what += f", delay {delay:g} T"
    lines.append(f"  bound by: {suggestion.bound}")
    if not run.complete:
        lines.append(f"  warning: the designed run did not run through: {run.status}")
    if not suggestion.within_limits:
        over = ", ".join(suggestion.over_limits)
        lines.append(
            f"  warning: peak |tau| {run.peak_torque[joint]:.4g} N·m of {suggestion.joints[joint]}"
            f" is over its {suggestion.limit_kinds[joint]} ({limit:.4g} N·m; over: {over})"
            + (
                ": the period does not lower the torques; --change gains scales them "
                "within the limits"
                if suggestion.change == "period"
                else ""
            )
        )
    lines.append(
        f"  designed run: {run.status}, peak |tau| {run.peak_torque[joint]:.4g} N·m of "
        f"{suggestion.joints[joint]} (limit {_newton_metres(limit)}), peak mu "
        f"{run.peak_damping_margin:.3f}, momentum drift {run.momentum_drift:.2g} (the "
        f"scenario's run: {suggestion.nominal_drift:.2g})"
    )
    if suggestion.drift_grew and run.complete:
        lines.append(
            f"  warning: the designed run's momentum drift is "
            f"{run.momentum_drift / suggestion.nominal_drift:.3g} times the scenario's run's: "
            "its plant step is too coarse for the motion; lower [simulation] max_step"
        )
    lines.append(f"  scenario ({what}{' for all' if for_all else ''}) {output}")
    return lines


def report(result: DispersedDesign) -> list[str]:
    """The lines ``gjmctl design --dispersion N`` prints on the N sampled models."""
    worst, largest, suggested = result.worst, result.largest, result.suggested
    design = result.nominal.design
    verdict = "keep" if result.keeps_margin else "do not keep"
    return [
        f"  dispersion: T = {design.period:g} s and these gains {verdict} mu < 2 for all "
        f"{len(result.samples)} sampled models (peak mu {result.peak_damping_margin:.3f})",
        f"  worst sample: seed {worst.seed}, peak mu {worst.design.peak_damping_margin:.3f} at "
        f"t = {worst.design.peak_time:.2f} s; used: {worst.design.bound}",
        f"  largest T for all {largest.period:.4g} s (gains ×{largest.scale:.4g}); suggested "
        f"for all, margin {design.margin:g}: T {suggested.period:.4g} s or gains "
        f"×{suggested.scale:.4g}",
    ]


def run_dispersed_design(arguments: argparse.Namespace) -> None:
    """``gjmctl design`` (:func:`run_design`), ``--dispersion-figure`` refused without N.

    Raises:
        ScenarioError: ``--dispersion-figure`` without ``--dispersion N``, or a
            scenario without ``[dispersion]`` (before any run).
    """
    from gjmctl.exceptions import ScenarioError

    if arguments.dispersion is None and arguments.dispersion_figure is not None:
        raise ScenarioError("--dispersion-figure FIG needs --dispersion N (the models drawn)")
    run_design(arguments)


def run_delay_region(arguments: argparse.Namespace) -> None:
    """Simulate the region, print the boundaries, draw the figure (if ``--figure``).

    Raises:
        GjmctlError: A flag it does not use, a bad scenario or figure path (checked
            before the runs).
    """
    from gjmctl.design.delay_region import delay_region
    from gjmctl.file_io import check_output

    check_region_flags(arguments)
    scenario = load_with_settings(arguments.scenario, arguments.set, "design")
    if arguments.figure is not None:
        check_output(arguments.figure, "figure", "figure.png")
    with _progress_bar(arguments.quiet, f"{scenario.name}: delay region", "run") as bar:
        region = delay_region(scenario, progress=bar)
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

        figure = keep(arguments.figure, "the figure", plot_delay_region, region)
        print(f"  figure {figure}")


def _design(arguments: argparse.Namespace) -> int:
    from gjmctl.exceptions import DivergenceError

    try:
        run_dispersed_design(arguments)  # gjmctl design, and the answer for --dispersion N
    except DivergenceError as exc:  # every run of the scenario diverged, even scaled down
        say(f"gjmctl: error: {exc}")
        return RUN_FAILED
    return kept_elsewhere()  # an output its folder refused is in the temporary folder: 1


def add_commands(commands: Commands) -> None:
    """``gjmctl design``; its arguments are added when it is parsed (module doc)."""
    design = commands.add_parser(
        "design",
        help="choose T and the gains from mu along a scenario's motion",
        arguments=add_arguments,
        examples=(
            "gjmctl design sixdof_basic -o basic_designed.toml --figure design.png",
            "gjmctl design sixdof_dispersed --dispersion 8 --set simulation.period=0.02",
            "gjmctl design sixdof_fast_wrist --tune --keep KL,kL",
        ),
    )
    design.set_defaults(handler=_design, outputs=("figure", "dispersion_figure", "tradeoff"))
