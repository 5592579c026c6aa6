"""A design for a dispersion, drawn: μ of every sampled model along the motion (§dispersed-design).

Read from a :class:`~gjmctl.design.dispersed.DispersedDesign` only (it never
re-simulates): μ(k) at the scenario's period of the nominal model and of each
sampled plant model along the nominal motion, the worst sample named, with the
limit μ = 2; and each sample's largest stable period against the nominal one
and the largest for all.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from gjmctl.design.bounds import MARGIN_LIMIT
from gjmctl.design.dispersed import DispersedDesign
from gjmctl.viz.plots import save_figure


def plot_dispersed_design(result: DispersedDesign, output: str | Path | None = None) -> Figure:
    """Draw μ of the nominal and every sampled model, and their largest periods.

    Args:
        result: The design (:func:`gjmctl.design.dispersed.design_dispersed`).
        output: Save the figure there (atomically; ``.png``, ``.pdf`` or ``.svg``).

    Returns:
        The figure: μ against time (one line a sample, the worst and the
        nominal model drawn over them), and the largest T of each sample.
    """
    nominal, worst = result.nominal, result.worst
    design = nominal.design
    figure = Figure(figsize=(8.0, 6.5), layout="constrained")
    margin_axes, period_axes = figure.subplots(2, 1, height_ratios=(3, 2))
    for model in result.samples:
        if model is not worst:
            margin_axes.plot(model.profile.time, model.profile.damping_margin, color="0.7", lw=0.8)
    margin_axes.plot([], [], color="0.7", lw=0.8, label=f"{len(result.samples)} sampled models")
    margin_axes.plot(
        worst.profile.time,
        worst.profile.damping_margin,
        color="C3",
        label=f"worst: seed {worst.seed}",
    )
    margin_axes.plot(
        nominal.profile.time, nominal.profile.damping_margin, color="C0", label="nominal model"
    )
    margin_axes.axhline(MARGIN_LIMIT, color="k", linestyle="--", label="limit μ = 2")
    margin_axes.set_ylim(bottom=0.0)
    margin_axes.set_xlabel("time along the nominal motion [s]")
    margin_axes.set_ylabel(f"μ at T = {design.period:g} s [-]")
    margin_axes.legend(loc="best", fontsize="small")
    seeds = [model.seed for model in result.samples]
    periods = [1e3 * model.design.largest.period for model in result.samples]
    period_axes.plot(seeds, periods, "o", color="0.4", label="each sample's largest T")
    period_axes.plot([worst.seed], [1e3 * worst.design.largest.period], "o", color="C3")
    period_axes.axhline(1e3 * design.largest.period, color="C0", label="nominal model")
    period_axes.axhline(
        1e3 * result.largest.period, color="C3", linestyle="--", label="largest T for all"
    )
    period_axes.axhline(1e3 * design.period, color="k", linestyle=":", label="the scenario's T")
    period_axes.set_xlabel("seed")
    period_axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    period_axes.set_ylabel("largest stable T [ms]")
    period_axes.legend(loc="best", fontsize="small")
    for axes in (margin_axes, period_axes):
        axes.grid(True, alpha=0.3)
    verdict = "keep" if result.keeps_margin else "do not keep"
    figure.suptitle(
        f"{nominal.scenario.name}: T = {design.period:g} s and its gains {verdict} μ < 2 for all "
        f"{len(result.samples)} sampled models\nworst: seed {worst.seed}; largest T for all "
        f"{result.largest.period:.4g} s (nominal {design.largest.period:.4g} s)",
        fontsize="medium",
    )
    if output is not None:
        save_figure(figure, output)
    return figure
