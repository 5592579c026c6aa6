"""The figures: every panel, labelled with units, drawing exactly the run's data."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from records import record_with_edited_model, save_synthetic, synthetic_record

import gjmctl
from gjmctl.descriptions import file_sha256
from gjmctl.exceptions import UnknownNameError
from gjmctl.record import RunRecordError
from gjmctl.viz import ModelChangedWarning, plot_motion, plot_run
from gjmctl.viz.plots import PANELS, TIME_LABEL
from gjmctl.viz.recorded_models import MissingMeshWarning

FIXTURES = Path(__file__).parent / "fixtures"


@pytest.fixture(scope="module")
def run():
    return synthetic_record("sixdof", steps=40)


@pytest.fixture(scope="module")
def figure(run):
    return plot_run(run)


def _panels(figure) -> dict:
    return {axes.get_title(): axes for axes in figure.axes if axes.get_title()}


def _line(axes, label: str):
    lines = [line for line in axes.get_lines() if line.get_label() == label]
    assert len(lines) == 1, f"{axes.get_title()}: no single line {label!r} in " + str(
        [line.get_label() for line in axes.get_lines()]
    )
    return lines[0]


def _assert_line(axes, label: str, x: np.ndarray, y: np.ndarray) -> None:
    line = _line(axes, label)
    np.testing.assert_array_equal(line.get_xdata(), x)
    np.testing.assert_array_equal(line.get_ydata(), y)


def test_every_panel_exists_with_units_on_both_axes(figure):
    panels = _panels(figure)
    # No velocity servos and no observers in this run.
    assert set(panels) == set(PANELS) - {"joint rates", "observer forces", "observer moments"}
    for title, axes in panels.items():
        assert axes.get_xlabel() == TIME_LABEL
        ylabel = axes.get_ylabel()
        assert "[" in ylabel and ylabel.endswith("]"), (title, ylabel)
        assert axes.get_lines(), title


def test_plotted_lines_are_the_recorded_data(run, figure):
    """One run: each line is labelled with its component alone (the title names the run)."""
    panels = _panels(figure)
    t = run["time"]
    speed = np.linalg.norm(run["target_linear_velocity"], axis=1)
    _assert_line(panels["desired speed"], "|v_d|", t, speed)
    for i, axis in enumerate("xyz"):
        _assert_line(panels["position error"], axis, t, run["position_error"][:, i])
        _assert_line(panels["orientation error"], axis, t, run["orientation_error"][:, i])
        _assert_line(panels["linear momentum"], axis, t, run["momentum_linear"][:, i])
        _assert_line(panels["angular momentum"], axis, t, run["momentum_angular"][:, i])
    for j in range(6):
        _assert_line(panels["joint torques"], f"θ{j + 1}", t, run["torque_command"][:, j])
        _assert_line(panels["joint angles"], f"θ{j + 1}", t, run["q"][:, 7 + j])
    _assert_line(panels["GJM determinant"], "robot 0", t, run["gjm_determinant"][:, 0])
    _assert_line(panels["Lyapunov W"], "W", t, run["lyapunov"])


def _legend(axes) -> list[str]:
    legend = axes.get_legend()
    return [] if legend is None else [text.get_text() for text in legend.get_texts()]


def test_a_planar_run_plots_only_its_task_components():
    """Task rows v_x, v_y, ω_z: no z position error, no x, y orientation error or moments."""
    run = synthetic_record("planar3", steps=30)
    panels = _panels(plot_run(run))
    expected = {
        "position error": ["x", "y"],
        "orientation error": ["z"],
        "linear momentum": ["x", "y"],
        "angular momentum": ["z"],
        "joint angles": ["θ1", "θ2", "θ3"],
        "joint torques": ["θ1", "θ2", "θ3"],
    }
    for title, parts in expected.items():
        assert _legend(panels[title]) == list(parts), title
    _assert_line(panels["orientation error"], "z", run["time"], run["orientation_error"][:, 2])
    _assert_line(panels["joint angles"], "θ2", run["time"], run["theta"][:, 1])


def test_a_stationary_target_and_a_law_without_w_drop_their_panels():
    """The README's joint PD (no GJM, no W) toward a still target: no |v_d| panel, no W panel."""
    from gjmctl.sim import run_scenario

    class JointPD(gjmctl.Controller):
        def __init__(self, goal):
            self.goal = np.asarray(goal)

        def command(self, state, target):
            inertia = np.diag(state.reduced_inertia)
            return gjmctl.ControlOutput(inertia * ((self.goal - state.theta) - 2 * state.theta_dot))

    run = run_scenario(
        "sixdof_basic",
        controller=JointPD([0.5, -0.5, 1.0, 0.0, 0.5, 0.0]),
        simulation__duration=0.1,
    )
    figure = plot_run(run)
    panels = _panels(figure)
    assert "Lyapunov W" not in panels and "desired speed" not in panels
    assert {"position error", "joint angles", "joint torques", "GJM determinant"} <= set(panels)
    assert figure._suptitle.get_text() == "sixdof_basic — JointPD"


def test_legends_sit_outside_the_data_and_the_title_names_the_controller(tmp_path):
    first = synthetic_record("planar3", steps=20)
    second = synthetic_record("planar3", steps=20)
    for run in (first, second):
        run.meta["scenario_text"] = '[controller]\nlaw = "tracking"\n'
    second.meta["plant"] = "velocity_servo"
    figure = plot_run([first, second], labels=["A", "B"])
    figure.canvas.draw()
    for axes in figure.axes:
        frame = axes.get_window_extent()
        legend = axes.get_legend().get_window_extent()
        assert legend.x0 >= frame.x1, axes.get_title()  # to the right of the data
        assert legend.y1 <= figure.bbox.y1 and legend.x1 <= figure.bbox.x1  # and in the figure
    assert figure._suptitle.get_text() == (
        "A (synthetic_planar3): tracking law (38)\n"
        "B (synthetic_planar3): tracking law (38), velocity servos"
    )
    one = plot_run(first)
    assert one._suptitle.get_text() == "synthetic_planar3 — tracking law (38)"


def test_velocity_servo_runs_get_a_joint_rate_panel_with_commands():
    run = synthetic_record("planar3", steps=30, rate_servo=True)
    panels = _panels(plot_run(run))
    assert set(panels) == set(PANELS) - {"observer forces", "observer moments"}  # no observers
    rates = panels["joint rates"]
    assert rates.get_ylabel() == "θ̇ [rad/s]"
    for j in range(3):
        label = f"θ{j + 1}"
        _assert_line(rates, f"{label} measured", run["time"], run["theta_dot"][:, j])
        _assert_line(rates, f"{label} command", run["time"], run["rate_command"][:, j])


def test_several_runs_overlay_with_a_legend(run):
    other = synthetic_record("sixdof", steps=25, period=0.08)
    figure = plot_run([run, other], labels=["Case 1", "Case 2"])
    panels = _panels(figure)
    _assert_line(panels["Lyapunov W"], "Case 1 W", run["time"], run["lyapunov"])
    _assert_line(panels["Lyapunov W"], "Case 2 W", other["time"], other["lyapunov"])
    legend = [text.get_text() for text in panels["Lyapunov W"].get_legend().get_texts()]
    assert legend == ["Case 1 W", "Case 2 W"]
    colours = {_line(panels["Lyapunov W"], f"Case {i} W").get_color() for i in (1, 2)}
    assert len(colours) == 2
    # Twelve joint lines fold into an entry per run (colour) and per line style.
    assert len(panels["joint angles"].get_lines()) == 12
    assert _legend(panels["joint angles"]) == ["Case 1", "Case 2", "θ1, θ5", "θ2, θ6", "θ3", "θ4"]


def test_motion_figure_draws_paths_and_outlines_from_the_record():
    run = synthetic_record("planar3", steps=30)
    figure = plot_motion(run)
    (axes,) = figure.axes
    assert (axes.get_xlabel(), axes.get_ylabel()) == ("x [m]", "y [m]")
    for label, channel in (
        ("controlled point path", "frame_position"),
        ("target path", "target_position"),
        ("base path", "base_position"),
    ):
        _assert_line(axes, label, run[channel][:, 0], run[channel][:, 1])
    for label, k in (("start outline", 0), ("end outline", -1)):
        lines = [line for line in axes.get_lines() if line.get_label() == label]
        assert len(lines) >= 5  # bodies of the URDF plus the joint chain
        chain = lines[-1]
        # The chain runs from the base joint to the controlled frame: forward
        # kinematics of the recorded q reproduces the recorded positions.
        x, y = chain.get_xdata(), chain.get_ydata()
        np.testing.assert_allclose([x[0], y[0]], run["base_position"][k, :2], atol=1e-9)
        np.testing.assert_allclose([x[-1], y[-1]], run["frame_position"][k, :2], atol=1e-9)
    legend = [text.get_text() for text in axes.get_legend().get_texts()]
    assert legend == [
        "target path",
        "controlled point path",
        "base path",
        "start outline",
        "end outline",
    ]


def test_a_spatial_run_is_drawn_in_3d_from_the_record():
    """Fig. 3(a): the paths in 3-D, and the robot's joint chain and body wires at both ends."""
    run = synthetic_record("sixdof", steps=30)
    figure = plot_motion(run)
    (axes,) = figure.axes
    assert axes.name == "3d"
    assert (axes.get_xlabel(), axes.get_ylabel(), axes.get_zlabel()) == ("x [m]", "y [m]", "z [m]")
    lines = {line.get_label(): line for line in axes.get_lines()}
    for label, channel in (("end-effector path", "frame_position"), ("base path", "base_position")):
        np.testing.assert_allclose(np.column_stack(lines[label].get_data_3d()), run[channel])
    for label, k in (("robot at the start", 0), ("robot at the end", -1)):
        chain = np.column_stack(lines[label].get_data_3d())
        # Forward kinematics of the recorded q: from the base joint to the controlled frame.
        np.testing.assert_allclose(chain[0], run["base_position"][k], atol=1e-9)
        np.testing.assert_allclose(chain[-1], run["frame_position"][k], atol=1e-9)
    wires = [line for line in axes.get_lines() if line.get_label().startswith("_")]
    assert len(wires) >= 2 * 12  # at least a box's twelve edges at each end


def test_cooperative_observer_runs_get_force_and_moment_panels():
    """Fig. 16: each robot's f̂ʰ and the true fʰ through the observer's filter, task rows only."""
    from gjmctl.coop.observer import first_order_filter
    from gjmctl.sim import run_scenario

    run = run_scenario("coop_velocity", simulation__duration=0.3)
    figure = plot_run(run)
    panels = {axes.get_title(): axes for axes in figure.axes}
    forces, moments = panels["observer forces"], panels["observer moments"]
    labels = [
        line.get_label() for line in forces.get_lines() if not line.get_label().startswith("_")
    ]
    assert labels == [f"robot {h} {part}" for h in range(3) for part in ("Fx", "Fy")]
    truth = first_order_filter(run["share_wrench"], 0.01, 1.0)
    drawn = moments.get_lines()  # per robot: the estimate, then the filtered truth
    np.testing.assert_array_equal(drawn[0].get_ydata(), run["estimated_wrench"][:, 0, 5])
    np.testing.assert_array_equal(drawn[1].get_ydata(), truth[:, 0, 5])
    assert "observer forces" not in {
        axes.get_title() for axes in plot_run(synthetic_record("sixdof", steps=5)).axes
    }


def test_an_incomplete_run_still_plots_with_a_visible_mark():
    run = synthetic_record("sixdof", steps=20, complete=False, status="diverged at t = 0.9 s")
    for figure in (plot_run(run), plot_motion(run)):
        marks = [text for text in figure.texts if "INCOMPLETE" in text.get_text()]
        assert len(marks) == 1
        assert marks[0].get_text() == "INCOMPLETE: diverged at t = 0.9 s"
        assert marks[0].get_visible()
        figure.canvas.draw()
        banner = marks[0].get_bbox_patch().get_window_extent()
        titles = [axes.title for axes in figure.axes] + [
            sub._suptitle for sub in figure.subfigs if sub._suptitle is not None
        ]
        for title in titles:
            if title.get_text():
                box = title.get_window_extent()
                assert banner.y0 > box.y1, title.get_text()  # the banner is above every title
        assert banner.y1 <= figure.bbox.y1 + 1
    complete = plot_run(synthetic_record("sixdof", steps=20))
    assert not [text for text in complete.texts if "INCOMPLETE" in text.get_text()]


@pytest.mark.parametrize(
    "suffix, magic", [(".png", b"\x89PNG"), (".pdf", b"%PDF"), (".svg", b"<?xml")]
)
def test_figures_are_saved_by_extension(tmp_path, run, suffix, magic):
    path = tmp_path / f"figure{suffix}"
    plot_run(run, path)
    assert path.read_bytes().startswith(magic)
    assert not list(tmp_path.glob(".*.tmp"))


def test_an_unknown_extension_lists_the_valid_ones(tmp_path, run):
    with pytest.raises(UnknownNameError, match=r"'\.jpg'.*\.pdf, \.png, \.svg"):
        plot_run(run, tmp_path / "figure.jpg")
    assert not list(tmp_path.iterdir())


def test_a_file_that_is_not_a_record_gives_a_clear_error(tmp_path):
    text = tmp_path / "notes.npz"
    text.write_text("hello")
    with pytest.raises(RunRecordError, match=r"notes\.npz is not a gjmctl run record"):
        plot_run(text)
    plain = tmp_path / "plain.npz"
    np.savez(plain, x=np.zeros(3))
    with pytest.raises(RunRecordError, match="no 'meta' entry"):
        plot_motion(plain)
    with pytest.raises(RunRecordError, match="no such run record"):
        plot_run(tmp_path / "missing.npz")


def test_a_changed_model_warns_naming_both_hashes(tmp_path):
    run, urdf = record_with_edited_model(tmp_path)
    with pytest.warns(ModelChangedWarning) as caught:
        plot_run(run)
    message = str(caught[0].message)
    assert run.meta["model_sha256"] in message and file_sha256(urdf.read_text()) in message
    assert run.meta["model_sha256"] != file_sha256(urdf.read_text())
    urdf.write_text(run.meta["model_urdf"])
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelChangedWarning)
        plot_motion(run)


def _cli(*arguments: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gjmctl", *arguments], capture_output=True, text=True, check=False
    )


@pytest.mark.slow
def test_cli_plot_overlays_runs_and_draws_the_motion(tmp_path):
    first = save_synthetic(tmp_path / "case1.npz", "planar3", steps=20)
    second = save_synthetic(tmp_path / "case2.npz", "planar3", steps=15)
    result = _cli("plot", str(first), str(second), "-o", str(tmp_path / "fig.png"))
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "fig.png").read_bytes().startswith(b"\x89PNG")
    result = _cli("plot", str(first), "--motion", "-o", str(tmp_path / "motion.svg"))
    assert result.returncode == 0, result.stderr
    assert b"<svg" in (tmp_path / "motion.svg").read_bytes()[:1000]
    bogus = tmp_path / "bogus.npz"
    bogus.write_text("x")
    result = _cli("plot", str(bogus), "-o", str(tmp_path / "bad.png"))
    assert result.returncode == 2
    assert (
        result.stderr.startswith("gjmctl: error: ") and "not a gjmctl run record" in result.stderr
    )
    assert len(result.stderr.strip().splitlines()) == 1


def test_a_model_whose_meshes_are_missing_is_drawn_as_its_skeleton():
    """A URDF whose links use package://nowhere/mesh.stl: one warning, links between joints."""
    robot = gjmctl.load_robot(FIXTURES / "missing_mesh.urdf", frame="tool")
    run = synthetic_record(robot, steps=10)
    with pytest.warns(
        MissingMeshWarning, match=r"'package://nowhere/mesh\.stl' not found"
    ) as caught:
        figure = plot_motion(run)
    assert len([w for w in caught if w.category is MissingMeshWarning]) == 1
    lines = {line.get_label(): line for line in figure.axes[0].get_lines()}
    chain = np.column_stack(lines["robot at the end"].get_data_3d())
    np.testing.assert_allclose(chain[-1], run["frame_position"][-1], atol=1e-9)
    # The base box (12 edges) and, per end, a cylinder per link: two rims and four sides.
    wires = [line for line in figure.axes[0].get_lines() if line.get_label().startswith("_")]
    assert len(wires) >= 2 * (12 + 3 * 6)
