"""The design figure: μ, the sampled loop's radius, det J* and σ_min along a motion (§design).

Read from a :class:`~gjmctl.design.ScenarioDesign` only (it never re-simulates):
μ(k) at the scenario's period with the limit μ = 2 and the design's 2m, the
spectral radius ρ of the sampled linearization (§sampled-linearization) with
its limit 1, and the singularity measures det J*, σ_min (§singularity-measures).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from gjmctl.design.bounds import MARGIN_LIMIT
from gjmctl.design.suggest import ScenarioDesign
from gjmctl.viz.plots import save_figure


def plot_design(result: ScenarioDesign, output: str | Path | None = None) -> Figure:
    """Draw the design of a scenario along its motion.

    Args:
        result: The design (:func:`gjmctl.design.design_scenario`).
        output: Save the figure there (atomically; ``.png``, ``.pdf`` or ``.svg``).

    Returns:
        The figure: μ, ρ, det J* and σ_min against time, the limits marked.
    """
    profile, design = result.profile, result.design
    time = profile.time
    figure = Figure(figsize=(8.0, 8.0), layout="constrained")
    margin_axes, radius_axes, determinant_axes, singular_axes = figure.subplots(4, 1, sharex=True)
    margin_axes.plot(
        time, profile.damping_margin, color="C0", label=f"μ at T = {design.period:g} s"
    )
    margin_axes.axhline(MARGIN_LIMIT, color="C3", label="limit μ = 2")
    margin_axes.axhline(
        MARGIN_LIMIT * design.margin,
        color="C3",
        linestyle="--",
        label=f"design μ = {MARGIN_LIMIT * design.margin:g} (margin {design.margin:g})",
    )
    margin_axes.set_ylabel("μ [-]")
    margin_axes.set_ylim(bottom=0.0)
    delay = f", delay {design.delay:g} T" if design.delay else ""
    radius_axes.axhline(1.0, color="C3", linestyle=":", label="limit ρ = 1")
    radius_axes.plot(
        time, design.radius, color="C1", zorder=3, label=f"ρ (ZOH linearization{delay})"
    )
    radius_axes.set_ylabel("ρ [-]")
    determinant_axes.plot(time, profile.determinant, color="C2")
    determinant_axes.axhline(0.0, color="0.5", linewidth=0.8)
    determinant_axes.set_ylabel("det J* [-]")
    singular_axes.plot(time, profile.min_singular, color="C4")
    singular_axes.set_ylabel("σ_min(J*) [-]")
    singular_axes.set_ylim(bottom=0.0)
    singular_axes.set_xlabel("time along the motion [s]")
    for axes in (margin_axes, radius_axes):
        axes.legend(loc="best", fontsize="small")
    for axes in (margin_axes, radius_axes, determinant_axes, singular_axes):
        axes.grid(True, alpha=0.3)
    suggested = design.suggested
    scaled = (
        "" if result.motion.scale == 1.0 else f", motion of a run at s = {result.motion.scale:.3g}"
    )
    figure.suptitle(
        f"{result.scenario.name}: largest T {design.largest.period:.4g} s, "
        f"largest s {design.largest.scale:.3g} ({design.bound}{scaled})\n"
        f"suggested T {suggested.period:.4g} s or s {suggested.scale:.3g}",
        fontsize="medium",
    )
    if not np.isfinite(profile.determinant).any():
        determinant_axes.text(
            0.5, 0.5, "J* is not square", transform=determinant_axes.transAxes, ha="center"
        )
    if output is not None:
        save_figure(figure, output)
    return figure
