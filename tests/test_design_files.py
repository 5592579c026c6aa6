"""Design files that hold what they advise (gjmctl/design/suggest.py and verify.py).

What ``gjmctl design`` writes is checked by running it: the for-all scale of
``--dispersion`` (and the worst sample's plant μ under it), the delay it was designed
for, torques within the model's effort limits and ``[digital] torque_limit`` on a
two-link arm whose margin alone would ask for six times its motors' torque, model
paths that still lead to the URDF from the written file's folder, progress on the
long work (quiet in Python and with ``-q``), and the gain scale printed as ×κ
(docs/experiments.md#design).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import gjmctl
from gjmctl.cli import main
from gjmctl.cli.design import suggestion_lines
from gjmctl.design import checked_suggestion, design_scenario, sampled_spectral_radius
from gjmctl.design.delay_region import delay_region
from gjmctl.design.dispersed import design_dispersed
from gjmctl.design.growth import oscillation_growth
from gjmctl.design.suggest import relocated
from gjmctl.design.verify import DRIFT_GROWTH, TORQUE_TOLERANCE, measure
from gjmctl.sim.spec import parse_scenario
from gjmctl.summary import summarize

FIXTURES = Path(__file__).resolve().parent / "fixtures"
#: The two-link arm's scenario; it names its URDF as "urdf/twolink.urdf" (effort 100 N·m).
TWOLINK = FIXTURES / "twolink.toml"
EFFORT = 100.0


def _twolink_copy(folder: Path) -> Path:
    """The two-link scenario and its URDF copied into ``folder`` (the relative path kept)."""
    (folder / "urdf").mkdir(parents=True)
    shutil.copy(FIXTURES / "urdf" / "twolink.urdf", folder / "urdf" / "twolink.urdf")
    return Path(shutil.copy(TWOLINK, folder / "twolink.toml"))


def _gain_scale(scenario: gjmctl.Scenario, source: gjmctl.Scenario) -> float:
    """κ of a written scenario: its dampings over the source's (K → κK)."""
    scales = np.asarray(scenario.controller.KL) / np.asarray(source.controller.KL)
    assert np.ptp(scales) < 1e-12 * scales[0]  # one common scale
    assert scenario.controller.kL == pytest.approx(source.controller.kL * scales[0] ** 2)
    return float(scales[0])


def test_the_dispersion_file_holds_the_for_all_scale_and_keeps_the_margin_on_the_worst(
    tmp_path, capsys
):
    # sixdof_dispersed from seed 8: N = 2 samples seeds 8 and 9, the worst of the first 20 (9);
    # 8 s hold μ's peak (2.3 s in).
    source = gjmctl.load_scenario("sixdof_dispersed").with_overrides({"dispersion.seed": 8})
    scenario, output = tmp_path / "dispersed8.toml", tmp_path / "dispersed.toml"
    scenario.write_text(source.to_toml())
    arguments = [str(scenario), "--dispersion", "2", "--duration", "8", "-q"]
    assert main(["design", *arguments, "-o", str(output)]) == 0
    printed = capsys.readouterr().out
    written = gjmctl.load_scenario(output)
    scale = _gain_scale(written, source)
    # The same worst model and motion in Python: the for-all κ to rounding, not the nominal one.
    worst = design_dispersed(source, seeds=(9,), duration=8.0)
    assert scale == pytest.approx(worst.suggested.scale, rel=1e-12)  # measured 1.037
    assert scale < 0.85 * worst.nominal.design.suggested.scale  # nominal 1.277
    assert f"suggested for all, margin 0.8: T 0.01037 s or gains ×{scale:.4g}" in printed
    assert written.dispersion == source.dispersion  # the file runs on a dispersed plant
    assert "for all 2 sampled models (worst: seed 9)" in written.description
    # Its run on the worst plant: plant μ at most 2m = 1.6, to 1 % (measured 1.6039, +0.25 %):
    # the design reads μ along the nominal motion, the record along the plant's own.
    record = gjmctl.run_scenario(written, dispersion__seed=9, simulation__duration=8.0)
    assert record.complete
    assert np.nanmax(record["plant_damping_margin"]) <= 1.6 * 1.01


def test_the_delay_designed_for_is_written_and_the_file_runs_inside_its_bound(tmp_path, capsys):
    output = tmp_path / "delayed.toml"
    arguments = ["sixdof_basic", "--delay", "1", "--change", "period", "--duration", "4"]
    assert main(["design", *arguments, "-o", str(output)]) == 0
    assert "delay 1 T" in capsys.readouterr().out
    written = gjmctl.load_scenario(output)
    assert written.digital.delay == 1.0  # [digital] delay, in periods T like the design's
    design = design_scenario("sixdof_basic", delay=1.0, duration=4.0).design
    assert written.simulation.period == pytest.approx(design.suggested.period, rel=1e-12)
    record = gjmctl.run_scenario(written, simulation__duration=4.0)
    assert record.complete and not oscillation_growth(record).growing
    # μ at 0.8 of the delayed boundary: 0.8 μ_max T_max/T (measured 0.79405 against 0.79400;
    # 1 %: the run at the new T moves a little differently from the run read).
    peak = np.nanmax(record["damping_margin"])
    assert peak <= 0.8 * design.peak_damping_margin * design.by_radius.period / 0.01 * 1.01
    # The delayed sampled loop at the file's T is stable along the file's own run (measured
    # ρ ≤ 0.9983: the stiffness modes sit near 1 at any T, so no margin is asked of ρ).
    setup = gjmctl.build(written)
    for q in record["q"][:: len(record["q"]) // 20]:
        state = setup.robot.state_at(q)
        assert sampled_spectral_radius(state, setup.controller, written.simulation.period, 1.0) < 1


def test_the_gains_stop_at_the_effort_limit_and_say_so(tmp_path, capsys):
    output = tmp_path / "twolink_designed.toml"
    assert main(["design", str(TWOLINK), "-o", str(output)]) == 0
    printed = capsys.readouterr().out
    assert "bound by: effort limit of joint1 (100 N·m)" in printed
    assert "torques: gains ×11.8 ask 574.5 N·m of joint1 (limit 100 N·m)" in printed
    result = design_scenario(TWOLINK)
    suggestion = checked_suggestion(result)
    assert suggestion.margin_scale == pytest.approx(11.8, abs=0.05)  # μ = 0.136 along the run
    written = gjmctl.load_scenario(output)
    scale = _gain_scale(written, result.scenario)
    assert scale == pytest.approx(suggestion.scale, rel=1e-12)  # measured 4.91
    # The written file's own run: within the limit, and within TORQUE_TOLERANCE (1 %) of it —
    # the largest scale that keeps it, measured by runs (peak 99.5 N·m).
    summary = summarize(gjmctl.run_scenario(written))
    peak = summary.peak_torque.max()
    assert (1.0 - TORQUE_TOLERANCE) * EFFORT <= peak <= EFFORT
    # The faster motion gets a finer plant step (T/κ), and the drift stays at the nominal run's
    # size (2.1e-10 against 3.6e-11; with the scenario's step it is 1.3e-7, 3600 times).
    assert written.simulation.max_step == pytest.approx(0.01 / scale)
    assert summary.momentum_drift < DRIFT_GROWTH * result.motion.momentum_drift
    assert not suggestion.drift_grew


def test_a_digital_torque_limit_binds_below_the_effort_limit():
    limited = gjmctl.load_scenario(TWOLINK).with_overrides({"digital.torque_limit": [50.0, 200.0]})
    suggestion = checked_suggestion(design_scenario(limited))
    assert suggestion.bound == "[digital] torque_limit of joint1 (50 N·m)"
    assert suggestion.limits.tolist() == [50.0, 100.0]  # the lower of the two per joint
    assert (1.0 - TORQUE_TOLERANCE) * 50.0 <= suggestion.run.peak_torque[0] <= 50.0


def test_a_period_change_reports_the_torques_it_cannot_lower():
    # Ten times the dampings, a hundred times the stiffness on the 100 N·m motors: the period
    # the margin allows leaves the torques as they are, over the limits.
    strong = gjmctl.load_scenario(TWOLINK).with_overrides(
        {"controller.kL": 2000.0, "controller.KL": 200.0, "controller.KA": 20.0}
    )
    suggestion = checked_suggestion(design_scenario(strong), "period")
    assert suggestion.run.complete and suggestion.scale == 1.0
    assert suggestion.bound == "damping margin"  # the period is set by stability
    assert not suggestion.within_limits
    lines = suggestion_lines(suggestion, "x.toml")
    assert any("the period does not lower the torques" in line for line in lines)
    assert checked_suggestion(design_scenario(TWOLINK), "period").within_limits


def test_a_run_that_loses_the_plants_accuracy_is_said_to(tmp_path):
    # The two-link suggestion run with the scenario's fixed step (0.01 s) for a motion 4.9
    # times faster: the drift grows from 3.8e-13 to 1.3e-7, and the printed result says so.
    suggestion = checked_suggestion(design_scenario(TWOLINK))
    coarse = measure(
        suggestion.scenario.with_overrides(
            {
                "simulation.max_step": 0.01,
                "simulation.integrator": "fixed",
                "simulation.momentum_drift": 1.0,  # measured here, not stopped
            }
        ),
        suggestion.scale,
    )
    assert coarse.momentum_drift > 1000 * suggestion.nominal_drift
    lost = suggestion._replace(run=coarse)
    assert lost.drift_grew
    assert any("plant step is too coarse" in line for line in suggestion_lines(lost, "x.toml"))


def test_a_file_written_to_a_subfolder_still_finds_its_urdf(tmp_path, monkeypatch, capsys):
    source = _twolink_copy(tmp_path / "project")
    monkeypatch.chdir(tmp_path)
    assert main(["design", "project/twolink.toml", "-o", "project/sub/d.toml", "-q"]) == 0
    capsys.readouterr()
    written = tmp_path / "project" / "sub" / "d.toml"
    assert gjmctl.load_scenario(written).robot.model == "../urdf/twolink.urdf"
    monkeypatch.chdir(written.parent)  # run from the file's folder, by its plain name
    assert gjmctl.run_scenario("d.toml", simulation__duration=1.0).complete
    assert main(["run", "d.toml", "-q", "-o", "d.npz"]) == 0
    # Elsewhere: a path up and over; the source's own folder: as written.
    other = relocated(gjmctl.load_scenario(source), tmp_path / "elsewhere" / "deeper")
    assert other.robot.model == "../../project/urdf/twolink.urdf"
    assert relocated(gjmctl.load_scenario(source), source.parent).robot.model == (
        "urdf/twolink.urdf"
    )


def test_bundled_absolute_missing_and_text_scenario_models(tmp_path, monkeypatch):
    bundled = gjmctl.load_scenario("sixdof_basic")
    assert relocated(bundled, tmp_path) is bundled  # a bundled name: kept
    urdf = FIXTURES / "urdf" / "twolink.urdf"
    text = TWOLINK.read_text()
    absolute = parse_scenario(text.replace("urdf/twolink.urdf", str(urdf)), tmp_path / "a.toml")
    assert relocated(absolute, tmp_path / "x").robot.model == str(urdf)  # absolute: kept
    missing = parse_scenario(text, tmp_path / "b.toml")  # no urdf/ next to it
    assert relocated(missing, tmp_path / "x").robot.model == "urdf/twolink.urdf"
    # A scenario from text reads a relative model from the working folder.
    monkeypatch.chdir(FIXTURES)
    unsaved = parse_scenario(text)
    moved = relocated(unsaved, tmp_path)
    assert (tmp_path / moved.robot.model).resolve() == urdf


def test_progress_is_told_to_a_callable_and_the_python_api_is_quiet(capsys):
    calls: list[tuple[int, int]] = []
    design_dispersed("sixdof_dispersed", seeds=(3, 9), duration=1.0, samples=10)
    assert capsys.readouterr() == ("", "")  # quiet without progress=
    design_dispersed(
        "sixdof_dispersed",
        seeds=(3, 9),
        duration=1.0,
        samples=10,
        progress=lambda *a: calls.append(a),
    )
    assert calls == [(0, 2), (1, 2), (2, 2)]
    calls.clear()
    scenario = gjmctl.load_scenario("sixdof_basic")
    delay_region(scenario, (0.01, 0.02), (0.0,), (0.0,), (), progress=lambda *a: calls.append(a))
    assert calls == [(1, 3), (2, 3), (3, 3)]  # the motion's run, then the grid's two
    assert capsys.readouterr() == ("", "")


@pytest.mark.parametrize("quiet", [False, True])
def test_the_delay_region_shows_a_bar_on_stderr_unless_quiet(quiet, monkeypatch, capsys):
    import gjmctl.design.delay_region as region

    real = region.delay_region
    monkeypatch.setattr(
        region,
        "delay_region",
        lambda scenario, progress=None: real(
            scenario, (0.01, 0.02), (0.0,), (0.0,), (), progress=progress
        ),
    )
    arguments = ["design", "sixdof_basic", "--delay-region"]
    assert main([*arguments, "-q"] if quiet else arguments) == 0
    captured = capsys.readouterr()
    assert "delay [T]  predicted T [s]" in captured.out
    if quiet:
        assert captured.err == ""
    else:
        assert "sixdof_basic: delay region" in captured.err and "3/3" in captured.err


def test_the_gain_scale_is_printed_as_a_factor_not_as_s(tmp_path, capsys):
    assert main(["design", "sixdof_fast_wrist", "-o", str(tmp_path / "d.toml")]) == 0
    printed = capsys.readouterr().out
    assert "(gains ×0.7196" in printed and "or gains ×0.5757" in printed
    assert "(s " not in printed and " or s " not in printed
    assert "bound by: damping margin" in printed
    assert "gains ×0.5757 at T = 0.01 s" in gjmctl.load_scenario(tmp_path / "d.toml").description
