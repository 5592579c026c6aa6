"""Design for a dispersion (gjmctl/design/dispersed.py, docs/theory.md#dispersed-design).

sixdof_dispersed's spreads, three sampled plants (seeds 3, 9, 16), the nominal motion of an
8 s run evaluated at 50 configurations. Checked against simulation:

* the worst sample's predicted boundary T_w holds on its own plant within 10 %: a run at
  1.1 T_w diverges (a growing oscillation of the joint rates) while the nominal plant, whose
  boundary is 23 % higher, runs through; at T_w the worst plant runs through (bisected in
  simulation, its boundary is 1.044 T_w: μ passes 2 only briefly near the peak);
* at the suggested period (0.8 T_w) every sampled plant runs through;
* each sample's peak μ is the peak of ``plant_damping_margin`` in the record of the run of
  that seed (a sweep point), within 1 %: the design reads μ along the nominal motion, the
  record along the plant's own;
* what the design does not cover is refused by name; the lines the command prints.
"""

from __future__ import annotations

import numpy as np
import pytest

import gjmctl
from gjmctl.cli import main
from gjmctl.cli.design import report
from gjmctl.design.dispersed import MAX_MODELS, design_dispersed
from gjmctl.exceptions import DivergenceError, ScenarioError
from gjmctl.sim import load_scenario
from gjmctl.sweep import expand, run_point

SEEDS = (3, 9, 16)
DURATION = 8.0  # s: μ peaks about 2.3 s in


@pytest.fixture(scope="module")
def result():
    return design_dispersed("sixdof_dispersed", seeds=SEEDS, duration=DURATION, samples=50)


def runs_through(seed: int | None, period: float) -> bool:
    """Whether sixdof_dispersed's plant of ``seed`` (None: the nominal one) runs 8 s at T."""
    overrides = {"simulation.period": period, "simulation.duration": DURATION}
    if seed is None:  # the same scenario without its [dispersion]
        scenario = load_scenario("sixdof_basic")
    else:
        scenario = load_scenario("sixdof_dispersed")
        overrides["dispersion.seed"] = seed
    try:
        gjmctl.run(gjmctl.build(scenario.with_overrides(overrides)))
    except DivergenceError as error:
        assert "joint rates above" in error.record.meta["status"]  # not a failed step
        return False
    return True


def test_the_worst_samples_boundary_holds_in_simulation(result):
    worst = result.worst
    assert worst.seed == 9 and result.keeps_margin  # μ < 2 for all three at T = 0.01 s
    boundary = result.largest.period  # measured 0.01296 s
    nominal = result.nominal.design.largest.period  # measured 0.01597 s
    assert nominal > 1.2 * boundary
    assert not runs_through(9, 1.1 * boundary)
    assert runs_through(None, 1.1 * boundary)
    assert runs_through(9, boundary)
    for seed in SEEDS:
        assert runs_through(seed, result.suggested.period)


def test_each_samples_peak_mu_is_its_recorded_plant_mu(result):
    scenario = load_scenario("sixdof_dispersed").with_overrides({"simulation.duration": DURATION})
    points = expand(scenario, {"dispersion.seed": list(SEEDS)})
    for model, point in zip(result.samples, points, strict=True):
        record = run_point(scenario, point).record
        recorded = np.nanmax(record["plant_damping_margin"])
        # Nominal motion against the plant's own, 50 configurations against every step.
        assert model.design.peak_damping_margin == pytest.approx(recorded, rel=0.01)


def test_a_scenario_without_a_dispersion_is_refused_by_name():
    with pytest.raises(ScenarioError, match=r"needs a \[dispersion\] section"):
        design_dispersed("sixdof_basic", 3)
    for models in (0, MAX_MODELS + 1):  # refused before the nominal run
        with pytest.raises(ScenarioError, match=f"from 1 to {MAX_MODELS}, got {models}$"):
            design_dispersed("sixdof_dispersed", models)


def test_the_command_prints_the_answer_and_refuses_a_scenario_without_one(result, capsys):
    lines = report(result)
    assert "keep mu < 2 for all 3 sampled models (peak mu " in lines[0]
    assert lines[1].startswith("  worst sample: seed 9, peak mu ")
    assert f"largest T for all {result.largest.period:.4g} s" in lines[2]
    # The command goes through the same function (it refuses before any run).
    assert main(["design", "sixdof_basic", "--dispersion", "2"]) == 2
    assert "needs a [dispersion] section" in capsys.readouterr().err
    assert main(["design", "sixdof_dispersed", "--dispersion-figure", "mu.png"]) == 2
    assert "--dispersion-figure FIG needs --dispersion N" in capsys.readouterr().err


def test_the_figure_draws_every_models_mu_and_names_the_worst(result, tmp_path):
    from gjmctl.viz.dispersion_plot import plot_dispersed_design

    path = tmp_path / "dispersion.png"
    figure = plot_dispersed_design(result, path)
    assert path.stat().st_size > 10_000
    margins = figure.axes[0]
    lines = {line.get_label(): line for line in margins.get_lines()}
    worst = lines[f"worst: seed {result.worst.seed}"]
    np.testing.assert_array_equal(worst.get_ydata(), result.worst.profile.damping_margin)
    np.testing.assert_array_equal(
        lines["nominal model"].get_ydata(), result.nominal.profile.damping_margin
    )
    drawn = [line for line in margins.get_lines() if len(line.get_ydata()) > 2]
    assert len(drawn) == len(SEEDS) + 1  # every sample and the nominal model
