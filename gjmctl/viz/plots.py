"""The paper's figures from run records: time histories and the top-view motion.

:func:`plot_run` draws one panel per quantity (titles in :data:`PANELS`),
overlaying several runs with a legend; :func:`plot_motion` draws the path of
the controlled point, the target path, the base's path and the robot outlines
at the start and the end (or at given times: snapshots), seen from above (x–y
plane). Both read run records only: the outlines come from forward kinematics
of the recorded ``q`` on the recorded URDF, nothing is re-simulated. An
incomplete run is drawn with an "INCOMPLETE: <status>" mark in the figure.

matplotlib runs on its Agg backend (no display needed). Figures are saved
atomically as PNG, PDF or SVG, chosen by the file's extension.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure

from gjmctl.exceptions import GjmctlError, UnknownNameError
from gjmctl.file_io import write_atomically
from gjmctl.record import RunRecord, load_run
from gjmctl.viz.histories import PANELS, draw_histories, panel_titles
from gjmctl.viz.legends import legend_outside
from gjmctl.viz.motion3d import plot_motion_3d
from gjmctl.viz.outline import draw_outline
from gjmctl.viz.recorded_models import (
    check_model,
    figure_title,
    per_robot,
    recorded_robots,
    require_channels,
    run_label,
)

#: Time axis label of every panel.
TIME_LABEL = "time t [s]"
#: File formats :func:`save_figure` writes, by extension.
FIGURE_FORMATS = (".pdf", ".png", ".svg")
_CHANNELS = (
    "time",
    "target_linear_velocity",
    "position_error",
    "orientation_error",
    "torque_command",
    "theta_dot",
    "gjm_determinant",
    "lyapunov",
    "momentum_linear",
    "momentum_angular",
)
#: Outline colours of the snapshots (none of the paths' red, green, gray).
_SNAPSHOT_COLOURS = ("tab:blue", "tab:orange", "tab:purple", "black", "tab:brown", "tab:cyan")
_MOTION_CHANNELS = ("time", "q", "frame_position", "target_position", "base_position")


def plot_run(
    runs: RunRecord | str | os.PathLike | Sequence[RunRecord | str | os.PathLike],
    path: str | os.PathLike | None = None,
    labels: Sequence[str] | None = None,
    panels: Sequence[str] | None = None,
    log_panels: Sequence[str] = (),
) -> Figure:
    """Time histories of one run, or of several overlaid (Cases 1–3, say).

    Panels (titles of :data:`PANELS`; :mod:`gjmctl.viz.histories` says when
    each is drawn): desired speed |v_d| (a moving target only), position
    error e_L and orientation error e_A (the task's components: for a planar
    run e_L in x, y and e_A about z), joint angles θ, joint torques, joint
    rates (measured θ̇, command dashed, or thin with several runs; velocity
    servos only), the GJM determinant per
    robot (each sign change marked ×: a singular configuration passed), the
    Lyapunov function W (when the controller states it), the total
    linear and angular momentum and, for cooperative runs with disturbance
    observers, each robot's estimate f̂ʰ (forces and moments on the task rows;
    solid) beside the true fʰ it estimates seen through the observer's filter
    (dotted; docs/theory.md#observed-wrench). With one run, colours tell the
    components apart; with several, colours tell the runs apart and line
    styles the components. Every line's label is ``"<run label> <component>"``
    (the component alone for one run, which the title names); each panel's
    legend sits to its right, clear of the curves. The title names the
    scenarios and the controllers (:func:`figure_title`).

    Args:
        runs: A run record, a path, or a sequence of them.
        path: Save the figure here (``.png``, ``.pdf`` or ``.svg``), atomically.
        labels: Legend names of the runs; default their scenario names.
        panels: Only these panels (titles of :data:`PANELS`), in this order; default all
            the runs have.
        log_panels: Panels drawn on a symmetric log scale, linear within 1 % of the
            smallest run's peak there (runs that differ by decades, such as a lost and a
            held object).

    Returns:
        The figure; its axes carry the panel titles.

    Raises:
        RunRecordError: An input is not a readable run record.
        UnknownNameError: ``path`` has an unsupported extension, or a panel of
            ``panels`` or ``log_panels`` is not one the runs have.
        GjmctlError: ``labels`` does not match ``runs``.

    Warns:
        ModelChangedWarning: A run's URDF file changed since it was recorded.
    """
    if path is not None:
        _figure_format(path)
    records = _as_runs(runs)
    names = _labels(records, labels)
    for run in records:
        require_channels(run, _CHANNELS)
        check_model(run)
    titles = panel_titles(records)
    for title in [*(panels or ()), *log_panels]:
        if title not in titles:
            raise UnknownNameError("panel", title, titles)
    titles = list(panels or titles)
    columns = 2
    rows = -(-len(titles) // columns)
    figure, area = _canvas((14.0, 2.6 * rows + 0.6), _incomplete_marks(records, names))
    grid = area.subplots(rows, columns, sharex=True, squeeze=False)
    panels = dict(zip(titles, grid.flat, strict=False))
    for extra in list(grid.flat)[len(titles) :]:
        extra.remove()
    several = len(records) > 1
    for index, (run, name) in enumerate(zip(records, names, strict=True)):
        colour = f"C{index}" if several else None
        draw_histories(panels, run, name if several else "", colour)
    for title, axes in panels.items():
        axes.set_title(title)
        axes.xaxis.set_tick_params(labelbottom=True)
        axes.set_xlabel(TIME_LABEL)
        if not axes.get_ylabel():
            axes.set_ylabel(PANELS[title])
        axes.grid(True, alpha=0.3)
        legend_outside(axes, names if several else ())
        if title in log_panels:
            _symmetric_log(axes, several)
    area.suptitle(figure_title(records, names))
    if path is not None:
        save_figure(figure, path)
    return figure


def plot_motion(
    run: RunRecord | str | os.PathLike,
    path: str | os.PathLike | None = None,
    at: Sequence[float] | None = None,
) -> Figure:
    """The motion of a run: in 3-D for a spatial task, else seen from above.

    A single-robot run of a spatial task is drawn in 3-D
    (:func:`gjmctl.viz.motion3d.plot_motion_3d`: the paths and the robot's
    joint chain and body wireframes at the start and the end). Otherwise the
    top view (x–y): the path of the controlled point (``frame_position``), the target
    path (``target_position``), the base's path (``base_position``) and, for
    the first and last recorded configurations (or those at the times ``at``: the
    snapshots of Figs. 14(a) and 16(a)), each robot's outline: the
    x–y convex hull of every visual body (its bounding box placed by forward
    kinematics of the recorded ``q``) and the chain of joint positions.

    Args:
        run: A run record or the path of one.
        path: Save the figure here (``.png``, ``.pdf`` or ``.svg``), atomically.
        at: Times [s] whose recorded configurations are outlined (each the last
            control instant at or before it), instead of the start and the end;
            top view only.

    Returns:
        The figure (one axes, equal scale).

    Raises:
        RunRecordError: ``run`` is not a readable run record.
        UnknownNameError: ``path`` has an unsupported extension.
        GjmctlError: A time of ``at`` is outside the run, or ``at`` is given for a
            single robot's spatial task (drawn in 3-D).

    Warns:
        ModelChangedWarning: The URDF file changed since the run was recorded.
        MissingMeshWarning: Mesh files of the model are not found (its skeleton is drawn).
    """
    if path is not None:
        _figure_format(path)
    run = _as_runs(run)[0]
    require_channels(run, _MOTION_CHANNELS)
    moments = _moments(run, at)
    check_model(run)
    figure, area = _canvas((7.0, 7.0), _incomplete_marks([run], [run_label(run)]))
    if run.meta.get("task") == "spatial" and "tree_q" not in run.channels:
        if at is not None:
            raise GjmctlError(
                f"{run_label(run)}: at= draws top-view snapshots; a 3-D motion has none"
            )
        plot_motion_3d(run, area)
        figure.axes[0].set_title(f"motion: {figure_title([run], [run_label(run)])}")
        if path is not None:
            save_figure(figure, path)
        return figure
    figure.set_figwidth(9.5)
    axes = area.subplots()
    for name, label, style in (
        ("target_position", "target path", dict(color="tab:green", linestyle="--")),
        ("frame_position", "controlled point path", dict(color="tab:red")),
        ("base_position", "base path", dict(color="tab:gray")),
    ):
        points = per_robot(run[name])
        for i in range(points.shape[1]):
            suffix = f" (robot {i})" if points.shape[1] > 1 else ""
            axes.plot(points[:, i, 0], points[:, i, 1], label=label + suffix, **style)
    drawn = run.meta.get("object", {})
    for recorded in recorded_robots(run):
        configurations = recorded.configurations(run)
        for moment, k, colour in moments:
            draw_outline(axes, recorded, configurations[k], colour, f"{moment} outline")
    if "object_position" in run.channels and ("radius" in drawn or "size" in drawn):
        for moment, k, colour in moments:
            centre, style = run["object_position"][k, :2], dict(fill=False, color=colour)
            if "radius" in drawn:  # a disc or cylinder: its rim
                patch = plt.Circle(centre, drawn["radius"], linestyle=":", **style)
            else:  # a box: its x-y face, turned as the object
                corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * drawn["size"][:2] / 2
                turned = corners @ run["object_rotation"][k][:2, :2].T + centre
                patch = plt.Polygon(turned, linestyle=":", **style)
            axes.add_patch(patch).set_label(f"{moment} object")
    axes.set_aspect("equal", adjustable="datalim")
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.set_title(f"motion seen from above: {figure_title([run], [run_label(run)])}")
    axes.grid(True, alpha=0.3)
    handles, labels = axes.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    axes.legend(
        unique.values(),
        unique.keys(),
        fontsize="small",
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        borderaxespad=0.0,
    )
    if path is not None:
        save_figure(figure, path)
    return figure


def _moments(run: RunRecord, at: Sequence[float] | None) -> list[tuple[str, int, str]]:
    """(legend name, recorded step, colour) of each outlined configuration."""
    if at is None:
        return [("start", 0, "tab:blue"), ("end", -1, "black")]
    times = np.asarray(run["time"], dtype=float)
    moments = []
    for index, moment in enumerate(at):
        if not times[0] <= float(moment) <= times[-1]:
            where = str(run.path) if run.path is not None else run_label(run)
            raise GjmctlError(
                f"{where}: snapshot time {moment} s is outside the run "
                f"({times[0]:g} to {times[-1]:g} s)"
            )
        k = int(np.searchsorted(times, float(moment) + 1e-9 * max(1.0, times[-1]), "right")) - 1
        moments.append(
            (f"t = {times[k]:g} s", k, _SNAPSHOT_COLOURS[index % len(_SNAPSHOT_COLOURS)])
        )
    return moments


def _symmetric_log(axes: Axes, several: bool) -> None:
    """A symmetric log y scale, linear within 1 % of the smallest run's (or line's) peak."""
    peaks: dict[str, float] = {}
    for line in axes.get_lines():
        values = np.abs(np.asarray(line.get_ydata(), dtype=float))
        key = str(line.get_color()) if several else str(id(line))
        peaks[key] = max(peaks.get(key, 0.0), float(np.nanmax(values, initial=0.0)))
    positive = [peak for peak in peaks.values() if peak > 0.0]
    axes.set_yscale("symlog", linthresh=0.01 * min(positive) if positive else 1.0)


def save_figure(figure: Figure, path: str | os.PathLike) -> Path:
    """Save a figure atomically, in the format its extension names.

    Raises:
        UnknownNameError: The extension is not one of :data:`FIGURE_FORMATS`.
    """
    path = Path(path)
    fmt = _figure_format(path)
    return write_atomically(path, lambda stream: figure.savefig(stream, format=fmt, dpi=150))


def _incomplete_marks(runs: Sequence[RunRecord], names: Sequence[str]) -> list[str]:
    """One "INCOMPLETE: <status>" line per incomplete run (named when there are several)."""
    return [
        f"INCOMPLETE: {run.meta.get('status', 'no status')}"
        + (f" ({name})" if len(runs) > 1 else "")
        for run, name in zip(runs, names, strict=True)
        if not run.complete
    ]


def _canvas(size: tuple[float, float], marks: Sequence[str]) -> tuple[Figure, Figure | SubFigure]:
    """A figure (constrained layout) and the area to draw in: below the INCOMPLETE banner, if any.

    With ``marks`` the figure's top band (:func:`_banner_height`) holds them in
    a red box (the figure's text of gid ``"incomplete"``) and the area is the
    subfigure below it, so the title and the panels stay clear of the banner.
    """
    figure = plt.figure(figsize=size, layout="constrained")
    if not marks:
        return figure, figure
    band = _banner_height(len(marks))
    _, area = figure.subfigures(2, 1, height_ratios=[band, size[1] - band])
    figure.text(
        0.01,
        1.0 - 4.0 / 72.0 / size[1],
        "\n".join(marks),
        color="tab:red",
        fontsize="large",
        fontweight="bold",
        va="top",
        ha="left",
        bbox=dict(facecolor="white", edgecolor="tab:red", alpha=0.9),
        gid="incomplete",
    )
    return figure, area


def _banner_height(lines: int) -> float:
    """Height [in] the INCOMPLETE banner takes: its lines of large text, its box and a gap."""
    size = matplotlib.rcParams["font.size"] * 1.2  # "large"
    return (lines * 1.25 * size + 14.0) / 72.0


def _figure_format(path: str | os.PathLike) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in FIGURE_FORMATS:
        raise UnknownNameError("figure format", suffix or "(none)", FIGURE_FORMATS, where=str(path))
    return suffix[1:]


def _as_runs(
    runs: RunRecord | str | os.PathLike | Sequence[RunRecord | str | os.PathLike],
) -> list[RunRecord]:
    if isinstance(runs, (RunRecord, str, os.PathLike)):
        runs = [runs]
    records = [run if isinstance(run, RunRecord) else load_run(run) for run in runs]
    if not records:
        raise GjmctlError("no run records to plot")
    return records


def _labels(records: Sequence[RunRecord], labels: Sequence[str] | None) -> list[str]:
    if labels is None:
        return [run_label(run) for run in records]
    if len(labels) != len(records):
        raise GjmctlError(f"{len(labels)} labels for {len(records)} runs; give one per run")
    return [str(label) for label in labels]
