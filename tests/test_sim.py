"""The one pipeline: the typed spec at the boundary, systems of differing robots, user laws."""

from __future__ import annotations

import numpy as np
import pytest

import gjmctl
from gjmctl.descriptions import bundled_dir
from gjmctl.exceptions import ScenarioError
from gjmctl.sim.spec import field_type, fields, load_scenario


def test_no_law_takes_kp_so_the_spec_rejects_it():
    with pytest.raises(ScenarioError, match="unknown key 'Kp' in \\[controller\\]"):
        gjmctl.run_scenario("sixdof_basic", controller__Kp=1.0)


def test_gains_of_another_law_are_rejected_before_building():
    with pytest.raises(ScenarioError, match=r"do not apply to law = 'transpose'.*takes: kL"):
        gjmctl.run_scenario("sixdof_basic", controller__alphaL=1.0)


@pytest.mark.parametrize("value", [0.0, -0.01, float("nan"), float("inf")])
def test_times_must_be_positive_and_finite(value):
    with pytest.raises(ScenarioError, match="period"):
        gjmctl.run_scenario("sixdof_basic", simulation__period=value)


def test_override_of_an_unknown_section_lists_the_sections():
    with pytest.raises(ScenarioError, match="valid sections: robot, initial"):
        load_scenario("sixdof_basic").with_overrides({"plant.period": 1.0})


def test_field_types_come_from_the_spec():
    assert field_type("coop.robots") is int
    assert field_type("simulation.period") is float
    assert field_type("controller.law") is str
    assert "coop.models" in fields() and "controller.Kp" not in fields()
    with pytest.raises(gjmctl.UnknownNameError, match=r"simulation\.period"):
        field_type("simulation.periode")


def test_a_user_controller_replaces_a_single_robots_law_only():
    class Zero(gjmctl.Controller):
        def command(self, state, target):
            return gjmctl.ControlOutput(np.zeros_like(state.theta))

    record = gjmctl.run_scenario("sixdof_basic", controller=Zero(), simulation__duration=0.1)
    assert np.all(record["torque_command"] == 0.0)
    # The loop computes the recorded pose error itself: e_L = p_T − p_E at every step.
    np.testing.assert_allclose(
        record["position_error"], record["target_position"] - record["frame_position"], atol=0
    )
    with pytest.raises(ScenarioError, match="one distributed law per robot"):
        gjmctl.run_scenario("coop_basic", controller=Zero())


def _short(name, **overrides):
    return gjmctl.run_scenario(name, simulation__duration=0.3, **overrides)


def test_coop_models_of_one_robot_reproduce_the_copies():
    copies = _short("coop_basic")
    named = _short("coop_basic", coop__models=["planar3_arm"] * 3)
    for channel in copies.channels:
        np.testing.assert_array_equal(named[channel], copies[channel], err_msg=channel)


def test_coop_robots_may_differ(tmp_path):
    """A heavier second robot (links 1.6× the mass): the tree, laws and record follow it."""
    urdf = (bundled_dir("urdf") / "planar3_arm.urdf").read_text()
    heavy = tmp_path / "heavy_arm.urdf"
    heavy.write_text(urdf.replace('<mass value="50"/>', '<mass value="80"/>'))
    copies = _short("coop_basic")
    mixed = _short("coop_basic", coop__models=["planar3_arm", str(heavy), "planar3_arm"])
    robots = mixed.meta["robots"]
    assert robots[0]["model_sha256"] != robots[1]["model_sha256"] == robots[1]["model_sha256"]
    assert robots[0]["model_sha256"] == robots[2]["model_sha256"]
    # The heavier robot changes the motion, and momentum is still conserved (rounding: 1e-8).
    assert np.abs(mixed["theta_dot"] - copies["theta_dot"]).max() > 1e-6
    momentum = np.concatenate([mixed["momentum_linear"], mixed["momentum_angular"]], axis=1)
    assert np.abs(momentum).max() < 1e-8


def test_coop_models_must_match_the_robot_count_and_the_angles():
    with pytest.raises(ScenarioError, match="names 2 models for robots = 3"):
        gjmctl.run_scenario("coop_basic", coop__models=["planar3_arm"] * 2)
    with pytest.raises(ScenarioError, match=r"robot 1 .* has 3 joints"):
        gjmctl.run_scenario("coop_basic", coop__thetas=[[0.1, 0.2, 0.3], [0.1], [0.1, 0.2, 0.3]])
