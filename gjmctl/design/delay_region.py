"""The stable region over the period T and the computation delay d, simulated and predicted.

For a scenario's gains (§delay-region):

* **simulated** — runs of the scenario with ``[simulation] period = T`` and
  ``[digital] delay = d``, each marked stable or diverged by whether its joint
  rates carry a growing oscillation (:mod:`gjmctl.design.growth`); for each
  delay the boundary in T is also bisected in simulation;
* **predicted** — the largest stable T for each delay from the delayed,
  sampled zero-order-hold linearization at frozen configurations along the
  scenario's motion (spectral radius < 1, §sampled-linearization), and, for
  comparison, from the damping loop alone, whose characteristic polynomial
  with d = m + f is ``z^{m+2} − z^{m+1} + μ ((1 − f) z + f) = 0``
  (for d = 1: z² − z + μ = 0, stable for μ < 1).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from gjmctl.design.bounds import boundaries
from gjmctl.design.growth import Growth, oscillation_growth
from gjmctl.design.suggest import design_scenario
from gjmctl.exceptions import DivergenceError, GainError
from gjmctl.record import RunRecord
from gjmctl.sim.build import build
from gjmctl.sim.limits import JointLimitWarning
from gjmctl.sim.loop import run
from gjmctl.sim.spec import Scenario

#: Shortest simulated run of a point [s], and fewest periods in it.
RUN_DURATION, RUN_PERIODS = 4.0, 400
#: Bisection of the simulated boundary: a ±BRACKET bracket around the prediction, halved
#: BISECTION_STEPS times (geometrically): 0.24 % wide for BRACKET = 0.3 and 8 steps.
BRACKET, BISECTION_STEPS = 0.3, 8
#: Configurations of the motion the prediction evaluates (μ of sixdof_basic varies by 0.2 %).
SAMPLES = 20
#: The default grid: periods [s] and delays [periods] of the simulated runs.
PERIODS = tuple(float(t) for t in np.geomspace(0.002, 0.04, 14).round(5))
DELAYS = (0.0, 0.125, 0.25, 0.375, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0)


class RegionRun(NamedTuple):
    """One simulated point of the region."""

    period: float
    """Control period T [s]."""
    delay: float
    """Computation delay d [periods]."""
    growth: Growth
    """The joint-rate oscillation's growth per period (:func:`oscillation_growth`)."""
    complete: bool
    """Whether the run went to its end (not stopped by the loop's divergence check)."""

    @property
    def stable(self) -> bool:
        """Whether the oscillation does not grow."""
        return not self.growth.growing


class DelayRegion(NamedTuple):
    """The stable region of a scenario's gains over T and d (module doc)."""

    scenario: str
    """The scenario's name."""
    period: float
    """The scenario's own period, at which μ was read [s]."""
    peak_damping_margin: float
    """Largest μ along the motion at :attr:`period` [-]."""
    runs: tuple[RegionRun, ...]
    """The simulated grid."""
    delays: np.ndarray
    """Delays of the boundaries, shape (k,) [periods]."""
    predicted: np.ndarray
    """Largest stable T of the delayed sampled linearization at each delay, shape (k,) [s]."""
    damping_loop: np.ndarray
    """Largest stable T of the damping loop alone at each delay, shape (k,) [s]."""
    simulated: np.ndarray
    """Boundary in T bisected in simulation at each delay (NaN where not bisected) [s]."""


def damping_loop_limit(delay: float) -> float:
    """The largest μ for which the damping loop alone is stable with a delay of d periods.

    The roots of ``z^{m+2} − z^{m+1} + μ((1 − f) z + f)`` (d = m + f) leave the
    unit circle at this μ: 2 for d = 0, 1 for d = 1; found by bisection on μ.

    Raises:
        GainError: ``delay`` is not a finite number ≥ 0.
    """
    if not (math.isfinite(delay) and delay >= 0.0):
        raise GainError(f"delay must be a finite number of periods >= 0, got {delay!r}")
    whole = math.floor(delay)
    fraction = delay - whole

    def stable(mu: float) -> bool:
        polynomial = np.zeros(whole + 3)
        polynomial[0], polynomial[1] = 1.0, -1.0  # z^{m+2} − z^{m+1}
        polynomial[-2] += mu * (1.0 - fraction)
        polynomial[-1] += mu * fraction
        return bool(np.abs(np.roots(polynomial)).max() < 1.0)

    low, high = 1e-6, 4.0  # stable at μ → 0; no delay allows μ ≥ 4
    for _ in range(60):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if stable(middle) else (low, middle)
    return low


def simulate_point(scenario: Scenario, period: float, delay: float) -> RegionRun:
    """One run of ``scenario`` at period T and delay d, and its oscillation's growth.

    The run lasts max(:data:`RUN_DURATION`, :data:`RUN_PERIODS` · T); a run the
    loop stops as diverged is read up to where it stopped.
    """
    record = _record(
        scenario.with_overrides(
            {
                "simulation.period": period,
                "simulation.duration": max(RUN_DURATION, RUN_PERIODS * period),
                "digital.delay": delay,
            }
        )
    )
    return RegionRun(period, delay, oscillation_growth(record), record.complete)


#: A simulated point: (scenario, T [s], d [periods]) -> its run (:func:`simulate_point`).
Simulate = Callable[[Scenario, float, float], RegionRun]


def simulated_boundary(
    scenario: Scenario, delay: float, guess: float, simulate: Simulate = simulate_point
) -> float:
    """The boundary in T at delay d, bisected in simulation from a guess [s].

    The bracket ``guess·(1 ∓ BRACKET)`` is widened until its low end is stable
    and its high end grows, then halved :data:`BISECTION_STEPS` times; each point
    is run by ``simulate``.
    """
    low, high = (1.0 - BRACKET) * guess, (1.0 + BRACKET) * guess
    while not simulate(scenario, low, delay).stable:
        low, high = low * (1.0 - BRACKET), low
    while simulate(scenario, high, delay).stable:
        low, high = high, high * (1.0 + BRACKET)
    for _ in range(BISECTION_STEPS):
        middle = math.sqrt(low * high)
        low, high = (middle, high) if simulate(scenario, middle, delay).stable else (low, middle)
    return math.sqrt(low * high)


def delay_region(
    scenario: Scenario,
    periods: Sequence[float] = PERIODS,
    delays: Sequence[float] = DELAYS,
    boundary_delays: Sequence[float] | None = None,
    bisect: Sequence[float] = DELAYS,
    progress: Callable[[int, int], None] | None = None,
) -> DelayRegion:
    """The simulated grid, the predicted boundaries and the bisected ones (module doc).

    Args:
        scenario: A single-robot held-torque scenario with a transpose-type law;
            its ``period`` and ``delay`` are replaced point by point.
        periods: The grid's periods T [s].
        delays: The grid's delays d [periods].
        boundary_delays: Delays the predicted boundaries are given at (default
            0 to the largest grid delay in steps of 1/16 period).
        bisect: Delays at which the boundary is also bisected in simulation.
        progress: Called as ``progress(done, total)`` after each run; ``total`` is
            the runs planned (one for the motion, the grid, 2 + BISECTION_STEPS for
            each bisected delay), raised when a bisection widens its bracket;
            default quiet.

    Raises:
        ScenarioError: The scenario is not one the design covers.
        DivergenceError: Every run of the scenario's own motion diverged.
    """
    scenario = scenario.with_overrides({"digital.delay": 0.0})
    counter = _Counter(1 + len(periods) * len(delays) + len(bisect) * (2 + BISECTION_STEPS))
    result = design_scenario(scenario, duration=RUN_DURATION, samples=SAMPLES)
    counter.done(progress)
    period, peak = result.design.period, result.design.peak_damping_margin
    if boundary_delays is None:
        boundary_delays = np.arange(0.0, max(delays) + 1e-9, 1.0 / 16.0)
    shown = np.unique(np.concatenate([np.asarray(boundary_delays, float), list(bisect)]))
    predicted = np.array([boundaries(result.profile, period, d).by_radius.period for d in shown])
    damping_loop = np.array([period * damping_loop_limit(d) / peak for d in shown])
    simulated = np.full(len(shown), np.nan)

    def simulate(scenario: Scenario, period: float, delay: float) -> RegionRun:
        point = simulate_point(scenario, period, delay)
        counter.done(progress)
        return point

    for i, d in enumerate(shown):
        if any(math.isclose(d, b) for b in bisect):
            simulated[i] = simulated_boundary(scenario, float(d), float(predicted[i]), simulate)
    runs = tuple(simulate(scenario, t, d) for d in delays for t in periods)
    return DelayRegion(scenario.name, period, peak, runs, shown, predicted, damping_loop, simulated)


class _Counter:
    """Runs done and planned, told to a ``progress(done, total)`` callable."""

    def __init__(self, total: int) -> None:
        self.total, self.count = total, 0

    def done(self, progress: Callable[[int, int], None] | None) -> None:
        self.count += 1
        self.total = max(self.total, self.count)
        if progress is not None:
            progress(self.count, self.total)


def _record(scenario: Scenario) -> RunRecord:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", JointLimitWarning)  # a diverging arm spins its joints
        try:
            return run(build(scenario))
        except DivergenceError as error:
            return error.record
