"""Whether a run's joint rates carry a growing oscillation (§delay-region).

A sampled loop that has lost stability shows it as an oscillation of the
joint rates whose size grows by a fixed factor every period (an eigenvalue of
the sampled loop outside the unit circle). Its size is read from the record,
not compared with a fixed threshold:

* the fourth difference Δ⁴θ̇(k) = θ̇(k+2) − 4θ̇(k+1) + 6θ̇(k) − 4θ̇(k−1) + θ̇(k−2)
  keeps the oscillation (gain |1 − z|⁴: 16 at z = −1, 1 at z = e^{±iπ/3})
  and removes the smooth motion (gain (ωT)⁴ for a motion of frequency ω);
* its envelope (the largest entry over joints and over windows of
  :data:`WINDOW_PERIODS` periods) is fitted, in the log, by a straight line
  over the last half of the run (after the start transient of a step
  target); the slope gives the growth factor per period ρ̂;
* values below the rounding floor (:data:`ROUNDING` times the largest joint
  rate of the run) count as the floor, so an oscillation that has died out
  fits a flat line, ρ̂ = 1.

The run grows — it diverges — when the fitted line rises by more than the
factor :data:`GROWTH` over the periods it spans: ρ̂ᴺ > 2. This is relative to
the oscillation's own size, not a threshold on the rates; it keeps a stable
run whose oscillation has died out below the smooth motion's own fourth
difference (which may drift a little) from counting as growing. It moves the
boundary a little: a mode must double within the fit's span (N ≥ 200 periods,
ρ̂ ≥ 1.0035), so the simulated boundary lies slightly beyond ρ = 1 — for
sixdof_basic 0.5 to 1.7 % in T (docs/experiments.md#delay-region).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gjmctl.record import RunRecord

#: Periods per envelope window (an oscillation of the sampled loop has a cycle of a few periods).
WINDOW_PERIODS = 10
#: Relative size below which the oscillation is rounding (1e-16 on rates, ×16 in Δ⁴, and margin).
ROUNDING = 1e-12
#: Fewest windows a fit needs.
MIN_WINDOWS = 3
#: Growth of the fitted envelope over its span beyond which the oscillation grows [-].
GROWTH = 2.0


class Growth(NamedTuple):
    """The growth of the joint-rate oscillation over the last half of a run."""

    factor: float
    """ρ̂: the envelope's growth factor per period (< 1 decaying, > 1 growing) [-]."""
    windows: int
    """Envelope windows the fit used."""
    periods: int
    """Periods the fit spans (N) [-]."""

    @property
    def growing(self) -> bool:
        """Whether the oscillation grows (the run diverges): ρ̂ᴺ > :data:`GROWTH`."""
        return self.factor**self.periods > GROWTH


def oscillation_growth(record: RunRecord) -> Growth:
    """ρ̂ of the joint-rate oscillation over the last half of ``record`` (module doc).

    A run that stopped early (the loop's divergence check) is read up to where
    it stopped, with windows shortened (down to one period) to keep
    :data:`MIN_WINDOWS` in the fit; one too short for Δ⁴ at all (a few
    periods) is read on the size of θ̇ itself.

    Args:
        record: A single-robot run record (uses ``theta_dot``).
    """
    rates = np.asarray(record["theta_dot"], dtype=float)
    finite = np.isfinite(rates).all(axis=1)
    rates = rates if finite.all() else rates[: int(np.argmin(finite))]  # up to a non-finite row
    largest = float(np.abs(rates).max(initial=0.0))
    order = 4 if len(rates) >= 4 + 2 * MIN_WINDOWS else 0
    wiggle = np.abs(np.diff(rates, order, axis=0)).max(axis=1, initial=0.0)
    width = max(1, min(WINDOW_PERIODS, len(wiggle) // (2 * MIN_WINDOWS)))
    count = len(wiggle) // width
    if count < MIN_WINDOWS or largest == 0.0:
        return Growth(1.0, 0, 0)  # nothing to read: a run at rest, or of one or two periods
    windows = wiggle[-count * width :].reshape(count, width).max(axis=1)
    half = windows[count // 2 :] if count // 2 >= MIN_WINDOWS else windows
    envelope = np.log(np.maximum(half, ROUNDING * largest))
    slope = np.polyfit(np.arange(len(envelope)), envelope, 1)[0]
    return Growth(float(np.exp(slope / width)), len(envelope), len(envelope) * width)
