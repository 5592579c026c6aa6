"""The paper's figures from run records: time histories and the top-view motion.

:func:`plot_run` draws one panel per quantity (titles in :data:`PANELS`),
overlaying several runs with a legend; :func:`plot_motion` draws the path of
the controlled point, the target path, the base's path and the robot outlines
at the start and the end, seen from above (x–y plane). Both read run records
only: the outlines come from forward kinematics of the recorded ``q`` on the
recorded URDF, nothing is re-simulated. An incomplete run is drawn with an
"INCOMPLETE: <status>" mark in the figure.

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
from matplotlib.figure import Figure

from gjmctl.coop.observer import first_order_filter
from gjmctl.exceptions import GjmctlError, UnknownNameError
from gjmctl.file_io import write_atomically
from gjmctl.record import RunRecord, load_run
from gjmctl.viz.motion3d import plot_motion_3d
from gjmctl.viz.outline import draw_outline
from gjmctl.viz.recorded_models import (
    check_model,
    per_robot,
    recorded_robots,
    require_channels,
    run_label,
)

#: Panel titles of :func:`plot_run`, in drawing order, with their y labels.
#: "joint rates" appears only when some run has velocity servos (``rate_command``
#: not all NaN); "GJM determinant" shows σ_min(J*) instead when J* is not square.
PANELS: dict[str, str] = {
    "desired speed": "|v_d| [m/s]",
    "position error": "e_L [m]",
    "orientation error": "e_A [-]",
    "joint torques": "τ [N·m]",
    "joint rates": "θ̇ [rad/s]",
    "GJM determinant": "det J* [-]",
    "Lyapunov W": "W [J]",
    "linear momentum": "P [kg·m/s]",
    "angular momentum": "L [kg·m²/s]",
    "observer forces": "f̂ʰ force [N]",
    "observer moments": "f̂ʰ moment [N·m]",
}
#: Panels drawn only for runs that have them (velocity servos; observers), by channel.
_OPTIONAL = {"joint rates": "rate_command", "observer forces": "estimated_wrench"}
_OPTIONAL["observer moments"] = "estimated_wrench"
#: Time axis label of every panel.
TIME_LABEL = "time t [s]"
#: File formats :func:`save_figure` writes, by extension.
FIGURE_FORMATS = (".pdf", ".png", ".svg")
AXES = ("x", "y", "z")
_AXIS_STYLES = ("-", "--", ":")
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
_MOTION_CHANNELS = ("q", "frame_position", "target_position", "base_position")


def plot_run(
    runs: RunRecord | str | os.PathLike | Sequence[RunRecord | str | os.PathLike],
    path: str | os.PathLike | None = None,
    labels: Sequence[str] | None = None,
) -> Figure:
    """Time histories of one run, or of several overlaid (Cases 1–3, say).

    Panels (titles of :data:`PANELS`): desired speed |v_d|, position error
    e_L per axis, orientation error e_A per axis, joint torques, joint rates
    (measured θ̇ solid, command dashed; only for velocity servos), the GJM
    determinant per robot, the Lyapunov function W, the total linear and
    angular momentum per axis and, for cooperative runs with disturbance
    observers, each robot's estimate f̂ʰ (forces and moments on the task rows;
    solid) beside the true fʰ it estimates seen through the observer's filter
    (dotted; docs/theory.md#observed-wrench). With one run, colours tell the axes or joints
    apart; with several, colours tell the runs apart and line styles the axes.
    Every line's label is ``"<run label> <component>"``.

    Args:
        runs: A run record, a path, or a sequence of them.
        path: Save the figure here (``.png``, ``.pdf`` or ``.svg``), atomically.
        labels: Legend names of the runs; default their scenario names.

    Returns:
        The figure; its axes carry the panel titles.

    Raises:
        RunRecordError: An input is not a readable run record.
        UnknownNameError: ``path`` has an unsupported extension.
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
    titles = [
        title
        for title in PANELS
        if title not in _OPTIONAL or any(_has(run, _OPTIONAL[title]) for run in records)
    ]
    columns = 2
    rows = -(-len(titles) // columns)
    figure, grid = plt.subplots(
        rows, columns, figsize=(12, 2.6 * rows), sharex=True, squeeze=False, layout="constrained"
    )
    panels = dict(zip(titles, grid.flat, strict=False))
    for extra in list(grid.flat)[len(titles) :]:
        extra.remove()
    several = len(records) > 1
    for index, (run, name) in enumerate(zip(records, names, strict=True)):
        colour = f"C{index}" if several else None
        _draw_histories(panels, run, name, colour)
    for title, axes in panels.items():
        axes.set_title(title)
        axes.set_xlabel(TIME_LABEL)
        if not axes.get_ylabel():
            axes.set_ylabel(PANELS[title])
        axes.grid(True, alpha=0.3)
        if axes.get_lines():
            axes.legend(fontsize="x-small", ncols=3 if several else 1, loc="best")
    incomplete = not all(run.complete for run in records)
    figure.suptitle(", ".join(names) + ("\n" if incomplete else ""))
    _mark_incomplete(figure, records, names)
    if path is not None:
        save_figure(figure, path)
    return figure


def plot_motion(
    run: RunRecord | str | os.PathLike,
    path: str | os.PathLike | None = None,
) -> Figure:
    """The motion of a run: in 3-D for a spatial task, else seen from above.

    A single-robot run of a spatial task is drawn in 3-D
    (:func:`gjmctl.viz.motion3d.plot_motion_3d`: the paths and the robot's
    joint chain and body wireframes at the start and the end). Otherwise the
    top view (x–y): the path of the controlled point (``frame_position``), the target
    path (``target_position``), the base's path (``base_position``) and, for
    the first and last recorded configurations, each robot's outline: the
    x–y convex hull of every visual body (its bounding box placed by forward
    kinematics of the recorded ``q``) and the chain of joint positions.

    Args:
        run: A run record or the path of one.
        path: Save the figure here (``.png``, ``.pdf`` or ``.svg``), atomically.

    Returns:
        The figure (one axes, equal scale).

    Raises:
        RunRecordError: ``run`` is not a readable run record.
        UnknownNameError: ``path`` has an unsupported extension.

    Warns:
        ModelChangedWarning: The URDF file changed since the run was recorded.
    """
    if path is not None:
        _figure_format(path)
    run = _as_runs(run)[0]
    require_channels(run, _MOTION_CHANNELS)
    check_model(run)
    if run.meta.get("task") == "spatial" and "tree_q" not in run.channels:
        figure = plot_motion_3d(run)
        _mark_incomplete(figure, [run], [run_label(run)])
        if path is not None:
            save_figure(figure, path)
        return figure
    figure, axes = plt.subplots(figsize=(7, 7), layout="constrained")
    for name, label, style in (
        ("target_position", "target path", dict(color="tab:green", linestyle="--")),
        ("frame_position", "controlled point path", dict(color="tab:red")),
        ("base_position", "base path", dict(color="tab:gray")),
    ):
        points = per_robot(run[name])
        for i in range(points.shape[1]):
            suffix = f" (robot {i})" if points.shape[1] > 1 else ""
            axes.plot(points[:, i, 0], points[:, i, 1], label=label + suffix, **style)
    radius = run.meta.get("object", {}).get("radius")
    for recorded in recorded_robots(run):
        configurations = recorded.configurations(run)
        for moment, k, colour in (("start", 0, "tab:blue"), ("end", -1, "black")):
            draw_outline(axes, recorded, configurations[k], colour, f"{moment} outline")
    if radius is not None and "object_position" in run.channels:
        for moment, k, colour in (("start", 0, "tab:blue"), ("end", -1, "black")):
            centre = run["object_position"][k, :2]
            axes.add_patch(
                plt.Circle(
                    centre,
                    radius,
                    fill=False,
                    color=colour,
                    linestyle=":",
                    label=f"{moment} object",
                )
            )
    axes.set_aspect("equal", adjustable="datalim")
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.set_title(f"motion seen from above: {run_label(run)}")
    axes.grid(True, alpha=0.3)
    handles, labels = axes.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    axes.legend(unique.values(), unique.keys(), fontsize="small", loc="best")
    _mark_incomplete(figure, [run], [run_label(run)])
    if path is not None:
        save_figure(figure, path)
    return figure


def save_figure(figure: Figure, path: str | os.PathLike) -> Path:
    """Save a figure atomically, in the format its extension names.

    Raises:
        UnknownNameError: The extension is not one of :data:`FIGURE_FORMATS`.
    """
    path = Path(path)
    fmt = _figure_format(path)
    return write_atomically(path, lambda stream: figure.savefig(stream, format=fmt, dpi=150))


def _draw_histories(panels: dict[str, Axes], run: RunRecord, name: str, colour: str | None) -> None:
    time = np.asarray(run["time"], dtype=float)

    def components(title: str, values: np.ndarray, parts: Sequence[str], **style) -> None:
        values = np.asarray(values, dtype=float).reshape(len(time), -1)
        for j, part in enumerate(parts):
            line = dict(style)
            if colour is None:
                line.setdefault("color", f"C{j % 10}")
            else:
                line.setdefault("color", colour)
                line.setdefault("linestyle", _AXIS_STYLES[j % len(_AXIS_STYLES)])
            panels[title].plot(time, values[:, j], label=f"{name} {part}", **line)

    speed = np.linalg.norm(np.asarray(run["target_linear_velocity"], dtype=float), axis=1)
    components("desired speed", speed, ["|v_d|"])
    components("position error", run["position_error"], AXES)
    components("orientation error", run["orientation_error"], AXES)
    joints = [f"θ{j + 1}" for j in range(np.asarray(run["torque_command"]).shape[1])]
    components("joint torques", run["torque_command"], joints)
    if "joint rates" in panels:
        components("joint rates", run["theta_dot"], [f"{j} measured" for j in joints])
        if _has(run, "rate_command"):
            components(
                "joint rates",
                run["rate_command"],
                [f"{j} command" for j in joints],
                linestyle="--",
            )
    determinant = np.asarray(run["gjm_determinant"], dtype=float).reshape(len(time), -1)
    robots = [f"robot {i}" for i in range(determinant.shape[1])]
    if np.all(np.isnan(determinant)) and "gjm_min_singular" in run.channels:
        components("GJM determinant", run["gjm_min_singular"], [f"{r} σ_min" for r in robots])
        panels["GJM determinant"].set_ylabel("σ_min(J*) [-] (J* not square)")
    else:
        components("GJM determinant", determinant, robots)
    components("Lyapunov W", run["lyapunov"], ["W"])
    components("linear momentum", run["momentum_linear"], AXES)
    components("angular momentum", run["momentum_angular"], AXES)
    if "observer forces" in panels and _has(run, "estimated_wrench"):
        _draw_observers(panels, run, name, colour)


def _has(run: RunRecord, channel: str) -> bool:
    """Whether the run has ``channel`` with some value that is not NaN."""
    values = run.channels.get(channel)
    return values is not None and not np.all(np.isnan(np.asarray(values, dtype=float)))


def _draw_observers(panels: dict[str, Axes], run: RunRecord, name: str, colour: str | None) -> None:
    """Each robot's estimate f̂ʰ (thick) and the true fʰ seen through the observer's filter (thin).

    One run: a colour per robot and component. Several: the run's colour, a
    line style per robot.
    """
    task_rows = [0, 1, 5] if run.meta.get("task") == "planar" else list(range(6))
    period, time_constant = run.meta["period"], run.meta["observer_time_constant"]
    time = np.asarray(run["time"], dtype=float)
    estimates = np.asarray(run["estimated_wrench"], dtype=float)
    truth = None  # records made before the true wrench was recorded have none
    if "share_wrench" in run.channels:
        truth = first_order_filter(run["share_wrench"], period, time_constant)
    for h in range(estimates.shape[1]):
        for row in task_rows:
            title = "observer forces" if row < 3 else "observer moments"
            part = f"{'F' if row < 3 else 'M'}{AXES[row % 3]}"
            style = {"color": f"C{(h * 3 + row % 3) % 10}", "linestyle": "-"}
            if colour is not None:
                style = {"color": colour, "linestyle": _AXIS_STYLES[h % len(_AXIS_STYLES)]}
            label = f"{name} robot {h} {part}"
            panels[title].plot(time, estimates[:, h, row], linewidth=2.0, label=label, **style)
            if truth is not None:
                panels[title].plot(time, truth[:, h, row], linewidth=0.8, alpha=0.8, **style)


def _mark_incomplete(figure: Figure, runs: Sequence[RunRecord], names: Sequence[str]) -> None:
    marks = [
        f"INCOMPLETE: {run.meta.get('status', 'no status')}"
        + (f" ({name})" if len(runs) > 1 else "")
        for run, name in zip(runs, names, strict=True)
        if not run.complete
    ]
    if marks:
        figure.text(
            0.01,
            0.99,
            "\n".join(marks),
            color="tab:red",
            fontsize="large",
            fontweight="bold",
            va="top",
            ha="left",
            bbox=dict(facecolor="white", edgecolor="tab:red", alpha=0.9),
            gid="incomplete",
        )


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
