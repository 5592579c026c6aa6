"""The command line, run as a user runs it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from gjmctl.cli import main


def run_cli(*arguments: str) -> subprocess.CompletedProcess:
    """Run ``python -m gjmctl ARGUMENTS`` in a fresh process."""
    return subprocess.run(
        [sys.executable, "-m", "gjmctl", *arguments], capture_output=True, text=True, check=False
    )


def test_info_prints_bodies_joints_frame_and_matrices():
    result = run_cli("info", "sixdof")
    assert result.returncode == 0, result.stderr
    for expected in (
        "base",
        "2000.000 kg",
        "joint6",
        "controlled frame end_effector",
        "GJM J*",
        "H*",
    ):
        assert expected in result.stdout
    assert "total mass 2125.000 kg" in result.stdout


def test_info_on_a_planar_model_shows_a_three_row_gjm(capsys):
    assert main(["info", "planar3"]) == 0
    output = capsys.readouterr().out
    assert "planar task" in output
    gjm_block = output.split("GJM J* at θ = 0:\n")[1].split("reduced inertia")[0]
    assert gjm_block.count("[") == 4  # outer bracket + three rows


def test_a_user_mistake_is_one_line_with_exit_status_2():
    result = run_cli("info", "sixdoff")
    assert result.returncode == 2
    assert result.stderr.strip() == (
        "gjmctl: error: unknown model 'sixdoff' in the bundled models; "
        "did you mean 'sixdof'? (valid model names: dualarm, planar3, planar3_arm, sixdof, "
        "sixdof_gripper, sixdof_hand)"
    )
    assert "Traceback" not in result.stderr


def test_scenarios_lists_every_bundled_scenario_with_its_description():
    result = run_cli("scenarios")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert any(line.startswith("sixdof_basic ") and "Fig. 3" in line for line in lines)
    assert any(line.startswith("planar_tracking_velocity ") for line in lines)


def test_run_writes_the_record_and_prints_a_summary(tmp_path):
    output = tmp_path / "run.npz"
    result = run_cli("run", "planar_case1", "-o", str(output))
    assert result.returncode == 0, result.stderr
    assert "planar_case1: complete" in result.stdout
    assert "final |e_L|" in result.stdout and "x real time" in result.stdout
    assert "step" in result.stderr  # the progress bar
    from gjmctl.record import load_run

    record = load_run(output)
    assert record.complete and record.steps == 1501
    assert "route:" not in result.stdout  # the compiled period ran: nothing to explain


def test_run_says_why_it_took_the_python_step(tmp_path):
    scenario = tmp_path / "short_dispersed.toml"
    text = (Path(__file__).parents[1] / "scenarios" / "sixdof_dispersed.toml").read_text()
    assert text.count("\nduration = 10.0\n") == 1
    scenario.write_text(text.replace("\nduration = 10.0\n", "\nduration = 0.2\n"))
    result = run_cli("run", str(scenario), "-q", "-o", str(tmp_path / "run.npz"))
    assert result.returncode == 0, result.stderr
    assert "route: the loop's Python step (the plant's model is not the controller's" in (
        result.stdout
    )


def test_a_diverging_run_exits_1_and_keeps_the_partial_record(tmp_path):
    output = tmp_path / "fast.npz"
    result = run_cli("run", "sixdof_fast_wrist", "-o", str(output), "-q")
    assert result.returncode == 1
    assert "diverged at t = 0.160 s" in result.stderr and str(output) in result.stderr
    from gjmctl.record import load_run

    assert not load_run(output).complete
