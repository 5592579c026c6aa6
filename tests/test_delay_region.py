"""The stable region over T and the computation delay (docs/theory.md#delay-region).

The predicted boundary (the delayed sampled linearization along the motion) is
checked against runs of sixdof_basic with ``[digital] delay`` on both sides of
it; the growth estimator against sequences of known growth; the damping loop's
limits against their closed forms.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import gjmctl
from gjmctl.cli import main
from gjmctl.design import design_scenario
from gjmctl.design.bounds import boundaries
from gjmctl.design.delay_region import (
    RUN_DURATION,
    SAMPLES,
    damping_loop_limit,
    delay_region,
    simulate_point,
)
from gjmctl.design.growth import oscillation_growth
from gjmctl.exceptions import GainError


@pytest.mark.parametrize("fraction", [0.0, 0.1, 0.25, 0.4, 0.5, 0.75, 0.9])
def test_damping_loop_limit_below_one_period_is_the_jury_bound(fraction):
    """d = f < 1: z² − (1 − μ(1−f)) z + μf, stable (Jury) for μf < 1 and μ(1 − 2f) < 2."""
    over = 1.0 / fraction if fraction else math.inf  # |z₁z₂| = μf < 1
    flip = 2.0 / (1.0 - 2.0 * fraction) if fraction < 0.5 else math.inf  # P(−1) > 0
    expected = min(over, flip)
    assert damping_loop_limit(fraction) == pytest.approx(expected, rel=1e-9)  # 60 halvings


def test_damping_loop_limit_of_whole_delays():
    """d = 1: z² − z + μ, |z|² = μ, so μ < 1; d = 2: z³ − z² + μ, μ < (√5 − 1)/2."""
    assert damping_loop_limit(1.0) == pytest.approx(1.0, rel=1e-9)
    assert damping_loop_limit(2.0) == pytest.approx((math.sqrt(5.0) - 1.0) / 2.0, rel=1e-9)
    with pytest.raises(GainError, match="delay"):
        damping_loop_limit(-1.0)


def synthetic_rates(factor: float, steps: int = 400) -> dict[str, np.ndarray]:
    """A smooth motion plus an oscillation at 1/6 of the sampling rate growing by ``factor``."""
    k = np.arange(steps)[:, None]
    smooth = 0.1 * np.sin(0.02 * k + np.arange(3))  # 0.1 rad/s, a cycle of 314 periods
    wiggle = 1e-3 * factor**k * np.cos(np.pi / 3.0 * k + np.arange(3))
    return {"theta_dot": smooth + wiggle}


@pytest.mark.parametrize("factor", [0.98, 0.99, 1.01, 1.05])
def test_growth_of_a_known_oscillation(factor):
    # The envelope's log is linear in k up to the cosine's phase within a 10-period window:
    # the fitted factor per period is exact to 0.1 % (measured 0.01 %). 1.01 over the 200
    # periods of the last half is a growth of 7.3, beyond the 2 that counts as growing.
    growth = oscillation_growth(synthetic_rates(factor))
    assert growth.factor == pytest.approx(factor, rel=1e-3)
    assert growth.periods == 200
    assert growth.growing == (factor > 1.0)


@pytest.mark.parametrize("factor", [0.5, 0.9])
def test_an_oscillation_that_died_out_is_not_growing(factor):
    # Below the smooth motion's own Δ⁴ (1.6e-8 rad/s) within 130 periods at 0.9, 13 at 0.5:
    # the fit sees that floor (measured 1.0001 a period, less than 2 over the span).
    growth = oscillation_growth(synthetic_rates(factor))
    assert growth.factor < 1.001 and not growth.growing


@functools.cache
def predicted(delay: float) -> tuple[float, float]:
    """sixdof_basic's predicted boundary in T at ``delay`` and its peak μ at T = 0.01 s."""
    result = design_scenario("sixdof_basic", duration=RUN_DURATION, samples=SAMPLES)
    boundary = boundaries(result.profile, result.design.period, delay).by_radius.period
    return boundary, result.design.peak_damping_margin


@pytest.mark.parametrize("delay", [0.0, 0.25, 1.0])
def test_the_predicted_boundary_separates_the_simulated_runs(delay):
    """Runs 3 % inside the predicted boundary are stable, 3 % outside they grow.

    Measured (docs/experiments.md#delay-region): the boundary bisected in
    simulation lies 0.5–1.7 % above the prediction for d from 0 to 2. The 3 %
    stated here leaves room for what the frozen linearization leaves out — μ
    varies by 0.2 % along the motion, c* and the saturation's switch act on
    the real run — and for the finite run: a mode must double over the last
    half of 400 periods to count as growing.
    """
    boundary, _ = predicted(delay)
    scenario = gjmctl.load_scenario("sixdof_basic")
    assert simulate_point(scenario, 0.97 * boundary, delay).stable
    outside = simulate_point(scenario, 1.03 * boundary, delay)
    assert not outside.stable and outside.growth.factor > 1.0


def test_one_period_delay_halves_the_damping_margin_bound():
    """d = 1: z² − z + μ = 0, so T_max = T/μ_peak (μ < 1) where d = 0 gives 2T/μ_peak.

    The full linearization adds the stiffness, which moves these by 0.25 %
    (k/K ≈ 0.5 s⁻¹ against T ≈ 0.01 s); 1 % allowed.
    """
    prompt, peak = predicted(0.0)
    delayed, _ = predicted(1.0)
    assert prompt == pytest.approx(2.0 * 0.01 / peak, rel=0.01)
    assert delayed == pytest.approx(0.01 / peak, rel=0.01)


def test_a_quarter_period_delay_needs_the_full_linearization():
    """d = 1/4 allows μ < 4 on the damping loop alone, but the stiffness and the coupled modes
    pull the boundary 5 % lower: a run at 97 % of the damping loop's bound already grows."""
    _, peak = predicted(0.25)
    damping_only = 0.01 * damping_loop_limit(0.25) / peak
    boundary, _ = predicted(0.25)
    assert damping_only > 1.04 * boundary
    run = simulate_point(gjmctl.load_scenario("sixdof_basic"), 0.97 * damping_only, 0.25)
    assert not run.stable


def test_the_bundled_delay_scenario_grows_where_sixdof_basic_does_not():
    delayed = simulate_point(gjmctl.load_scenario("sixdof_delay"), 0.01, 1.0)
    prompt = simulate_point(gjmctl.load_scenario("sixdof_delay"), 0.01, 0.0)
    assert not delayed.stable and prompt.stable


def test_delay_region_command_prints_the_boundaries_and_draws_the_figure(
    tmp_path, capsys, monkeypatch
):
    """The command on a coarse grid (four runs, one bisection) in place of the bundled one."""
    import gjmctl.design.delay_region as region  # the command reads delay_region from it

    coarse = functools.partial(
        delay_region, periods=(0.006, 0.012), delays=(0.0, 1.0), boundary_delays=(), bisect=(1.0,)
    )
    monkeypatch.setattr(region, "delay_region", coarse)
    figure = tmp_path / "region.png"
    assert main(["design", "sixdof_basic", "--delay-region", "--figure", str(figure)]) == 0
    out = capsys.readouterr().out
    assert "4 runs over T and the delay, 3 stable" in out  # only T = 0.012 s with d = 1 grows
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    row = next(line for line in out.splitlines() if line.split()[:1] == ["1"])
    predicted_t, simulated_t = float(row.split()[1]), float(row.split()[3])
    assert simulated_t == pytest.approx(predicted_t, rel=0.03)  # as the test above
