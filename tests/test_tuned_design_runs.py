"""Whole tuned designs, run (§tuned-design; docs/experiments.md#tuned-design).

The issue's targets, on the bundled arms mounted on robot A's base with robot A's gains
(tests/fixtures/arms/) and on ``sixdof_fast_wrist``: the written scenario, run again here
(not the design's own run), reaches 1 % of its initial position and orientation errors
within 20 s, with peak μ ≤ 1.6 and every commanded torque within the URDF's effort
limits, while the uniform scaling's run does not settle. Then each constraint a user can
ask for — kept blocks, a settling time, a damping ratio, a fixed or a chosen T — and the
figure of settling time against T; and, on the paper's own scenarios, a design never
slower than the uniform scaling or the scenario's gains. Every test here runs whole
designs (6 to 15 s of processor time each): all are marked slow.
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import gjmctl
from gjmctl.cli import main
from gjmctl.design import design_scenario, sampled_loop
from gjmctl.design.frozen import damping_ratios
from gjmctl.design.linear import JointGains
from gjmctl.design.tuned import tuned_suggestion
from gjmctl.design.verify import drift_grew
from gjmctl.sim.limits import JointLimitWarning

pytestmark = pytest.mark.slow

ARMS = Path(__file__).resolve().parent / "fixtures" / "arms"
#: The design margin's μ: 2m with m = 0.8, and the rounding a run's μ may show past it.
DESIGN_MU, MU_ROUNDING = 1.6, 1e-6
#: The issue's settling target: both errors within 1 % of their initial values, within 20 s.
FRACTION, WITHIN = 0.01, 20.0


def _scenario(case: str) -> gjmctl.Scenario:
    path = ARMS / f"{case}_paper_gains.toml"
    if path.is_file():
        return gjmctl.load_scenario(path)
    return gjmctl.load_scenario(case).with_overrides({"simulation.duration": WITHIN})


def _run(scenario: gjmctl.Scenario) -> gjmctl.RunRecord:
    with warnings.catch_warnings():
        warnings.simplefilter("error", JointLimitWarning)  # no joint may leave its limits
        return gjmctl.run(gjmctl.build(scenario))


def _reaches(record: gjmctl.RunRecord) -> float:
    """The time from which both errors stay within 1 % of their initial values [s]."""
    inside = np.ones(record.steps, dtype=bool)
    for channel in ("position_error", "orientation_error"):
        error = np.linalg.norm(record[channel], axis=1)
        inside &= error <= FRACTION * error[0]
    outside = np.flatnonzero(~inside)
    if outside.size and outside[-1] == record.steps - 1:
        return math.inf
    return float(record["time"][outside[-1] + 1]) if outside.size else 0.0


def _effort(scenario: gjmctl.Scenario) -> np.ndarray:
    robot = gjmctl.build(scenario).robot
    return np.asarray(robot.model.effortLimit[robot.model.nv - robot.n :], dtype=float)


def _check_targets(scenario: gjmctl.Scenario, nominal_drift: float) -> gjmctl.RunRecord:
    """The written scenario's run keeps the issue's targets (module doc); returns it."""
    record = _run(scenario)
    assert record.complete
    assert _reaches(record) <= WITHIN
    assert np.nanmax(record["damping_margin"]) <= DESIGN_MU * (1 + MU_ROUNDING)
    peak = np.abs(record["torque_command"]).max(axis=0)
    assert np.all(peak <= _effort(scenario))
    drift = max(np.abs(record["momentum_linear"]).max(), np.abs(record["momentum_angular"]).max())
    assert not drift_grew(drift, nominal_drift)  # the plant kept its accuracy
    return record


@pytest.mark.parametrize("case", ["ur5", "ur10", "panda", "kinova", "z1", "sixdof_fast_wrist"])
def test_a_tuned_arm_settles_in_20_s_within_the_margin_and_the_effort_limits(case):
    scenario = _scenario(case)
    with pytest.raises(gjmctl.DivergenceError):  # the problem: the scenario's gains diverge
        _run(scenario)
    result = design_scenario(scenario)
    suggestion = tuned_suggestion(result)
    assert suggestion.written == "tuned gains"
    assert not suggestion.uniform.settled  # one common scale: stable, and too slow
    record = _check_targets(suggestion.scenario, result.motion.momentum_drift)
    assert record.steps == suggestion.run.time.size  # the file runs as the design ran it


@pytest.mark.parametrize("name", ["sixdof_basic", "ur5_satellite"])
def test_on_the_papers_scenarios_the_design_is_no_slower_than_their_gains_or_the_scaling(name):
    # Both other candidates are run again here from the scenario and the design's κ.
    from gjmctl.design.scaling import scaled_gains
    from gjmctl.design.trials import trial

    scenario = gjmctl.load_scenario(name)
    suggestion = tuned_suggestion(design_scenario(scenario))
    own = trial(scenario)
    uniform = trial(scenario.with_overrides(scaled_gains(scenario.controller,
                                                         suggestion.uniform_scale)))  # fmt: skip
    written = trial(suggestion.scenario)
    assert written.settled and own.settled and uniform.settled
    assert written.settling_time <= own.settling_time
    assert written.settling_time <= uniform.settling_time
    assert written.keeps(0.8, _effort(scenario))


def test_kept_blocks_are_written_as_the_scenario_has_them(tmp_path, capsys):
    # A UR10 keeping robot A's k_L = 150 N/m: the rest chosen, the targets kept.
    source = ARMS / "ur10_paper_gains.toml"
    output = tmp_path / "kept.toml"
    assert main(["design", str(source), "--keep", "kL", "-q", "-o", str(output)]) == 0
    printed = capsys.readouterr().out
    assert "kept as the scenario's: kL" in printed and "bound by: " in printed
    written, scenario = gjmctl.load_scenario(output), gjmctl.load_scenario(source)
    assert written.controller.kL == scenario.controller.kL
    assert written.controller.KA != scenario.controller.KA  # the free blocks are chosen
    _check_targets(written, design_scenario(scenario).motion.momentum_drift)


def test_kept_blocks_that_alone_break_a_torque_limit_are_refused_naming_the_joint(tmp_path, capsys):
    # A Kinova keeping k_L = k_A = 150: the saturated orientation error alone asks 33 N·m of
    # joint 4, whose motor gives 20 N·m.
    source = ARMS / "kinova_paper_gains.toml"
    output = tmp_path / "kept.toml"
    assert main(["design", str(source), "--keep", "kL,kA", "-q", "-o", str(output)]) == 2
    error = capsys.readouterr().err
    assert "torque limit of j2s6s200_joint_4 (20 N·m)" in error and error.count("\n") == 1
    assert not output.exists()


def test_a_settling_time_asked_is_reached_just_within_it(tmp_path, capsys):
    output = tmp_path / "slower.toml"
    assert main(["design", "ur5_satellite", "--settle", "3", "-q", "-o", str(output)]) == 0
    assert "bound by: the settling time asked (3 s)" in capsys.readouterr().out
    record = _run(gjmctl.load_scenario(output))
    from gjmctl.design.trials import settling_time

    assert 0.95 * 3.0 <= settling_time(record) <= 3.0  # SETTLE_TOLERANCE: within 5 % below
    assert np.nanmax(record["damping_margin"]) <= DESIGN_MU * (1 + MU_ROUNDING)


def test_a_damping_ratio_asked_holds_at_every_frozen_configuration_of_the_run():
    # ζ of every mode of the sampled loop (eigenvalues of sampled_loop, not the search's
    # batched ones) at 24 configurations of the written run; the search holds it on the
    # configurations it searched, these are the run's: 2 % of slack.
    scenario = gjmctl.load_scenario("ur5_satellite")
    asked = 0.7
    suggestion = tuned_suggestion(design_scenario(scenario), damping_ratio=asked)
    assert suggestion.written == "tuned gains" and any(
        "damping ratio" in b for b in suggestion.binds
    )
    setup = gjmctl.build(suggestion.scenario)
    law, robot = setup.controller, setup.robot
    record = _run(suggestion.scenario)
    ratios = []
    for q in record["q"][:: record.steps // 24]:
        state = robot.state_at(q)
        gains = JointGains(state.gjm.T @ law.task_gains(law.gains).stiffness @ state.gjm,
                           state.gjm.T @ law.task_gains(law.gains).damping @ state.gjm)  # fmt: skip
        values = np.linalg.eigvals(sampled_loop(state.reduced_inertia, gains, 0.01).matrix)
        ratios.append(damping_ratios(values[None, :])[0])
    assert min(ratios) >= 0.98 * asked


def test_a_fixed_period_is_designed_at_that_period():
    # T fixed at 5 ms (half the scenario's): the gains are chosen at 5 ms, and keep the targets.
    source = gjmctl.load_scenario(ARMS / "ur5_paper_gains.toml")
    scenario = source.with_overrides({"simulation.period": 0.005})
    result = design_scenario(scenario)
    suggestion = tuned_suggestion(result)
    assert suggestion.period == 0.005 and suggestion.written == "tuned gains"
    _check_targets(suggestion.scenario, result.motion.momentum_drift)


def test_a_chosen_period_and_the_tradeoff_figure(tmp_path, capsys):
    # ur5_satellite over T = 2.5 … 40 ms: the T written is the largest whose tuned gains settle
    # within 10 % of the fastest (as printed), and the figure is written.
    output, figure = tmp_path / "chosen.toml", tmp_path / "tradeoff.png"
    arguments = ["design", "ur5_satellite", "--choose-period", "--tradeoff", str(figure)]
    assert main([*arguments, "-q", "-o", str(output)]) == 0
    printed = capsys.readouterr().out
    rows = re.findall(r"T = ([0-9.e-]+) s: tuned (?:in ([0-9.]+) s|not within)", printed)
    assert len(rows) == 5
    periods = [float(period) for period, _ in rows]
    times = [float(time) if time else math.inf for _, time in rows]
    fastest = min(times)
    expected = max(p for p, t in zip(periods, times, strict=True) if t <= 1.1 * fastest)
    assert gjmctl.load_scenario(output).simulation.period == pytest.approx(expected)
    assert figure.stat().st_size > 20_000
    assert "<- written" in printed and "trade-off figure" in printed
