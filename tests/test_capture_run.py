"""The bundled capture run, ``sixdof_capture``: a registered system of the simulation loop.

Its record against the capture package's own detumbling loop (``detumble``: law (18) on the
Python route, the plant stepped period by period) — the same grasp, the same robot holding
the box, the same law: the run takes the compiled route, so the two agree to the routes'
1e-9 (measured below 1e-12 rad/s in the box's rate). Its meta says what the grasp did, its
summary measures momentum from its non-zero start, its playback draws the box on the hand,
and a scenario that breaks a capture rule is refused with the rule named.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gjmctl
from gjmctl.capture import (
    CaptureScene,
    FreeTarget,
    capture_metrics,
    close_grasp,
    detumble,
    grasped_robot,
)
from gjmctl.control.transpose import TransposeLaw
from gjmctl.exceptions import RunRecordError, ScenarioError
from gjmctl.plant import PlantState
from gjmctl.pose import Pose


@pytest.fixture(scope="module")
def record() -> gjmctl.RunRecord:
    return gjmctl.run_scenario("sixdof_capture")


def test_the_run_is_the_capture_packages_grasp_and_detumbling(record) -> None:
    assert record.complete and record.meta["route"] == "compiled"
    robot = gjmctl.load_robot("sixdof_hand")
    start = robot.state(theta=[0.1, 0.5, -0.3, 0.2, 0.4, 0.1])
    scene = CaptureScene(robot, FreeTarget("box", (1.0, 1.0, 1.5), 300.0))
    spin = np.deg2rad(10.0) * np.ones(3) / np.sqrt(3.0)
    box = scene.target.state(Pose(p=start.frame_pose.position - [0, 0, 0.75]), spin=spin)
    grasp = close_grasp(scene, scene.state(PlantState(start.q, start.v), box))
    assert record.meta["capture"]["grasp_energy_lost"] == pytest.approx(
        grasp.energy_lost, rel=1e-12
    )
    held, state = grasped_robot(scene, grasp.after)
    law = TransposeLaw(held, kL=1500.0, kA=1500.0, KL=3000.0, KA=300.0)
    theirs = detumble(held, state, law, period=0.01, duration=20.0)
    ours = np.linalg.norm(record["frame_twist"][:, 3:], axis=1)  # the hand's, so the box's
    np.testing.assert_allclose(ours, theirs.object_rate, rtol=0.0, atol=1e-9)
    assert np.rad2deg(ours[-1]) < 1e-3 and np.rad2deg(ours[0]) == pytest.approx(5.41, abs=0.01)
    assert gjmctl.summarize(record).momentum_drift < 1e-9  # from its start, not from zero
    assert np.abs(record["momentum_angular"][0]).max() > 1.0  # the box's spin, carried
    metrics = capture_metrics(record)  # the same numbers, read from the record
    assert metrics.success and metrics.grasp_time == 0.0
    assert metrics.detumble_time == theirs.detumbled_at(np.deg2rad(0.1)) == pytest.approx(4.42)
    turned = np.rad2deg(theirs.base_rotation.max())
    assert metrics.base_attitude_change == pytest.approx(turned, abs=1e-7)
    assert metrics.peak_base_rate == pytest.approx(np.rad2deg(theirs.base_rate.max()), abs=1e-7)
    assert metrics.peak_torque_ratio == pytest.approx(np.abs(theirs.torque).max() / 1000.0)
    assert metrics.grasp_energy_lost == record.meta["capture"]["grasp_energy_lost"]
    assert record.meta["capture"]["metrics"] == metrics._asdict()  # the run wrote them itself
    assert record.meta["route"] == "compiled"  # and kept the compiled period


def test_too_weak_a_law_is_a_failed_capture_not_an_error() -> None:
    weak = {
        "controller.kL": 150.0,
        "controller.kA": 150.0,
        "controller.KL": 300.0,
        "controller.KA": 10.0,
    }
    record = gjmctl.run(gjmctl.build(gjmctl.load_scenario("sixdof_capture").with_overrides(weak)))
    metrics = capture_metrics(record)
    assert record.complete and not metrics.success  # still only from 29.6 s, past the 20 s
    assert np.isnan(metrics.detumble_time) and metrics.final_target_rate > 0.1
    with pytest.raises(RunRecordError, match="not a capture run's"):
        capture_metrics(gjmctl.run_scenario("sixdof_basic", simulation__duration=0.1))


def test_the_playback_draws_the_box_on_the_hand(record, tmp_path) -> None:
    from gjmctl.viz import export_html

    assert '<link name="target">' in record.meta["model_urdf"]
    page = export_html(record, tmp_path / "capture.html").read_text(encoding="utf-8")
    assert "target" in page  # the box's node, beside the robot's links


def test_the_command_line_runs_it(tmp_path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "gjmctl", "run", "sixdof_capture", "-q", "-o", "c.npz"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "sixdof_capture: complete" in done.stdout and (tmp_path / "c.npz").is_file()
    assert (
        "capture: success" in done.stdout
        and "target still (below 0.1°/s) from 4.42 s" in done.stdout
    )


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"simulation.plant": "velocity_servo", "simulation.rate_period": 0.001},
         "needs \\[simulation\\] plant = 'torque', not 'velocity_servo'"),
        ({"capture.size": [1.0, 1.0]}, r"size of a box is 3 lengths \[x, y, z\] in m, got 2"),
        ({"capture.shape": "sphere"}, "shape"),
        ({"capture.mass": -1.0}, "mass"),
        ({"capture.offset": [0.0, 0.0, -0.9]},
         r"puts the hand 0.15 m outside the target's surface; the grasp closes where the hand "
         r"touches it \(within 0.01 m\)"),
    ],
)  # fmt: skip
def test_a_bad_capture_is_refused_with_the_rule_named(overrides, message) -> None:
    with pytest.raises(ScenarioError, match=message):  # when read, or else when built
        gjmctl.build(gjmctl.load_scenario("sixdof_capture").with_overrides(overrides))


def test_robot_b_holds_its_spinning_disc_still_within_a_second() -> None:
    record = gjmctl.run_scenario("planar_capture")
    metrics = capture_metrics(record)
    assert record.complete and record.meta["route"] == "compiled" and metrics.success
    assert metrics.detumble_time == pytest.approx(0.91)  # from 5°/s (2.6°/s once grasped)
    assert metrics.peak_torque_ratio == pytest.approx(417.18 / 1000.0, abs=1e-4)
    assert metrics.momentum_drift < 1e-9


@pytest.mark.slow
def test_the_monte_carlo_runs_on_real_workers_and_reads_each_points_capture(tmp_path) -> None:
    from tests.fixtures.capture_monte_carlo import HAND_AXIS, grid

    fields = grid(spins=3, rims=2)  # spin 0, 12, 24°/s; the grasp at ±75° around the rim
    table = gjmctl.sweep("planar_capture", fields, tmp_path / "mc", workers=2, progress=False)
    assert len(table) == 6 and all(row["status"] == "done" for row in table)
    outcome = {}
    for row in table:
        metrics = capture_metrics(gjmctl.load_run(tmp_path / "mc" / row["record"]))
        offset = row["capture.offset"]
        rim = round(np.rad2deg(np.arctan2(offset[1], offset[0]) - HAND_AXIS))
        outcome[round(np.rad2deg(row["capture.spin"][2])), rim] = metrics
    assert outcome[0, -75].success and outcome[0, 75].success  # at rest: nothing to stop
    assert not outcome[24, -75].success and outcome[24, -75].peak_torque_ratio > 1.0
    assert all(m.momentum_drift < 1e-9 for m in outcome.values())


_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10, 10),
    st.text(max_size=5),
    st.lists(st.floats(-1e3, 1e3), max_size=4),
    st.just([1.0, 1.0, 1.0]),
)


def run_or_refused(scenario: gjmctl.Scenario, key: str, value: object) -> gjmctl.RunRecord | None:
    """0.2 s of ``scenario`` with ``[capture] key = value``; ``None`` where a one-line
    GjmctlError refused it (a test's failure where the error is any other, or spans lines)."""
    try:
        setup = gjmctl.build(
            scenario.with_overrides({f"capture.{key}": value, "simulation.duration": 0.2})
        )
        return gjmctl.run(setup)
    except gjmctl.GjmctlError as error:
        assert str(error) and "\n" not in str(error)
        return None


@settings(max_examples=40, deadline=None)
@given(key=st.sampled_from(["shape", "size", "mass", "offset", "rpy", "spin", "velocity"]),
       value=_VALUES)  # fmt: skip
def test_any_capture_value_runs_or_is_refused_with_a_named_error(key, value) -> None:
    """Whatever a [capture] key holds, the run completes, or stops, or a GjmctlError says why."""
    record = run_or_refused(gjmctl.load_scenario("sixdof_capture"), key, value)
    if record is None:
        return
    assert record.complete and record.meta["capture"]["grasp_energy_lost"] >= 0.0
