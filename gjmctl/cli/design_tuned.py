"""``gjmctl design --tune``: each gain block chosen for settling (§tuned-design).

A layer over :func:`~gjmctl.design.tuned.tuned_suggestion` and, with ``--tradeoff FIG``
or ``--choose-period``, :func:`~gjmctl.design.tradeoff.tradeoff`. The flags
(:func:`~gjmctl.cli.design_flags.add_tuning_arguments`) are ``--tune`` and the user's
constraints — ``--keep`` gain blocks, ``--settle`` a settling time, ``--damping-ratio``
— each of which asks for the tuned design too; T is the scenario's (or
``--set simulation.period=...``) unless ``--choose-period``. The outputs are checked
before any run; the long work shows a tqdm bar on stderr (none with ``-q``); the lines
(:func:`tuned_lines`) say the gains, what the frozen loops show, the settling times
beside the uniform scaling's and the scenario's gains', which is written and what binds.
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from gjmctl.cli.common import keep, watch
from gjmctl.cli.design_output import design_lines, newton_metres, progress_bar
from gjmctl.cli.settings import load_with_settings

if TYPE_CHECKING:
    from gjmctl.cli.design_output import Progress
    from gjmctl.design.tradeoff import TradeOff
    from gjmctl.design.trials import Trial
    from gjmctl.design.tuned import TunedSuggestion
    from gjmctl.sim.spec import Scenario


def run_tuned_design(arguments: argparse.Namespace) -> None:
    """Design with tuned gains, write the suggestion (and the figures), print the result.

    Raises:
        GjmctlError: A flag it does not combine with, a bad block name, scenario, flag
            (:func:`~gjmctl.cli.design_flags.check_run_flags`) or output (checked before
            the runs), or kept gains that alone break the margin or a limit.
        DivergenceError: Every run of the scenario diverged, even scaled down.
    """
    from gjmctl.cli.design_flags import check_run_flags
    from gjmctl.design.bounds import DEFAULT_MARGIN
    from gjmctl.design.gain_blocks import check_keep
    from gjmctl.design.suggest import design_scenario, write_scenario
    from gjmctl.exceptions import ScenarioError
    from gjmctl.file_io import check_output, plain_file_name

    others = (
        ("--change period", arguments.change != "gains"),
        ("--dispersion", arguments.dispersion is not None),
        ("--delay-region", arguments.delay_region),
    )
    for flag, given in others:
        if given:
            raise ScenarioError(f"--tune chooses the gains at T; it does not combine with {flag}")
    kept = check_keep(arguments.keep.split(","))
    scenario = load_with_settings(arguments.scenario, arguments.set, "design")
    check_run_flags(scenario, arguments.delay, arguments.duration)
    margin = DEFAULT_MARGIN if arguments.margin is None else arguments.margin
    output = arguments.output or plain_file_name(f"{scenario.name}_designed", ".toml")
    check_output(output, "suggested scenario", "designed.toml")
    watch(output)
    for figure in (arguments.figure, arguments.tradeoff):
        if figure is not None:
            check_output(figure, "figure", "figure.png")
    result = design_scenario(scenario, margin, arguments.delay, arguments.duration)
    for line in design_lines(result):
        print(line)
    trade, lines = None, []
    with progress_bar(arguments.quiet, f"{scenario.name}: tuned design", "step") as bar:
        if arguments.choose_period or arguments.tradeoff:
            trade, index = _over_periods(arguments, scenario, margin, kept, bar)
            suggestion = trade.designs[index]
            lines = tradeoff_lines(trade, index, arguments.choose_period, arguments.settle)
        else:
            from gjmctl.design.tuned import tuned_suggestion

            suggestion = tuned_suggestion(
                result, kept, arguments.settle, arguments.damping_ratio, progress=bar
            )
    if trade is not None:
        from gjmctl.design.tuned import settled_within

        suggestion = settled_within(suggestion, arguments.settle)
    written = keep(output, "the scenario", write_scenario, suggestion.scenario)
    for line in [*lines, *tuned_lines(suggestion, str(written))]:
        print(line)
    if arguments.figure is not None:
        from gjmctl.viz.design_plot import plot_design

        figure = keep(arguments.figure, "the figure", plot_design, result)
        print(f"  figure {figure}")
    if trade is not None and arguments.tradeoff is not None:
        from gjmctl.viz.tradeoff_plot import plot_tradeoff

        figure = keep(
            arguments.tradeoff, "the figure", plot_tradeoff, trade, index, arguments.settle
        )
        print(f"  trade-off figure {figure}")


def _over_periods(
    arguments: argparse.Namespace,
    scenario: Scenario,
    margin: float,
    kept: tuple[str, ...],
    bar: Progress | None,
) -> tuple[TradeOff, int]:
    """The trade-off over T, and the index of the period written: chosen, or the scenario's."""
    from gjmctl.design.tradeoff import chosen_period, tradeoff

    trade = tradeoff(
        scenario,
        margin=margin,
        delay=arguments.delay,
        duration=arguments.duration,
        keep=kept,
        damping_ratio=arguments.damping_ratio,
        progress=bar,
    )
    if arguments.choose_period:
        return trade, chosen_period(trade, arguments.settle)
    return trade, int(abs(trade.periods / trade.period - 1.0).argmin())


def tradeoff_lines(trade: TradeOff, index: int, chosen: bool, settle: float | None) -> list[str]:
    """The settling times over the periods of the trade-off, the one written marked."""
    from gjmctl.design.tradeoff import NEAR_FASTEST

    rule = (
        f"chosen: the largest T that settles within {settle:g} s"
        if settle is not None
        else f"chosen: the largest T within {NEAR_FASTEST * 100:g} % of the fastest"
    )
    lines = ["  settling time against T (" + (rule if chosen else "T kept: the scenario's") + "):"]
    for row, (period, design) in enumerate(zip(trade.periods, trade.designs, strict=True)):
        mark = "  <- written" if row == index else ""
        lines.append(
            f"    T = {period:.4g} s: tuned {_settling(design.tuned)}, uniform scaling "
            f"{_settling(design.uniform)}{mark}"
        )
    return lines


def tuned_lines(suggestion: TunedSuggestion, output: str) -> list[str]:
    """The lines ``gjmctl design --tune`` prints on the suggestion and the file written."""
    from gjmctl.design.verify import drift_grew

    run, choice, period = suggestion.run, suggestion.choice, suggestion.period
    nominal_drift = suggestion.nominal_drift
    gains = ", ".join(
        f"{key.split('.')[1]} {_gain(value)}"
        for key, value in suggestion.blocks.overrides(suggestion.factors).items()
    )
    lines = [
        f"  tuned gains at T = {period:g} s: {gains}",
        f"  frozen loops ({choice.configurations} configurations): slowest decay "
        f"{choice.decay_rate:.3g} /s, peak mu {choice.damping_margin:.3f}, smallest damping "
        f"ratio {choice.damping_ratio:.3g}",
        f"  settling (both errors within 1 % of their largest): tuned "
        f"{_settling(suggestion.tuned)}; uniform scaling (gains ×{suggestion.uniform_scale:.4g}) "
        f"{_settling(suggestion.uniform)}"
        + ("" if suggestion.own is None else f"; the scenario's gains {_settling(suggestion.own)}"),
        f"  written: the {suggestion.written}"
        + (" (it settles first)" if suggestion.written != "tuned gains" else ""),
        f"  bound by: {'; '.join(suggestion.binds)}",
    ]
    if suggestion.blocks.keep:
        lines.append(f"  kept as the scenario's: {', '.join(sorted(suggestion.blocks.keep))}")
    settle = suggestion.settle
    if settle is not None and not run.settling_time <= settle:
        lines.append(
            f"  warning: the settling time asked ({settle:g} s) is not reached: the fastest "
            f"design settles {_settling(run)}"
        )
    if not run.complete:
        lines.append(f"  warning: the designed run did not run through: {run.status}")
    if run.joint_limits:
        lines.append(
            f"  warning: the designed run leaves the URDF limits of {', '.join(run.joint_limits)}"
            " (as the uniform scaling's does)"
        )
    joint = int((run.peak_torque / suggestion.limits).argmax())
    lines.append(
        f"  designed run: {run.status}, settles {_settling(run)}, peak |tau| "
        f"{run.peak_torque[joint]:.4g} N·m of {suggestion.joints[joint]} (limit "
        f"{newton_metres(suggestion.limits[joint])}), peak mu {run.peak_damping_margin:.3f}, "
        f"momentum drift {run.momentum_drift:.2g} (the scenario's run: {nominal_drift:.2g})"
    )
    if run.complete and drift_grew(run.momentum_drift, nominal_drift):
        lines.append(
            f"  warning: the designed run's momentum drift is "
            f"{run.momentum_drift / nominal_drift:.3g} times the scenario's run's: its plant "
            "step is too coarse for the motion; lower [simulation] max_step"
        )
    lines.append(f"  scenario ({suggestion.written} at T = {period:g} s) {output}")
    return lines


def _settling(run: Trial) -> str:
    """``in 3.15 s``, or how far it got: ``not within 20 s (errors at the end 12.7 %, 0.2 %)``."""
    if math.isfinite(run.settling_time):
        return f"in {run.settling_time:.3g} s"
    if not run.complete:
        return f"diverges at t = {run.time[-1]:.3g} s"
    position, orientation = run.final_errors
    ends = f"{100.0 * position:.3g} %, {100.0 * orientation:.3g} %"
    return f"not within {run.time[-1]:g} s (errors at the end {ends})"


def _gain(value: float | list) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_gain(item) for item in value) + "]"
    return f"{value:.4g}"
