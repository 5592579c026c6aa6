"""The panels of :func:`gjmctl.viz.plots.plot_run`: which ones a run needs, and their lines.

A panel is drawn only when some run has something to show in it: the desired
speed when the target moves, the joint rates for velocity servos, the
Lyapunov function W when the controller states one, the observer estimates
for cooperative runs with observers. A planar run (``meta["task"] ==
"planar"``: task rows v_x, v_y, ω_z) draws only the components of its task
(x, y of the position error and the linear momentum; z of the orientation
error and the angular momentum), a spatial one all three; the joint angles
come from the configuration ``q`` (:func:`joint_angles`). Everything is read
from the record; nothing is recomputed but norms and the observer's filter.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes

from gjmctl.coop.observer import first_order_filter
from gjmctl.record import RunRecord

#: Panel titles, in drawing order, with their y labels (module doc: when each is drawn).
#: "GJM determinant" shows σ_min(J*) instead when J* is not square.
PANELS: dict[str, str] = {
    "desired speed": "|v_d| [m/s]",
    "position error": "e_L [m]",
    "orientation error": "e_A [-]",
    "joint angles": "θ [rad]",
    "joint torques": "τ [N·m]",
    "joint rates": "θ̇ [rad/s]",
    "GJM determinant": "det J* [-]",
    "Lyapunov W": "W [J]",
    "linear momentum": "P [kg·m/s]",
    "angular momentum": "L [kg·m²/s]",
    "observer forces": "f̂ʰ force [N]",
    "observer moments": "f̂ʰ moment [N·m]",
}
AXES = ("x", "y", "z")
#: Line styles telling the components apart when colours tell the runs apart.
AXIS_STYLES = ("-", "--", ":", "-.")
#: The components of a task: linear (x, y, z) and angular ones, by task name.
TASK_COMPONENTS = {"spatial": ((0, 1, 2), (0, 1, 2)), "planar": ((0, 1), (2,))}


def panel_titles(runs: Sequence[RunRecord]) -> list[str]:
    """The panels ``runs`` need, in :data:`PANELS` order (module doc)."""
    wanted = {
        "desired speed": any(target_moves(run) for run in runs),
        "joint rates": any(has_values(run, "rate_command") for run in runs),
        "Lyapunov W": any(has_values(run, "lyapunov") for run in runs),
        "joint angles": any("q" in run.channels for run in runs),
        "observer forces": any(has_values(run, "estimated_wrench") for run in runs),
    }
    wanted["observer moments"] = wanted["observer forces"]
    return [title for title in PANELS if wanted.get(title, True)]


def task_components(run: RunRecord) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The linear and angular components (indices into x, y, z) of the run's task."""
    return TASK_COMPONENTS.get(str(run.meta.get("task")), TASK_COMPONENTS["spatial"])


def joint_angles(run: RunRecord) -> np.ndarray:
    """Joint angles θ(k) [rad], shape (steps, n): ``record["theta"]`` (robot by robot)."""
    return np.asarray(run["theta"], dtype=float)


def target_moves(run: RunRecord) -> bool:
    """Whether the target's recorded linear or angular velocity is anywhere non-zero."""
    for name in ("target_linear_velocity", "target_angular_velocity"):
        values = np.asarray(run.channels.get(name, np.zeros(0)), dtype=float)
        if np.any(np.nan_to_num(values) != 0.0):
            return True
    return False


def has_values(run: RunRecord, channel: str) -> bool:
    """Whether the run has ``channel`` with some value that is not NaN."""
    values = run.channels.get(channel)
    return values is not None and not np.all(np.isnan(np.asarray(values, dtype=float)))


def draw_histories(panels: dict[str, Axes], run: RunRecord, name: str, colour: str | None) -> None:
    """Draw one run into the panels it has; ``colour`` the run's (several runs), else per line.

    Every line's label is ``"<name> <component>"``, or the component alone for an empty name.
    """
    time = np.asarray(run["time"], dtype=float)

    def components(title: str, values: np.ndarray, parts: Sequence[str], **style) -> None:
        if title not in panels:
            return
        values = np.asarray(values, dtype=float).reshape(len(time), -1)
        for j, part in enumerate(parts):
            line = dict(style)
            if colour is None:
                line.setdefault("color", f"C{j % 10}")
            else:
                line.setdefault("color", colour)
                line.setdefault("linestyle", AXIS_STYLES[j % len(AXIS_STYLES)])
            panels[title].plot(time, values[:, j], label=f"{name} {part}".strip(), **line)

    def axes_of(title: str, channel: str, picked: tuple[int, ...]) -> None:
        values = np.asarray(run[channel], dtype=float)[:, list(picked)]
        components(title, values, [AXES[i] for i in picked])

    linear, angular = task_components(run)
    if target_moves(run):
        speed = np.linalg.norm(np.asarray(run["target_linear_velocity"], dtype=float), axis=1)
        components("desired speed", speed, ["|v_d|"])
    axes_of("position error", "position_error", linear)
    axes_of("orientation error", "orientation_error", angular)
    joints = [f"θ{j + 1}" for j in range(np.asarray(run["torque_command"]).shape[1])]
    if "q" in run.channels:
        theta = joint_angles(run)
        components("joint angles", theta, [f"θ{j + 1}" for j in range(theta.shape[1])])
    components("joint torques", run["torque_command"], joints)
    if has_values(run, "rate_command"):
        components("joint rates", run["theta_dot"], [f"{j} measured" for j in joints])
        # The command dashed; with several runs (styles tell joints apart) thin instead.
        command = {"linewidth": 0.8} if colour is not None else {"linestyle": "--"}
        components("joint rates", run["rate_command"], [f"{j} command" for j in joints], **command)
    determinant = np.asarray(run["gjm_determinant"], dtype=float).reshape(len(time), -1)
    robots = [f"robot {i}" for i in range(determinant.shape[1])]
    if np.all(np.isnan(determinant)) and "gjm_min_singular" in run.channels:
        components("GJM determinant", run["gjm_min_singular"], [f"{r} σ_min" for r in robots])
        panels["GJM determinant"].set_ylabel("σ_min(J*) [-] (J* not square)")
    else:
        components("GJM determinant", determinant, robots)
        _mark_sign_changes(panels, time, determinant, colour)
    if has_values(run, "lyapunov"):
        components("Lyapunov W", run["lyapunov"], ["W"])
    axes_of("linear momentum", "momentum_linear", linear)
    axes_of("angular momentum", "momentum_angular", angular)
    if "observer forces" in panels and has_values(run, "estimated_wrench"):
        _draw_observers(panels, run, name, colour)


def sign_changes(time: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The times [s] at which ``values`` changes sign, linearly interpolated between samples."""
    values = np.asarray(values, dtype=float)
    index = np.nonzero(np.sign(values[1:]) * np.sign(values[:-1]) < 0)[0]
    fraction = values[index] / (values[index] - values[index + 1])
    return time[index] + fraction * (time[index + 1] - time[index])


def _mark_sign_changes(
    panels: dict[str, Axes], time: np.ndarray, determinant: np.ndarray, colour: str | None
) -> None:
    """Mark where each robot's det J* crosses zero (a singular configuration) in its panel."""
    if "GJM determinant" not in panels:
        return
    for j in range(determinant.shape[1]):
        crossings = sign_changes(time, determinant[:, j])
        if crossings.size:
            panels["GJM determinant"].plot(
                crossings,
                np.zeros_like(crossings),
                "x",
                color=colour or f"C{j % 10}",
                markersize=9,
                label=f"det J* = 0 at {', '.join(f'{t:.2f}' for t in crossings[:3])} s",
            )


def _draw_observers(panels: dict[str, Axes], run: RunRecord, name: str, colour: str | None) -> None:
    """Each robot's estimate f̂ʰ (thick) and the true fʰ seen through the observer's filter (thin).

    One run: a colour per robot and component. Several: the run's colour, a
    line style per robot.
    """
    linear, angular = task_components(run)
    task_rows = [*linear, *(3 + i for i in angular)]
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
                style = {"color": colour, "linestyle": AXIS_STYLES[h % len(AXIS_STYLES)]}
            label = f"{name} robot {h} {part}".strip()
            panels[title].plot(time, estimates[:, h, row], linewidth=2.0, label=label, **style)
            if truth is not None:
                panels[title].plot(time, truth[:, h, row], linewidth=0.8, alpha=0.8, **style)
