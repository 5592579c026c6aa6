"""README stays true: its Quick start matches .ci/run, it names every bundled scenario, and its
Python examples — and those of docs/guide.md, the rest of the manual — run as written."""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from gjmctl.sim.spec import bundled_scenarios

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
GUIDE = (ROOT / "docs" / "guide.md").read_text()


def quick_start_commands() -> list[str]:
    section = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```bash\n(.+?)\n```", section)


def test_quick_start_has_the_main_job_and_the_test_command():
    main_job, tests = quick_start_commands()
    assert main_job == "python -m pip install -e . && gjmctl run sixdof_basic"
    assert tests in (ROOT / ".ci" / "run").read_text()


def test_every_bundled_scenario_is_in_the_readme():
    for name in bundled_scenarios():
        base = re.sub(r"\d+$", "", name)  # planar_case1..3 appear as one row
        assert f"`{name}`" in README or f"`{base}" in README, name


PYTHON_EXAMPLES = [
    *re.findall(r"```python\n(.+?)\n```", README, flags=re.DOTALL),
    *re.findall(r"```python\n(.+?)\n```", GUIDE, flags=re.DOTALL),
]


def test_the_manual_has_its_eleven_python_examples():
    assert len(PYTHON_EXAMPLES) == 11
    assert len(README.splitlines()) <= 250  # the README introduces; docs/guide.md has the rest


@pytest.mark.parametrize("index", range(len(PYTHON_EXAMPLES)))
def test_a_readme_python_example_runs_as_written(index, tmp_path, monkeypatch):
    """Each ```python block, executed as a script (``__name__ == "__main__"``) in a fresh folder.

    Measured: the core example < 1 s, the run example (40 s + 80 s of sixdof_basic) ≈ 4 s, the
    60-point sweep on 2 workers ≈ 20 s.
    """
    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__main__"}
    exec(
        compile(PYTHON_EXAMPLES[index], f"README.md python example {index + 1}", "exec"), namespace
    )
    if index == 0:  # the core quantities
        assert namespace["J"].shape == (6, 6) and namespace["H"].shape == (6, 6)
        assert namespace["ur5"].n == 6
    elif index == 1:  # a run, saved and loaded back, and a longer one
        assert namespace["record"].complete and (tmp_path / "basic.npz").is_file()
        assert namespace["longer"]["time"][-1] == pytest.approx(80.0)
    elif index == 2:  # the user's joint PD through the same loop, saved, plotted, played back
        record = namespace["record"]
        assert record.complete and record.meta["controller"] == "JointPD"
        # Critically damped at ω = 1 rad/s for 20 s, D varying with θ: measured 2.1e-4 rad.
        assert np.abs(record["q"][-1][7:] - namespace["pd"].goal).max() < 1e-3
        assert np.isnan(record["damping_margin"]).all()  # the PD states no μ
        assert namespace["summary"].momentum_drift < 1e-8  # the plant, not the law, keeps it
        assert (tmp_path / "pd.npz").is_file() and (tmp_path / "pd.html").is_file()
        assert "meshcat" in (tmp_path / "pd.html").read_text().lower()
    elif "CompiledLaw" in PYTHON_EXAMPLES[index]:  # law (18) from (q, v) in one call
        robot, q, v, target = (namespace[name] for name in ("robot", "q", "v", "target"))
        expected = namespace["law"].command(robot.state_from_qv(q, v), target).torque
        np.testing.assert_allclose(namespace["torque"], expected, rtol=0, atol=1e-12 * 100)
        assert np.abs(expected).max() > 1.0  # the target is away: a real torque, not zeros
    elif "route_reason" in PYTHON_EXAMPLES[index]:  # which route a run took, and why
        assert namespace["record"].meta["route"] == "python"
        assert "dispersed plant" in namespace["record"].meta["route_reason"]
        assert namespace["reference"].meta["route"] == "python"
    elif "tuned_suggestion" in PYTHON_EXAMPLES[index]:  # gains chosen, beside the scaling
        suggestion = namespace["suggestion"]
        assert suggestion.written == "tuned gains"
        assert suggestion.run.settling_time < suggestion.uniform.settling_time
        assert suggestion.run.keeps(0.8, suggestion.limits)
    elif "design_scenario" in PYTHON_EXAMPLES[index]:  # the design, its suggestion written, run
        assert namespace["design"].bound == "damping margin"
        assert namespace["design"].suggested.scale == pytest.approx(0.576, abs=1e-3)
        # The 1000 N·m motors are far from its torques (44 N·m): the margin binds.
        assert namespace["suggestion"].bound == "damping margin"
        assert namespace["suggestion"].scale == namespace["design"].suggested.scale
        assert namespace["record"].complete and (tmp_path / "designed.toml").is_file()
    elif "plot_rates_inside_periods" in PYTHON_EXAMPLES[index]:  # Fig. 8(b) from records
        assert namespace["held"]["dense_theta_dot"].shape[1:] == (20, 3)  # 20 samples a period
        assert (tmp_path / "docs" / "img" / "rates_inside_periods.png").is_file()
    elif "close_grasp" in PYTHON_EXAMPLES[index]:  # the capture: grasp, then law (18) holds it
        run = namespace["run"]
        assert namespace["grasp"].energy_lost == pytest.approx(0.544, abs=5e-4)  # as printed
        assert run.detumbled_at(np.deg2rad(0.1)) == pytest.approx(4.42, abs=0.005)
        assert np.rad2deg(run.base_rotation[-1]) == pytest.approx(6.3, abs=0.05)
    elif "team_capture" in PYTHON_EXAMPLES[index]:  # a team's grasp closed on the move
        run = namespace["run"]
        assert run.outcome == "grasped" and run.grasp_time == pytest.approx(1.22)
        assert run.closure.energy_lost == pytest.approx(4.4e-4, abs=5e-6)  # as printed
        assert namespace["rate"] == pytest.approx(1.9e-6, abs=5e-8)  # still (as printed)
    else:  # the sweep: 3 gains × 20 random starts, and its figure
        table = namespace["table"]
        assert len(table) == 60 and all(row["status"] == "done" for row in table)
        assert len(namespace["times"]) == 60 and (tmp_path / "gains.png").is_file()
