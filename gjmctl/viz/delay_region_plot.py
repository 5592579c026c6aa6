"""The delay-region figure: stable and diverged runs over T and d, the predicted boundary on it.

Read from a :class:`~gjmctl.design.delay_region.DelayRegion` only (it never
re-simulates): each simulated run a marker at (T, d) — stable, or diverged by
a growing joint-rate oscillation (§delay-region) —, the boundary predicted by
the delayed sampled linearization (§sampled-linearization), that of the
damping loop alone, and the boundary bisected in simulation.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from gjmctl.design.delay_region import DelayRegion
from gjmctl.viz.plots import save_figure


def plot_delay_region(region: DelayRegion, output: str | Path | None = None) -> Figure:
    """Draw the stable region of a scenario's gains over T and the delay d.

    Args:
        region: The region (:func:`gjmctl.design.delay_region.delay_region`).
        output: Save the figure there (atomically; ``.png``, ``.pdf`` or ``.svg``).

    Returns:
        The figure: T [s] (log scale) across, d [periods] up.
    """
    figure = Figure(figsize=(8.0, 6.0), layout="constrained")
    axes = figure.subplots()
    stable = [run for run in region.runs if run.stable]
    diverged = [run for run in region.runs if not run.stable]
    axes.scatter(
        [run.period for run in stable],
        [run.delay for run in stable],
        marker="o",
        color="C2",
        s=18,
        label="run: stable",
    )
    axes.scatter(
        [run.period for run in diverged],
        [run.delay for run in diverged],
        marker="x",
        color="C3",
        s=22,
        label="run: growing oscillation",
    )
    axes.plot(
        region.predicted,
        region.delays,
        color="k",
        label="predicted: delayed sampled linearization (ρ = 1)",
    )
    axes.plot(
        region.damping_loop,
        region.delays,
        color="C0",
        linestyle="--",
        label=r"damping loop alone: $z^{m+2} - z^{m+1} + \mu((1-f)z + f) = 0$, $d = m + f$",
    )
    bisected = np.isfinite(region.simulated)
    axes.scatter(
        region.simulated[bisected],
        region.delays[bisected],
        marker="D",
        facecolor="none",
        edgecolor="k",
        s=40,
        label="simulated boundary (bisection)",
    )
    axes.set_xscale("log")
    axes.set_xlabel("control period T [s]")
    axes.set_ylabel("computation delay d [periods T]")
    axes.set_title(
        f"{region.scenario}: stable region of its gains "
        f"(μ = {region.peak_damping_margin:.3g} at T = {region.period:g} s)"
    )
    figure.legend(loc="outside lower center", ncols=2, fontsize="small")
    axes.grid(True, which="both", alpha=0.3)
    if output is not None:
        save_figure(figure, output)
    return figure
