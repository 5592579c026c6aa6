"""The sweep figure: a metric against a swept parameter, read from a sweep table only."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from gjmctl.sweep import SweepError, SweepTable, load_sweep
from gjmctl.viz.plots import save_figure


def plot_sweep(
    table: SweepTable | str | Path,
    x: str,
    y: str,
    output: str | Path | None = None,
) -> Figure:
    """Plot a metric (or column) against a swept parameter, one marker per done point.

    Where several points share an x value (other fields vary too), a line
    joins the medians. The x axis is logarithmic when every x is positive and
    they span more than two decades. Failed points are counted in the title.

    Args:
        table: A sweep table or its directory.
        x: A scalar column, usually a swept field (e.g. ``controller.kL``).
        y: A scalar column, usually a metric (e.g. ``settling_time``).
        output: Save the figure there (atomically; ``.png``, ``.pdf`` or ``.svg``).

    Raises:
        UnknownNameError: ``x`` or ``y`` is not a column.
        SweepError: A column is not numeric, or no point is done.
    """
    table = table if isinstance(table, SweepTable) else load_sweep(table)
    done = [row for row in table.rows if row["status"] == "done"]
    columns = {}
    values_of = {name: table.column(name) for name in (x, y)}  # unknown names first
    for name, values in values_of.items():
        if any(not isinstance(value, (int, float)) for value in values):
            raise SweepError(f"column {name!r} is not a number per point; cannot plot it")
        columns[name] = np.array([row[name] for row in done], dtype=float)
    if not done:
        raise SweepError(f"{table.directory}: no point is done; nothing to plot")
    xs, ys = columns[x], columns[y]
    figure = Figure(figsize=(6.4, 4.4), layout="constrained")  # no pyplot: no backend state
    axes = figure.add_subplot()
    axes.plot(xs, ys, "o", alpha=0.6, label="points")
    unique = np.unique(xs)
    if len(unique) < len(xs):
        medians = [np.nanmedian(ys[xs == value]) for value in unique]
        axes.plot(unique, medians, "-", color="C1", label="median")
        axes.legend()
    if (xs > 0).all() and xs.max() / xs.min() > 100:
        axes.set_xscale("log")
    axes.set_xlabel(x)
    axes.set_ylabel(y + _unit(y))
    failed = len(table.rows) - len(done)
    axes.set_title(
        f"{table.directory.name}: {len(done)} done"
        + (f", {failed} failed (not shown)" if failed else "")
    )
    axes.grid(True, alpha=0.3)
    if output is not None:
        save_figure(figure, output)
    return figure


_UNITS = {
    "final_position_error": "m",
    "settling_time": "s",
    "peak_torque": "N·m",
    "simulated_time": "s",
    "wall_time": "s",
}


def _unit(column: str) -> str:
    return f" [{_UNITS[column]}]" if column in _UNITS else ""
