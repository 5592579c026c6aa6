"""The trade-off figure: settling time against T, tuned gains beside the uniform scaling.

Read from a :class:`~gjmctl.design.tradeoff.TradeOff` only (it never re-simulates): at
each period of the grid the tuned gains' settling time and the uniform scaling's, on
logarithmic axes; a run that does not settle within the run's length is drawn as an
open marker on the line "not settled in D s" above the rest. Each tuned point is tagged
with what binds it — μ (the damping margin), ρ (the radius's margin), τ (a torque
limit), ζ (the damping ratio asked). The scenario's own T and the period chosen are marked.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FormatStrFormatter, NullFormatter

from gjmctl.design.tradeoff import TradeOff, chosen_period
from gjmctl.design.tuned import TunedSuggestion, binding
from gjmctl.viz.plots import save_figure


def plot_tradeoff(
    result: TradeOff,
    written: int | None = None,
    settle: float | None = None,
    output: str | Path | None = None,
) -> Figure:
    """Draw settling time against T for the tuned gains and the uniform scaling.

    Args:
        result: The trade-off (:func:`gjmctl.design.tradeoff.tradeoff`).
        written: The index of the period written (default the one
            :func:`~gjmctl.design.tradeoff.chosen_period` chooses).
        settle: The settling time asked [s], drawn as a line (and used to choose the period).
        output: Save the figure there (atomically; ``.png``, ``.pdf`` or ``.svg``).

    Returns:
        The figure.
    """
    figure = Figure(figsize=(7.5, 4.8), layout="constrained")
    axes = figure.subplots()
    periods = result.periods * 1e3
    settled = np.concatenate((result.tuned, result.uniform))
    finite = settled[np.isfinite(settled)]
    ceiling = 2.0 * (finite.max() if finite.size else result.duration)
    ceiling = max(ceiling, 1.2 * result.duration) if not np.isfinite(settled).all() else ceiling
    for times, label, color, marker in (
        (result.tuned, "tuned gains (each block chosen)", "C0", "o"),
        (result.uniform, "uniform scaling (gains ×κ)", "C1", "s"),
    ):
        shown = np.where(np.isfinite(times), times, np.nan)
        axes.plot(periods, shown, color=color, marker=marker, label=label)
        missing = ~np.isfinite(times)
        if missing.any():
            axes.plot(
                periods[missing],
                np.full(missing.sum(), ceiling),
                linestyle="none",
                marker=marker,
                markerfacecolor="none",
                color=color,
            )
    if not np.isfinite(settled).all():
        axes.axhline(ceiling, color="0.6", linewidth=0.8, linestyle=":")
        axes.text(
            periods[0],
            ceiling,
            f" not settled in {result.duration:g} s",
            va="bottom",
            fontsize="small",
            color="0.4",
        )
    axes.axvline(
        result.period * 1e3,
        color="0.5",
        linestyle="--",
        linewidth=0.8,
        label=f"scenario's T = {result.period * 1e3:g} ms",
    )
    for period, time, design in zip(periods, result.tuned, result.designs, strict=True):
        tag = _tag(design)
        if tag:
            axes.annotate(
                tag,
                (period, time if math.isfinite(time) else ceiling),
                xytext=(6, 4),
                textcoords="offset points",
                fontsize="small",
                color="C0",
            )
    chosen = chosen_period(result, settle) if written is None else written
    axes.plot(
        periods[chosen],
        result.tuned[chosen] if math.isfinite(result.tuned[chosen]) else ceiling,
        marker="*",
        markersize=16,
        color="C2",
        linestyle="none",
        label=f"T written: {periods[chosen]:g} ms",
    )
    if settle is not None:
        axes.axhline(settle, color="C3", linestyle="--", label=f"settling time asked {settle:g} s")
    axes.set_xscale("log")
    axes.set_yscale("log")
    axes.set_xticks(periods, [f"{value:g}" for value in periods])
    axes.xaxis.set_minor_formatter(NullFormatter())
    axes.yaxis.set_major_formatter(FormatStrFormatter("%g"))
    axes.yaxis.set_minor_formatter(FormatStrFormatter("%g"))
    axes.set_xlabel("control period T [ms]")
    axes.set_ylabel("settling time [s] (both errors within 1 % of their largest)")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(loc="best", fontsize="small")
    axes.set_title(f"{result.scenario}: settling time against T", fontsize="medium")
    if output is not None:
        save_figure(figure, output)
    return figure


def _tag(design: TunedSuggestion) -> str:
    """What binds the tuned gains at one period, in symbols: μ, ρ, τ (a torque limit), ζ."""
    binds = binding(
        design.tuned, design.limits_kept, design.joints, design.limit_kinds, None, design.choice
    )
    symbols = {"damping margin": "μ", "spectral radius": "ρ", "damping ratio": "ζ"}
    tags = [next((v for k, v in symbols.items() if b.startswith(k)), "τ") for b in binds]
    return " ".join(dict.fromkeys(t for t, b in zip(tags, binds, strict=True) if "none" not in b))
