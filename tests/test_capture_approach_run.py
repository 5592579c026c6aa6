"""The bundled capture with an approach, ``sixdof_approach``: a run of the simulation loop.

Its record against the capture package's own sequence (``strike_and_grasp``, the same
approach driven outside the loop); the momentum and the impulses accounted for by the
target's recorded motion; the target carried on the hand after the grasp; the metrics in
the record; a miss recorded as an outcome; the scenario rules; and the playback showing the
box and the contact force in a real browser.
"""

from __future__ import annotations

import colorsys
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_capture_run import run_or_refused
from test_playback import (  # noqa: F401
    _changed,
    _hide_page_controls,
    _hue_pixels,
    _open,
    _pause,
    _screenshot,
    _scrub,
    _set_visible,
    browser,
)

import gjmctl
from gjmctl.capture import CaptureScene, FreeTarget, capture_metrics
from gjmctl.capture.approach import GraspApproach
from gjmctl.capture.contact import TOHOKU, CompliantContact
from gjmctl.capture.sequence import OUTCOMES, strike_and_grasp
from gjmctl.control.tracking import TrackingLaw
from gjmctl.control.transpose import TransposeLaw
from gjmctl.exceptions import ScenarioError
from gjmctl.plant import PlantState
from gjmctl.pose import Pose
from gjmctl.record_table import CATALOG
from gjmctl.sim.spec import parse_scenario
from gjmctl.viz import export_html

SCENARIO = gjmctl.load_scenario("sixdof_approach")
ROBOT = gjmctl.load_robot("sixdof_hand")
SCENE = CaptureScene(ROBOT, FreeTarget("box", (1.0, 1.0, 1.5), 300.0))
OBJECT_HUE = colorsys.rgb_to_hsv(0xCC / 255, 0x88 / 255, 0x33 / 255)[0] * 360.0  # see-through
FORCE_HUE = colorsys.rgb_to_hsv(0xD0 / 255, 0x20 / 255, 0xD0 / 255)[0] * 360.0  # the force rod


@pytest.fixture(scope="module")
def record() -> gjmctl.RunRecord:
    return gjmctl.run(gjmctl.build(SCENARIO))


def _start() -> tuple[PlantState, PlantState]:
    start = ROBOT.state(theta=SCENARIO.initial.theta)
    box = SCENE.target.state(
        Pose(p=start.frame_pose.position + np.array([0.0, 0.0, -1.1])),
        spin=SCENARIO.capture.spin,
    )
    return PlantState(start.q, start.v), box


@pytest.mark.slow
def test_the_run_is_the_capture_packages_sequence(record) -> None:
    robot, box = _start()
    period = SCENARIO.simulation.period
    hand = ROBOT.state_from_qv(robot.q, robot.v).frame_pose
    guide = GraspApproach(SCENE.target, box, [0.0, 0.0, 0.75], [0.0, 0.0, 1.0], hand.rotation,
                          0.35, 0.03, 4.0, period, 15.0)  # fmt: skip
    gains = SCENARIO.approach.gains()
    v_max, w_max = guide.max_speeds()
    law = TrackingLaw(ROBOT, **gains, v_max=v_max, w_max=w_max)
    run = strike_and_grasp(
        CompliantContact(SCENE, TOHOKU), SCENE.state(robot, box),
        lambda held: TransposeLaw(held, 1500.0, 1500.0, 3000.0, 300.0), period, 15.0, 0.01,
        law, guide.at,
    )  # fmt: skip
    capture = record.meta["capture"]
    assert capture["grasp_point"] == [0.0, 0.0, 0.75] and capture["grasp_normal"] == [0, 0, 1]
    assert capture["standoff"] == pytest.approx([0.35, 0.03], abs=1e-12)
    assert (capture["outcome"], capture["first_contact"], capture["grasp_time"]) == (
        run.outcome, run.first_contact, run.grasp_time,
    )  # fmt: skip
    # the same contact through the same plant until the grasp: the same to rounding
    assert capture["peak_contact_force"] == pytest.approx(run.peak_force, rel=1e-9)
    np.testing.assert_allclose(capture["strike_impulse"], run.impulse, rtol=1e-9, atol=1e-12)
    # after it the grasped robot's plant steps at 1 ms, the sequence's at T: within 1e-7
    after = record["time"] >= run.grasp_time - 1e-12
    rate = np.linalg.norm(record["object_twist"][after, 3:], axis=1)
    np.testing.assert_allclose(rate, run.detumbling.object_rate, atol=1e-7)


def test_momentum_and_impulses_are_accounted_for_by_the_targets_recorded_motion(record) -> None:
    size = np.abs(np.concatenate([record["momentum_linear"][0], record["momentum_angular"][0]]))
    drift = np.abs(record["momentum_angular"] - record["momentum_angular"][0]).max()
    assert size.max() > 5.0 and drift < 1e-9 * size.max()  # robot + box through every phase
    assert np.abs(record["momentum_linear"] - record["momentum_linear"][0]).max() < 1e-9
    # the channels are the scene's: rebuilt from the robot's q, v and the box's pose, twist
    nq = ROBOT.model.nq
    for k in (0, 1500, len(record["time"]) - 1):
        rotation = record["object_rotation"][k]
        box = PlantState(
            pin.SE3ToXYZQUAT(pin.SE3(rotation, record["object_position"][k])),
            np.concatenate([rotation.T @ record["object_twist"][k, :3],
                            rotation.T @ record["object_twist"][k, 3:]]),
        )  # fmt: skip
        scene = SCENE.momentum(SCENE.state(PlantState(record["q"][k][:nq], record["v"][k]), box))
        np.testing.assert_allclose(scene.angular, record["momentum_angular"][k], atol=1e-10)
    # the box takes -(contact impulse) and -(grasp impulse): its linear momentum says so
    capture = record.meta["capture"]
    k = int(np.flatnonzero(record["grasped"][:, 0] > 0.5)[0])
    assert record["time"][k] == capture["grasp_time"]
    hand_linear = record["frame_rotation"][k] @ np.asarray(capture["grasp_impulse"][:3])
    gained = 300.0 * (record["object_twist"][k, :3] - record["object_twist"][0, :3])
    np.testing.assert_allclose(gained, -(np.asarray(capture["strike_impulse"]) + hand_linear),
                               atol=1e-9)  # fmt: skip


def test_after_the_grasp_the_box_rides_on_the_hand_and_before_it_does_not(record) -> None:
    grasped = record["grasped"][:, 0] > 0.5
    placements = [
        pin.SE3(record["frame_rotation"][k], record["frame_position"][k]).actInv(
            pin.SE3(record["object_rotation"][k], record["object_position"][k])
        )
        for k in range(len(grasped))
    ]
    first = int(np.flatnonzero(grasped)[0])
    held = np.array([pin.log6(placements[first].actInv(p)).vector for p in placements])
    assert np.abs(held[grasped]).max() < 1e-9  # welded at the grasp's placement
    assert np.abs(held[0]).max() > 0.2  # the hand moved 0.3 m onto the box
    touching = np.isfinite(record["contact_point"][:, 0])
    assert touching[first - 1] and not touching[first:].any()  # the contact became the grasp
    force = np.linalg.norm(record["contact_force"], axis=1)
    assert force[touching].min() > 0.0 and force[~touching].max() == 0.0


def test_every_channel_is_in_the_catalog(record) -> None:
    assert set(record.channels) <= set(CATALOG)


def test_the_metrics_are_in_the_record_and_read_back_from_its_file(record, tmp_path) -> None:
    metrics = record.meta["capture"]["metrics"]
    assert metrics["success"] and metrics["outcome"] == "grasped"
    assert 3.8 < metrics["first_contact"] < metrics["grasp_time"] < 4.5
    assert 0.0 < metrics["peak_contact_force"] < 20.0  # the soft Tohoku contact
    assert metrics["detumble_time"] < 10.0 and metrics["final_target_rate"] < 0.01
    assert metrics["peak_torque_ratio"] < 1.0 and 0.0 < metrics["base_attitude_change"] < 10.0
    assert metrics["momentum_drift"] < 1e-9
    record.save(tmp_path / "approach.npz")
    loaded = gjmctl.load_run(tmp_path / "approach.npz")
    assert capture_metrics(loaded)._asdict() == pytest.approx(metrics, nan_ok=True)


def test_a_box_that_drifts_away_is_missed_a_recorded_outcome_not_an_error() -> None:
    away = SCENARIO.with_overrides(
        {"capture.velocity": [0.0, 0.0, -0.2], "simulation.duration": 2.0}
    )
    record = gjmctl.run(gjmctl.build(away))
    assert record.complete
    metrics = record.meta["capture"]["metrics"]
    assert metrics["outcome"] == "missed" and not metrics["success"]
    assert np.isnan(metrics["grasp_time"]) and np.isnan(metrics["first_contact"])
    assert not record["grasped"].any()


def _edited(old: str, new: str) -> str:
    """The scenario's text with one line replaced (overrides cannot remove a key)."""
    assert old in SCENARIO.text
    return SCENARIO.text.replace(old, new)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (_edited("approach_time = 4.0", ""), r"approach_time and the \[approach\] section go"),
        (_edited('motion = "grasp"', "theta = [0, 0, 0, 0, 0, 0]"), "motion = 'grasp'"),
        (_edited('motion = "grasp"', 'motion = "grasp"\ntheta = [0, 0, 0, 0, 0, 0]'),
         "takes its pose from the grasp"),
        (_edited("offset = [0.0, 0.0, -1.1]", "offset = [0.0, 0.0, -0.78]"),
         "puts the hand on the target"),
        (_edited("approach_time = 4.0", "approach_time = 4.0\nfriction = -1.0"), "friction"),
    ],
)  # fmt: skip
def test_a_bad_approach_is_refused_with_the_rule_named(text, message) -> None:
    with pytest.raises(ScenarioError, match=message):
        gjmctl.build(parse_scenario(text))


def test_approach_keys_and_the_grasp_target_outside_an_approach_are_refused() -> None:
    with pytest.raises(ScenarioError, match="press apply to a capture with an approach"):
        gjmctl.build(gjmctl.load_scenario("sixdof_capture").with_overrides({"capture.press": 0.01}))
    basic = gjmctl.load_scenario("sixdof_basic").text
    with pytest.raises(ScenarioError, match=r"\[target\] motion = 'grasp' belongs"):
        parse_scenario(basic.replace("[target]", '[target]\nmotion = "grasp"'))
    approach = SCENARIO.text[
        SCENARIO.text.index("[approach]") : SCENARIO.text.index("[controller]")
    ]
    with pytest.raises(ScenarioError, match=r"\[approach\] belongs to a capture run"):
        parse_scenario(basic + "\n" + approach)


@pytest.mark.slow
def test_the_command_line_runs_it_and_prints_what_it_achieved(tmp_path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "gjmctl", "run", "sixdof_approach", "-q", "-o", "a.npz"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "capture: success (grasped); first touch at 3.94 s" in done.stdout
    assert "grasp at 4.18 s" in done.stdout


def test_the_playback_shows_the_box_and_the_contact_force(browser, record, tmp_path) -> None:  # noqa: F811
    page = export_html(record, tmp_path / "approach.html")
    _open(browser, page.as_uri())
    _hide_page_controls(browser)
    _pause(browser)
    _scrub(browser, 4.1)  # in contact: between the first touch (3.94 s) and the grasp (4.18 s)
    shot = _screenshot(browser)
    _set_visible(browser, "contact", False)
    without_force = _screenshot(browser)
    force = _changed(shot, without_force)
    assert force.sum() > 50 and _hue_pixels(shot, force, FORCE_HUE) > 30  # a magenta rod
    _set_visible(browser, "object", False)
    box = _changed(without_force, _screenshot(browser))
    assert box.sum() > 1000  # 1.0 x 1.0 x 1.5 m, 5 m from the base: about 1800 pixels
    assert _hue_pixels(without_force, box, OBJECT_HUE, 15.0) > 500  # in the object's colour
    _scrub(browser, 1.0)  # apart: no force drawn
    _set_visible(browser, "object", True)
    apart = _screenshot(browser)
    _set_visible(browser, "contact", True)
    assert _changed(apart, _screenshot(browser)).sum() < 20


def docs_rows(header: str) -> dict[str, list[str]]:
    """The docs/experiments.md table under ``header``: each row's label and its numbers."""
    lines = (Path(__file__).parent.parent / "docs" / "experiments.md").read_text().splitlines()
    start = lines.index(header) + 2
    rows = {}
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        label, value = (cell.strip() for cell in line.strip("|").split("|"))
        rows[label] = re.findall(r"\d+(?:\.\d+)?(?:e[-+]?\d+)?", value)
    return rows


def test_the_docs_table_is_the_runs(record) -> None:
    """Each printed number within half a unit of its last digit and 1 % (as test_docs_tables)."""
    metrics, capture = record.meta["capture"]["metrics"], record.meta["capture"]
    speed = np.linalg.norm(record["target_linear_velocity"], axis=1)
    before = record["grasped"][:, 0] < 0.5
    lag = np.linalg.norm(record["frame_position"] - record["target_position"], axis=1)
    rate = np.rad2deg(np.linalg.norm(record["object_twist"][:, 3:], axis=1))
    expected = {
        "grasp point moving at": [speed[before].min(), speed[before].max(),
                                  100 * lag[before].max()],
        "first touch, grasp": [metrics["first_contact"], metrics["grasp_time"]],
        "contact: peak force, ‖∫F dt‖": [metrics["peak_contact_force"],
                                        metrics["strike_impulse"]],
        "grasp: impulse, energy lost": [metrics["grasp_impulse"],
                                        1e3 * capture["grasp_energy_lost"]],
        "box below 0.1°/s from": [metrics["detumble_time"], rate[record["time"] > 12].max(), 12],
        "largest joint torque": [np.abs(record["torque_command"]).max(),
                                 metrics["peak_torque_ratio"]],
        "base rotation from the start, peak base rate": [metrics["base_attitude_change"],
                                                          metrics["peak_base_rate"]],
    }  # fmt: skip
    rows = docs_rows("| sixdof_approach | value |")
    assert_printed(rows, expected)
    (drift,) = rows["momentum drift (robot and box, all phases)"]
    assert metrics["momentum_drift"] < 10 * float(drift)  # the last bits vary by machine


def assert_printed(rows: dict[str, list[str]], expected: dict[str, list[float]]) -> None:
    """Each printed number within half a unit of its last digit and 1 % (as test_docs_tables)."""
    for label, values in expected.items():
        printed = rows[label]
        assert len(printed) == len(values), (label, printed)
        for text, value in zip(printed, values, strict=True):
            decimals = len(text.split(".")[1].split("e")[0]) if "." in text else 0
            exponent = int(text.split("e")[1]) if "e" in text else 0
            rounding = 0.5 * 10.0 ** (exponent - decimals)
            assert abs(value - float(text)) <= rounding + 0.01 * float(text), (label, text, value)


_KEYS = ["approach_time", "press", "grasp_speed", "contact_stiffness", "contact_damping",
         "friction", "offset", "spin", "velocity", "mass", "size"]  # fmt: skip
_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(1e-3, 10.0),
    st.integers(-10, 10),
    st.text(max_size=5),
    st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3),
)


@settings(max_examples=40, deadline=None)
@given(key=st.sampled_from(_KEYS), value=_VALUES)
def test_any_approach_value_runs_to_an_outcome_or_is_refused_with_a_named_error(key, value) -> None:
    """Whatever an approach's key holds, the run ends in an outcome, or a GjmctlError says why."""
    record = run_or_refused(SCENARIO, key, value)
    if record is None:
        return
    assert record.complete and record.meta["capture"]["outcome"] in OUTCOMES
    metrics = record.meta["capture"]["metrics"]
    assert metrics["outcome"] == record.meta["capture"]["outcome"]
    start = np.abs(np.concatenate([record["momentum_linear"][0], record["momentum_angular"][0]]))
    assert metrics["momentum_drift"] <= 1e-9 * max(1.0, start.max())


@pytest.mark.slow
def test_the_approach_monte_carlo_runs_on_real_workers(tmp_path) -> None:
    """Four points of tests/fixtures/approach_monte_carlo.py on two Dask worker processes."""
    from tests.fixtures.approach_monte_carlo import grid

    fields = {**grid(masses=1), "capture.approach_time": [4.0], "capture.offset": [[0, 0, -1.1]],
              "capture.spin": grid()["capture.spin"][::2]}  # 2 and 10 deg/s  # fmt: skip
    table = gjmctl.sweep("sixdof_approach", fields, tmp_path / "mc", workers=2, progress=False)
    assert len(table) == 2 and all(row["status"] == "done" for row in table)
    metrics = [gjmctl.load_run(tmp_path / "mc" / row["record"]).meta["capture"]["metrics"]
               for row in table]  # fmt: skip
    assert all(m["outcome"] == "grasped" and m["momentum_drift"] < 1e-9 for m in metrics)
    assert metrics[0]["success"]  # 2 deg/s: grasped and still
