"""Settling time against the period: the tuned gains beside the uniform scaling (§tuned-design).

:func:`tradeoff` designs the scenario at each period of a grid around its own T
(:data:`PERIOD_FACTORS`): at each T the scenario's gains are read along their motion
(:func:`~gjmctl.design.suggest.design_scenario`), the tuned gains chosen and the uniform
scaling checked (:func:`~gjmctl.design.tuned.tuned_suggestion`), and both runs' settling
times kept. A shorter T allows larger gains (μ is linear in T) until the torque limits
bind; :func:`chosen_period` picks the largest T whose tuned gains settle within the time
asked, or, without one, within :data:`NEAR_FASTEST` of the fastest on the grid — the
longest period that gives up little.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import NamedTuple

import numpy as np

from gjmctl.design.bounds import DEFAULT_MARGIN
from gjmctl.design.suggest import design_scenario
from gjmctl.design.tuned import TunedSuggestion, tuned_suggestion
from gjmctl.sim.spec import Scenario

#: The periods of the grid, as multiples of the scenario's T.
PERIOD_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)
#: A period whose tuned gains settle within this fraction of the fastest is near it [-].
NEAR_FASTEST = 0.1


class TradeOff(NamedTuple):
    """The tuned and the uniformly scaled designs at each period of a grid."""

    scenario: str
    """The scenario's name."""
    period: float
    """The scenario's own T [s]."""
    periods: np.ndarray
    """The periods T of the grid, ascending, shape (p,) [s]."""
    designs: tuple[TunedSuggestion, ...]
    """The tuned design at each period (its ``tuned`` and ``uniform`` runs)."""
    duration: float
    """Length of each run [s] (a run that does not settle within it counts as ``inf``)."""

    @property
    def tuned(self) -> np.ndarray:
        """The tuned gains' settling time at each period, shape (p,) [s]."""
        return np.array([design.tuned.settling_time for design in self.designs])

    @property
    def uniform(self) -> np.ndarray:
        """The uniform scaling's settling time at each period, shape (p,) [s]."""
        return np.array([design.uniform.settling_time for design in self.designs])


def tradeoff(
    scenario: Scenario,
    factors: Iterable[float] = PERIOD_FACTORS,
    margin: float = DEFAULT_MARGIN,
    delay: float | None = None,
    duration: float | None = None,
    keep: Iterable[str] = (),
    damping_ratio: float | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> TradeOff:
    """The tuned and the uniformly scaled designs at the periods T·factor (module doc).

    Args:
        scenario: The scenario (its gains are the start at every period).
        factors: The periods as multiples of the scenario's T.
        margin: The design margin m in (0, 1].
        delay: Computation delay [periods]; default the scenario's.
        duration: Length of the runs [s]; default the scenario's.
        keep: Gain blocks kept as the scenario has them.
        damping_ratio: The smallest damping ratio asked of every mode [-].
        progress: Told ``progress(done, total)`` after each period.

    Raises:
        GjmctlError: As :func:`~gjmctl.design.tuned.tuned_suggestion`.
    """
    period = scenario.simulation.period
    periods = np.array(sorted(period * float(factor) for factor in factors))
    order = np.argsort(np.abs(np.log(periods / period)), kind="stable")  # outward from T
    designs: dict[int, TunedSuggestion] = {}
    for done, index in enumerate(order, start=1):
        value = float(periods[index])
        at = scenario.with_overrides({"simulation.period": value})
        result = design_scenario(at, margin, delay, duration)
        seeds = [  # the nearer periods' gains, scaled to this one (gains ×κ at T ≡ gains at κT)
            design.blocks.scaled(design.factors, float(periods[other]) / value)
            for other, design in designs.items()
        ]
        designs[index] = tuned_suggestion(result, keep, damping_ratio=damping_ratio, seeds=seeds)
        if progress is not None:
            progress(done, len(periods))
    length = duration if duration is not None else scenario.simulation.duration
    ordered = tuple(designs[index] for index in range(len(periods)))
    return TradeOff(scenario.name, period, periods, ordered, float(length))


def chosen_period(result: TradeOff, settle: float | None = None) -> int:
    """The index of the period :func:`tradeoff` chooses (module doc).

    The largest period whose tuned gains settle within ``settle`` [s], or, without it,
    within :data:`NEAR_FASTEST` of the fastest; the fastest period where none settles in time.
    """
    times = result.tuned
    if not np.isfinite(times).any():
        return int(np.argmin([max(d.tuned.final_errors) for d in result.designs]))
    within = settle if settle is not None else (1.0 + NEAR_FASTEST) * float(np.nanmin(times))
    fitting = np.flatnonzero(times <= within)
    return int(fitting[-1]) if fitting.size else int(np.argmin(times))
