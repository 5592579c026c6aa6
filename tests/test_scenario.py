"""Scenario files: the bundled ones load, and every kind of bad input is named."""

from __future__ import annotations

import dataclasses

import pytest

import gjmctl
from gjmctl.exceptions import ScenarioError
from gjmctl.sim import build
from gjmctl.sim.spec import bundled_scenarios, load_scenario, parse_scenario
from tests.conftest import SIXDOF_SCENARIO

MINIMAL = SIXDOF_SCENARIO


def write(tmp_path, text):
    path = tmp_path / "case.toml"
    path.write_text(text)
    return path


def test_every_bundled_scenario_loads_and_builds():
    names = bundled_scenarios()
    assert {"sixdof_basic", "sixdof_fast_wrist"} <= set(names)
    for name in names:
        setup = build(load_scenario(name))
        assert setup.period > 0 and setup.duration > 0


def test_unknown_key_names_the_file_the_key_and_the_valid_keys(tmp_path):
    path = write(tmp_path, MINIMAL.replace("kL = 150.0", "kl = 150.0"))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert str(path) in message and "'kl'" in message and "[controller]" in message
    assert "valid keys: law, kL, kA, KL, KA" in message


def test_unknown_section(tmp_path):
    with pytest.raises(ScenarioError, match=r"unknown section \[plant\]; valid sections: robot"):
        load_scenario(write(tmp_path, MINIMAL + "[plant]\nx = 1\n"))


def test_wrong_type(tmp_path):
    with pytest.raises(
        ScenarioError, match=r"period = '0.01' has the wrong type; expected the control"
    ):
        load_scenario(write(tmp_path, MINIMAL.replace("period = 0.01", 'period = "0.01"')))


def test_missing_required_key_and_bad_choice(tmp_path):
    with pytest.raises(ScenarioError, match=r"\[simulation\] is missing 'duration'"):
        parse_scenario(MINIMAL.replace("duration = 1.0", ""))
    with pytest.raises(ScenarioError, match="valid values: transpose, tracking, inverse"):
        parse_scenario(MINIMAL.replace('law = "transpose"', 'law = "pid"'))


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("kL = 150.0", "kL = -150.0", "kL"),
        (
            "KL = [300.0, 150.0, 600.0]",
            "KL = [[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
            "KL",
        ),
        ("KA = [10.0, 10.0, 50.0]", "KA = [10.0, -10.0, 50.0]", "KA"),
    ],
)
def test_bad_gains_are_named_with_the_file(tmp_path, old, new, message):
    path = write(tmp_path, MINIMAL.replace(old, new))
    with pytest.raises(gjmctl.GjmctlError, match=message) as caught:
        build(load_scenario(path))
    assert str(path) in str(caught.value)


def test_rate_period_must_divide_the_period(tmp_path):
    text = MINIMAL.replace(
        "duration = 1.0", 'duration = 1.0\nplant = "velocity_servo"\nrate_period = 0.003'
    )
    with pytest.raises(gjmctl.GjmctlError, match="must divide period"):
        build(load_scenario(write(tmp_path, text)))


def test_unknown_bundled_scenario_lists_them():
    with pytest.raises(gjmctl.UnknownNameError, match="sixdof_basic"):
        load_scenario("sixdof_basik")


def test_not_toml(tmp_path):
    with pytest.raises(ScenarioError, match="is not valid TOML"):
        load_scenario(write(tmp_path, "[robot\n"))


def test_overrides_round_trip_inline_tables():
    """Overriding one key keeps every other value, inline tables (coop faults) included."""
    scenario = load_scenario("coop_singular")
    changed = scenario.with_overrides({"simulation.duration": 3.0})
    assert changed.simulation.duration == 3.0
    assert changed.coop == scenario.coop
    assert changed.coop.faults  # the inline tables survived
    before, after = scenario.to_dict(), changed.to_dict()
    assert {k: v for k, v in after.items() if k != "simulation"} == {
        k: v for k, v in before.items() if k != "simulation"
    }
    # The record keeps the new text; it parses back to the same spec.
    assert parse_scenario(changed.text).to_dict() == {**after, "name": changed.name}


@pytest.mark.parametrize("name", sorted(bundled_scenarios()))
def test_spec_round_trips_through_toml(name):
    """Every bundled scenario -> TOML (tomli-w) -> spec gives the same spec."""
    scenario = load_scenario(name)
    again = parse_scenario(scenario.to_toml(), scenario.path)
    assert again.to_dict() == scenario.to_dict()
    assert dataclasses.replace(again, text="") == dataclasses.replace(scenario, text="")


def test_numpy_values_are_overrides_like_lists_and_numbers():
    """Arrays and NumPy scalars (what a user computes with) override as lists and numbers."""
    import numpy as np

    scenario = parse_scenario(MINIMAL)
    with_numpy = scenario.with_overrides(
        {"controller.KL": np.array([300.0, 150.0, 600.0]), "controller.kL": np.float64(120.0)}
    )
    with_python = scenario.with_overrides(
        {"controller.KL": [300.0, 150.0, 600.0], "controller.kL": 120.0}
    )
    assert with_numpy == with_python
    matrix = scenario.with_overrides({"controller.KL": 300.0 * np.eye(3)})
    assert matrix == scenario.with_overrides({"controller.KL": (300.0 * np.eye(3)).tolist()})
