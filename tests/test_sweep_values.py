"""The sweep value language (gjmctl/sim/values.py): fields, parsing, types, random forms."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
from test_sweep import SHORT

import gjmctl
from gjmctl.sweep import SweepError, expand, field_kind, parse_values, point_id, sweep


@pytest.fixture(scope="module")
def short_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("scenarios") / "short.toml"
    path.write_text(SHORT)
    return path


def test_unknown_field_lists_the_valid_ones(short_file, tmp_path: Path) -> None:
    with pytest.raises(gjmctl.UnknownNameError, match=r"controller\.kp") as caught:
        sweep(short_file, {"controller.kp": "1,2"}, tmp_path, progress=False)
    assert "controller.kL" in caught.value.valid
    assert "initial.theta" in str(caught.value)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("random", "sample count"),
        ("random:x", "sample count"),
        ("random:0", "sample count"),
        ("random:5:seed=one", "not an integer"),
        ("random:5:sed=1", "unknown option"),
        ("random:5:seed", "unknown option"),
        ("random:5:seed=1:seed=2", "twice"),
        ("random:5:low=1:high=0", "low < high"),
        ("random:5:spread=0.1:low=0", "not both"),
    ],
)
def test_bad_random_form(short_file, tmp_path: Path, text: str, match: str) -> None:
    with pytest.raises(SweepError, match=match):
        sweep(short_file, {"initial.theta": text}, tmp_path, progress=False)


@pytest.mark.parametrize(
    ("field", "text", "match"),
    [
        ("controller.kL", "1e4,,2e4", "empty value"),
        ("controller.kL", "__import__('os')", "cannot read"),
        ("controller.kL", "[1,2", "unbalanced"),
        ("initial.theta", "1,2", "wrong type"),
        ("controller.kL", "fast", "wrong type"),
        ("controller.law", "pid", "valid values"),
        ("robot.model", "random:3", "numeric fields only"),
    ],
)
def test_bad_values(short_file, field: str, text: str, match: str) -> None:
    scenario = gjmctl.load_scenario(short_file)
    with pytest.raises(SweepError, match=match):
        expand(scenario, {field: text})


def test_values_are_parsed_as_data(short_file) -> None:
    scenario = gjmctl.load_scenario(short_file)
    assert parse_values(scenario, "controller.kL", "1e4, 5e4,100000") == [1e4, 5e4, 1e5]
    assert parse_values(scenario, "initial.theta", "[0,0,0],[0.1, 0.2, 0.3]") == [
        [0.0, 0.0, 0.0],
        [0.1, 0.2, 0.3],
    ]
    assert parse_values(scenario, "controller.law", "transpose,inverse") == ["transpose", "inverse"]
    uniform = parse_values(scenario, "initial.theta", "random:50:seed=1")
    assert uniform == parse_values(scenario, "initial.theta", "random:50:seed=1")
    assert uniform != parse_values(scenario, "initial.theta", "random:50:seed=2")
    samples = np.array(uniform)
    assert samples.shape == (50, 3)
    assert np.abs(samples).max() <= np.pi and np.abs(samples).max() > 2.5
    around = np.array(parse_values(scenario, "initial.theta", "random:50:seed=1:spread=0.05"))
    assert np.abs(around - [-0.8, 1.5, 0.8]).max() <= 0.05
    gains = parse_values(scenario, "controller.kL", "random:20:low=1e4:high=2e4")
    assert all(isinstance(gain, float) and 1e4 <= gain <= 2e4 for gain in gains)
    assert len(parse_values(scenario, "initial.theta_dot", "random:2:low=-0.1:high=0.1")[0]) == 3
    grid = expand(scenario, {"controller.kL": "1,2,3", "initial.theta": "random:4"})
    assert len(grid) == 12 and len({point.id for point in grid}) == 12
    swapped = expand(scenario, {"initial.theta": "random:4", "controller.kL": "1,2,3"})
    assert {point.id for point in swapped} == {point.id for point in grid}


# --- field types --------------------------------------------------------------------------------


def test_integer_field_stays_int() -> None:
    scenario = gjmctl.load_scenario("coop_basic")  # expanded only: no cooperative run here
    points = expand(scenario, {"coop.robots": "2,3"})
    assert [point.parameters["coop.robots"] for point in points] == [2, 3]
    assert all(type(point.parameters["coop.robots"]) is int for point in points)
    assert [point.overrides for point in points] == [{"coop__robots": 2}, {"coop__robots": 3}]
    given = expand(scenario, {"coop.robots": [2.0, np.int64(3)], "coop.object_mass": 4})
    assert [point.parameters for point in given] == [
        {"coop.robots": 2, "coop.object_mass": 4.0},
        {"coop.robots": 3, "coop.object_mass": 4.0},
    ]
    assert type(given[0].parameters["coop.object_mass"]) is float
    assert field_kind("coop.robots").integer and not field_kind("controller.kL").integer


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("2.5", r"coop\.robots = 2\.5: expected a whole number"),
        ([2, 3.5], r"coop\.robots = 3\.5: expected a whole number"),
        ("nan", r"coop\.robots = nan: expected a whole number"),
        ("random:3", r"coop\.robots takes whole numbers"),
        ("[2,3]", r"coop\.robots = \[2\.0, 3\.0\] has the wrong type"),
        ("two", "wrong type"),
    ],
)
def test_integer_field_rejects_other_values(spec, match: str) -> None:
    with pytest.raises(SweepError, match=match):
        expand(gjmctl.load_scenario("coop_basic"), {"coop.robots": spec})


def test_number_fields_hash_as_floats(short_file) -> None:
    # Sweep folders written before fields kept their types hold these ids: a
    # number of a float field is a float whether written 1e4 or 10000.
    scenario = gjmctl.load_scenario(short_file)
    written = [expand(scenario, {"controller.kL": text}) for text in ("1e4", "10000", [10000])]
    assert len({points[0].id for points in written}) == 1
    (point,) = written[0]
    assert point.parameters == {"controller.kL": 1e4}
    text_hash = hashlib.sha256(scenario.text.encode()).hexdigest()
    assert point.id == point_id({"controller.kL": 10000.0}, text_hash)
