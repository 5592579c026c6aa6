"""The Tohoku caging preset, ``dual_cage``: two hands of one free-flying robot cage a box.

The bundled ``dualarm`` closes its two cup hands on a 4.1 kg box tumbling at [1, 0, 5]
rad/s and drifting at 6 cm/s. Checked here: the cage holds (the outcome the record states,
against the envelope recomputed from the recorded hands and box), the scene's momentum
through all the contacts, each hand's GJM against finite differences of the zero-momentum
motion (the coupling that makes the two laws' sum the stacked task's law), the envelope test
and the contact's geometry pass by generated inputs, a box too fast for the closing hands
escaping as a recorded outcome, the scenario rules, the command line and the playback in a
real browser.
"""

from __future__ import annotations

import colorsys
import subprocess
import sys
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from test_capture_approach_run import assert_printed, docs_rows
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
from gjmctl.capture import CaptureScene, FreeTarget
from gjmctl.capture.cage import CAGED_FOR, inside
from gjmctl.capture.contact import EXACT_TOLERANCE, TOHOKU, CompliantContact
from gjmctl.exceptions import ScenarioError
from gjmctl.pose import Pose
from gjmctl.record_table import CATALOG
from gjmctl.sim.spec import parse_scenario
from gjmctl.viz import export_html
from tests.fixtures import dualarm_urdf

SCENARIO = gjmctl.load_scenario("dual_cage")
LEFT = gjmctl.load_robot("dualarm")
RIGHT = gjmctl.load_robot("dualarm", frame="right_hand")
BOX = FreeTarget("box", (0.16, 0.16, 0.32), 4.096)
OBJECT_HUE = colorsys.rgb_to_hsv(0xCC / 255, 0x88 / 255, 0x33 / 255)[0] * 360.0
FORCE_HUE = colorsys.rgb_to_hsv(0xD0 / 255, 0x20 / 255, 0xD0 / 255)[0] * 360.0  # the force rod


@pytest.fixture(scope="module")
def record() -> gjmctl.RunRecord:
    return gjmctl.run(gjmctl.build(SCENARIO))


def test_the_bundled_dualarm_is_its_scripts_output() -> None:
    """models/urdf/dualarm.urdf is what tests/fixtures/dualarm_urdf.py writes from its numbers."""
    assert dualarm_urdf.urdf() == dualarm_urdf.PATH.read_text()
    assert LEFT.total_mass == pytest.approx(60.0 + 2 * (0.8 + 1.0 + 0.8 + 0.3 + 0.3 + 0.2 + 0.6))


def test_the_cage_holds_the_tumbling_box(record) -> None:
    """Caged from the closing (1 s) to the end (3 s), every torque within its 10 N·m limit."""
    metrics = record.meta["capture"]["metrics"]
    assert record.complete and metrics["success"] and metrics["outcome"] == "caged"
    assert metrics["caged_for"] == pytest.approx(2.0, abs=1e-9) and 2.0 >= CAGED_FOR
    assert 0.0 < metrics["first_contact"] < 3.0 and metrics["peak_contact_force"] > 1.0
    assert 0.0 < metrics["peak_torque_ratio"] <= 1.0
    # the envelope recomputed from the recorded hands and box, at every row after the closing
    time = record["time"]
    for k in np.flatnonzero(time >= 1.0):
        left, right, centre = (
            record["frame_position"][k],
            record["hand2_position"][k],
            (record["object_position"][k]),
        )
        axis = (right - left) / np.linalg.norm(right - left)
        along = axis @ (centre - left)
        assert 0.0 < along < np.linalg.norm(right - left)
        assert np.linalg.norm(centre - left - along * axis) < 0.22
    assert record["caged"].all()
    # the box was struck: its rate changed from the 5.1 rad/s it started with (friction)
    rate = np.linalg.norm(record["object_twist"][:, 3:], axis=1)
    assert rate[0] == pytest.approx(np.linalg.norm([1.0, 0.0, 5.0]), rel=1e-12)
    assert rate[-1] < 0.5 * rate[0]


def test_the_docs_table_is_the_runs(record) -> None:
    """docs/experiments.md#caging against the run (as test_capture_approach_run's)."""
    metrics = record.meta["capture"]["metrics"]
    width = np.linalg.norm(record["frame_position"] - record["hand2_position"], axis=1)
    rate = np.rad2deg(np.linalg.norm(record["object_twist"][:, 3:], axis=1))
    expected = {
        "palms apart, start and end": [width[0], width[-1]],
        "outcome": [metrics["caged_for"]],
        "first touch": [metrics["first_contact"]],
        "contact: peak force, ‖∫F dt‖": [metrics["peak_contact_force"],
                                        metrics["strike_impulse"]],
        "box's rate, start and end": [rate[0], rate[-1]],
        "largest joint torque": [np.abs(record["torque_command"]).max(),
                                 metrics["peak_torque_ratio"], 10],
        "base rotation from the start, peak base rate": [metrics["base_attitude_change"],
                                                          metrics["peak_base_rate"]],
    }  # fmt: skip
    rows = docs_rows("| dual_cage | value |")
    assert_printed(rows, expected)
    assert metrics["outcome"] == "caged"  # the row "outcome" says caged
    (drift,) = rows["momentum drift (robot and box, every contact)"]
    assert metrics["momentum_drift"] < 10 * float(drift)  # the last bits vary by machine


def test_every_channel_has_its_unit_and_meaning(record) -> None:
    """The record's channels are all in the catalog (gjmctl.record_schema), so its table
    names each component with its unit."""
    assert set(record.channels) <= set(CATALOG)
    columns = record.to_pandas().columns
    assert "hand2_position[x] [m]" in columns and "contact_force[z] [N]" in columns


def test_the_scenes_momentum_is_kept_through_every_contact(record) -> None:
    """Robot and box exchange only internal forces: the scene's momentum is constant.

    Tolerance 1e-10 kg·m/s (kg·m²/s): the plant's tolerance is 1e-9 per coordinate per step
    on a momentum of about 0.3, and contact forces are internal (Σ Jᵀ F leaves P and L)."""
    for name in ("momentum_linear", "momentum_angular"):
        values = record[name]
        assert np.abs(values - values[0]).max() < 1e-10
    start = record["momentum_linear"][0]
    assert np.linalg.norm(start) == pytest.approx(4.096 * np.linalg.norm([0.05, 0.03, 0.02]))


@pytest.mark.parametrize(("moved", "seen"), [(RIGHT, LEFT), (LEFT, RIGHT)])
def test_moving_one_arm_moves_the_other_hand_as_its_gjm_says(moved, seen) -> None:
    """J*_seen θ̇ for θ̇ on the moved arm's joints only is the seen hand's twist under the
    zero-momentum motion (central differences, step 1e-5: error ~1e-10 plus rounding
    ~1e-11, tolerance 1e-8). Each hand's J* has columns for the other arm: moving either arm
    moves the base, and so both hands; the sum of the hands' transpose laws is the law of the
    stacked task [J*_L; J*_R]."""
    theta = np.asarray(SCENARIO.initial.theta)
    arm = slice(0, 6) if moved is LEFT else slice(6, 12)
    rates = np.zeros(12)
    rates[arm] = [0.3, -0.2, 0.5, 0.1, -0.4, 0.2]
    state = seen.state(theta, rates)
    step, model, data = 1e-5, seen.model, seen.model.createData()

    def placed(sign: float) -> pin.SE3:
        moved = pin.integrate(model, state.q, sign * step * state.v)
        pin.framesForwardKinematics(model, data, moved)
        return data.oMf[seen.frame_id].copy()

    after, before = placed(1.0), placed(-1.0)
    linear = (after.translation - before.translation) / (2 * step)
    angular = pin.log3(after.rotation @ before.rotation.T) / (2 * step)
    predicted = state.gjm @ rates
    assert np.linalg.norm(predicted) > 1e-3  # the coupling through the base is not small
    np.testing.assert_allclose(np.concatenate([linear, angular]), predicted, atol=1e-8)


@settings(max_examples=200, deadline=None)
@given(
    ends=st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6),
    along=st.floats(0.01, 0.99),
    across=st.floats(0.0, 0.98),
    angle=st.floats(0.0, 2 * np.pi),
    outside=st.sampled_from(["before", "after", "aside", "no"]),
)
def test_the_envelope_is_the_cylinder_between_the_hands(ends, along, across, angle, outside):
    """Points built inside the cylinder (axis between the hands, radius r) are caged; points
    built past either palm or farther than r from the axis are not (margins 1 % of r or L)."""
    left, right = np.asarray(ends[:3]), np.asarray(ends[3:]) + np.array([2.0, 0.0, 0.0])
    radius, length = 0.22, np.linalg.norm(right - left)
    axis = (right - left) / length
    normal = np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0])
    normal /= np.linalg.norm(normal)
    sideways = np.cos(angle) * normal + np.sin(angle) * np.cross(axis, normal)
    s = {"before": -along, "after": 1.0 + along}.get(outside, along) * length
    r = (1.02 + across if outside == "aside" else across) * radius
    assert inside(left, right, left + s * axis + r * sideways, radius) == (outside == "no")


SCENE = CaptureScene(LEFT, BOX)
CONTACT = CompliantContact(SCENE, TOHOKU, hands=("left_hand", "right_hand"))
START = LEFT.state(np.asarray(SCENARIO.initial.theta))
CUP = START.frame_pose


@settings(max_examples=150, deadline=None)
@example(where=[0.0, -0.06, 0.0], turn=[0.0, 0.0, 0.0], twist=[0.0] * 6)  # in the left cup
@given(
    where=st.lists(st.floats(-0.45, 0.45), min_size=3, max_size=3),
    turn=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
    twist=st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6),
)
def test_the_geometry_pass_measures_every_shape_as_coal_does(where, turn, twist):
    """Around the left cup, the one geometry pass gives each of the ten shapes coal's own
    distance to the box, placed from the joints by hand, to 1e-11 m (both searches stop at
    the contact's EXACT_TOLERANCE, 1e-12 m, for boxes; the placements are composed in another
    order). The hand pushes only where one overlaps."""
    placement = Pose(pin.exp3(np.asarray(turn)), CUP.position + np.asarray(where))
    box = BOX.state(placement, twist[:3], twist[3:])
    state = SCENE.state(gjmctl.plant.PlantState(START.q, START.v), box)
    _, force = CONTACT.joint_force(state.q, state.v)
    data = SCENE.model.createData()
    pin.forwardKinematics(SCENE.model, data, state.q)
    target = coal.Transform3s(placement.R, placement.p)
    gaps = []
    for pair, shape in enumerate(CONTACT.hand_shapes):
        hand = data.oMi[shape.joint] * shape.placement
        request = coal.DistanceRequest()
        request.gjk_tolerance = request.epa_tolerance = EXACT_TOLERANCE
        gap = coal.distance(
            shape.shape,
            coal.Transform3s(hand.rotation, hand.translation),
            CONTACT.target_shape,
            target,
            request,
            coal.DistanceResult(),
        )
        measured = CONTACT._geometry_data.distanceResults[pair].min_distance
        assert abs(measured - gap) < 1e-11
        gaps.append(gap)
    assert min(gaps) < 0.0 or not force.any()  # (an overlap that opens fast pushes none)
    if where == [0.0, -0.06, 0.0]:  # 6 cm along the tool axis: 2 cm into the palm
        assert force.any() and CONTACT.at(state.q, state.v).depth > 0.0


def test_a_box_faster_than_the_closing_hands_escapes_a_recorded_outcome() -> None:
    """At 0.4 m/s along +x the box leaves between the open cups before they close."""
    fast = SCENARIO.with_overrides({"capture.velocity": [0.4, 0.0, 0.0]})
    record = gjmctl.run(gjmctl.build(fast))
    metrics = record.meta["capture"]["metrics"]
    assert record.complete and metrics["outcome"] == "escaped" and not metrics["success"]
    assert metrics["caged_for"] == 0.0 and not record["caged"][-1, 0]
    assert any("in the hands' envelope for 0.00 s" in line for line in
               gjmctl.capture.capture_metrics(record).lines())  # fmt: skip


_CAGE = SCENARIO.text


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (('second_hand = "right_hand"\n', ""), "needs [capture] second_hand"),
        (("cage_radius = 0.22\n", ""), "needs [capture] cage_radius"),
        (
            (
                "[controller]",
                "[approach]\nlaw = 'transpose'\nkL = 1\nkA = 1\nKL = 1\nKA = 1\n\n[controller]",
            ),
            "no [approach]",
        ),
        (("[target]\n", "[target]\ntheta = [0.0]\n"), "remove [target] theta/position"),
        (("approach_time = 1.0\n", "approach_time = 1.0\npress = 0.01\n"), "remove press"),
        (('second_hand = "right_hand"', 'second_hand = "left_hand"'), "is the robot's controlled"),
        (('second_hand = "right_hand"', 'second_hand = "nope"'), "valid frame names"),
    ],
)
def test_a_bad_cage_is_refused_with_the_rule_named(change, message) -> None:
    text = _CAGE.replace(*change)
    assert text != _CAGE
    with pytest.raises(gjmctl.GjmctlError, match=message.replace("[", r"\[")):
        gjmctl.build(parse_scenario(text, Path("cage.toml")))


def test_cage_keys_outside_a_cage_are_refused() -> None:
    text = gjmctl.load_scenario("sixdof_capture").text.replace(
        "[capture]\n", "[capture]\ncage_width = 0.4\n"
    )
    with pytest.raises(ScenarioError, match="apply to a cage"):
        parse_scenario(text, Path("capture.toml"))


@settings(max_examples=12, deadline=None)
@given(
    key=st.sampled_from(["cage_width", "cage_radius", "second_hand", "approach_time"]),
    value=st.one_of(
        st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12), st.integers()
    ),
)
def test_any_cage_value_runs_to_an_outcome_or_is_refused_with_a_named_error(key, value):
    record = run_or_refused(SCENARIO, key, value)
    if record is not None:
        assert record.meta["capture"]["metrics"]["outcome"] in ("caged", "escaped")


@pytest.mark.slow
def test_the_command_line_runs_it_and_prints_the_cage(tmp_path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "gjmctl", "run", "dual_cage", "-o", str(tmp_path / "c.npz")],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "capture: success (caged)" in result.stdout
    assert "in the hands' envelope for 2.00 s after they closed" in result.stdout


@pytest.mark.slow
def test_the_playback_shows_the_cups_the_box_and_the_force(browser, record, tmp_path):  # noqa: F811
    page = export_html(record, tmp_path / "cage.html")
    _open(browser, page.as_uri())
    _hide_page_controls(browser)
    _pause(browser)
    _scrub(browser, 2.0)
    shot = _screenshot(browser)
    _set_visible(browser, "object", False)
    box = _changed(shot, _screenshot(browser))
    assert box.sum() > 200  # the 0.16 x 0.16 x 0.32 m box between the cups
    assert _hue_pixels(shot, box, OBJECT_HUE, 15.0) > 100  # in the object's colour
    _set_visible(browser, "object", True)
    _scrub(browser, 1.17)  # the largest contact force, 9.4 N, the box on a palm
    touching = _screenshot(browser)
    _set_visible(browser, "contact", False)
    force = _changed(touching, _screenshot(browser))
    assert force.sum() > 30 and _hue_pixels(touching, force, FORCE_HUE) > 15  # a magenta rod


@pytest.mark.slow
def test_the_cage_sweep_runs_on_real_workers(tmp_path) -> None:
    """Two points of tests/fixtures/cage_sweep.py on two Dask worker processes: at rest the
    box is caged; drifting at 0.5 m/s it leaves before the 1 s closing (the map's corners)."""
    from tests.fixtures.cage_sweep import grid

    fields = {**grid(), "capture.velocity": [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]],
              "capture.approach_time": [1.0], "capture.spin": [[1.0, 0.0, 5.0]]}  # fmt: skip
    table = gjmctl.sweep("dual_cage", fields, tmp_path / "cage", workers=2, progress=False)
    outcomes = {
        row["capture.velocity"][0]: gjmctl.load_run(tmp_path / "cage" / row["record"]).meta[
            "capture"
        ]["metrics"]["outcome"]
        for row in table
    }
    assert outcomes == {0.0: "caged", 0.5: "escaped"}
