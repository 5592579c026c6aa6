"""Joint limits: the plants do not enforce them, so a run that leaves them notes and warns, once
per joint (gjmctl.sim.limits)."""

from __future__ import annotations

import warnings

import pytest

from gjmctl.cli import main
from gjmctl.sim import load_scenario, run_scenario
from gjmctl.sim.limits import JointLimitWarning

#: planar_case1 with joint 3 at 6.2 rad, 0.08 rad below its 2π limit, turning at 5 rad/s.
NEAR_THE_LIMIT = {
    "initial.theta": [-0.8, 1.5, 6.2],
    "initial.theta_dot": [0.0, 0.0, 5.0],
    "simulation.duration": 0.1,
}


def test_a_run_that_leaves_a_limit_notes_it_and_warns_once_per_joint():
    scenario = load_scenario("planar_case1").with_overrides(NEAR_THE_LIMIT)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        record = run_scenario(scenario)
    limit_warnings = [w for w in caught if issubclass(w.category, JointLimitWarning)]
    joints = record.meta["joint_limits"]
    assert list(joints) == ["joint3"] and len(limit_warnings) == 1
    where = joints["joint3"]
    assert where["angle"] > where["upper"] == pytest.approx(6.283185307179586)
    assert 0.0 < where["time"] <= 0.1
    message = str(limit_warnings[0].message)
    assert "joint 'joint3' left its URDF limits" in message and "\n" not in message


def test_a_run_within_its_limits_notes_none():
    record = run_scenario("planar_case1", simulation__duration=0.05)
    assert record.meta["joint_limits"] == {}


def test_the_cli_prints_the_warning_as_one_line(tmp_path, capsys):
    text = load_scenario("planar_case1").with_overrides(NEAR_THE_LIMIT).to_toml()
    scenario = tmp_path / "near.toml"
    scenario.write_text(text)
    assert main(["run", str(scenario), "-q", "-o", str(tmp_path / "near.npz")]) == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if "joint3" in line]
    assert len(lines) == 1 and lines[0].startswith("gjmctl: warning: ")
