"""The largest stable period and gain scale along a motion, from μ and from the radius (§design).

Two boundaries are found from one :class:`~gjmctl.design.motion.MotionProfile`:
from the sampled damping margin μ (linear in T and in the gain scale κ, so
exact in one division) and from the spectral radius ρ of the sampled
linearization (§sampled-linearization), by bisection on T. Because the loop
with gains scaled by κ at period T is the loop at period κT
(:mod:`gjmctl.design.scaling`), the largest scale is the largest period over T.
The radius is used where the two boundaries differ by more than
:data:`STIFFNESS_MATTERS` or a delay is asked for; μ otherwise.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gjmctl.design.linear import JointGains, SampledLoop, sampled_loop
from gjmctl.design.motion import MotionProfile
from gjmctl.exceptions import GainError

#: The default design margin m: the suggestion is m times the stability boundary.
DEFAULT_MARGIN = 0.8
#: Relative gap between the μ and ρ boundaries beyond which the stiffness is said to matter.
STIFFNESS_MATTERS = 0.01
#: The bound μ < 2 of the damping loop on a zero-order hold (§damping-margin).
MARGIN_LIMIT = 2.0
#: Relative width to which the radius boundary is bisected.
BISECTION_TOLERANCE = 1e-4
#: The period grid the radius boundary is first bracketed on (ratio between neighbours).
BRACKET_STEP = 2.0**0.25


class Boundary(NamedTuple):
    """Where the sampled loop of a motion stops being stable."""

    period: float
    """Largest stable period T_max for the given gains [s]."""
    scale: float
    """Largest stable common gain scale κ_max at the given period (T_max / T) [-]."""


class Design(NamedTuple):
    """The design of :func:`boundaries` for one motion (§design)."""

    period: float
    """The period T the design is for [s]."""
    delay: float
    """The computation delay d [periods]."""
    margin: float
    """The design margin m: the suggestion is m times the boundary [-]."""
    peak_damping_margin: float
    """Largest μ along the motion at T with the given gains [-]."""
    peak_time: float
    """When along the motion μ is largest [s]."""
    radius: np.ndarray
    """Spectral radius ρ at each configuration of the motion, at T with the given gains [-]."""
    by_damping_margin: Boundary
    """The boundary from μ < 2 (no delay, damping loop only)."""
    by_radius: Boundary
    """The boundary from ρ < 1 (stiffness, joint damping and delay included)."""
    bound: str
    """Which boundary the design uses: ``"damping margin"`` or ``"spectral radius"``."""
    neutral_modes: int
    """Modes the law does not act on, left out of ρ (most at any configuration)."""

    @property
    def peak_radius(self) -> float:
        """Largest ρ along the motion at T with the given gains [-]."""
        return float(self.radius.max())

    @property
    def largest(self) -> Boundary:
        """The boundary in use (:attr:`bound`)."""
        return self.by_radius if self.bound == "spectral radius" else self.by_damping_margin

    @property
    def suggested(self) -> Boundary:
        """The suggestion: m times the boundary in use (period for the given gains, scale at T)."""
        largest = self.largest
        return Boundary(self.margin * largest.period, self.margin * largest.scale)


def check_margin(margin: float) -> float:
    """A design margin m in (0, 1].

    Raises:
        GainError: ``margin`` is not a number in (0, 1].
    """
    if isinstance(margin, bool) or not isinstance(margin, int | float) or not 0.0 < margin <= 1.0:
        raise GainError(f"the design margin must be a number in (0, 1], e.g. 0.8; got {margin!r}")
    return float(margin)


def boundaries(
    profile: MotionProfile, period: float, delay: float = 0.0, margin: float = DEFAULT_MARGIN
) -> Design:
    """The μ and ρ boundaries of a motion, and which one to use (module doc).

    Args:
        profile: μ and the frozen loops along the motion, μ given at ``period``.
        period: The period T of the scenario [s].
        delay: The computation delay d ≥ 0 [periods].
        margin: The design margin m in (0, 1].

    Raises:
        GainError: A bad period, delay or margin.
    """
    margin = check_margin(margin)
    peak_index = int(np.nanargmax(profile.damping_margin))
    peak = float(profile.damping_margin[peak_index])
    by_margin = Boundary(MARGIN_LIMIT * period / peak, MARGIN_LIMIT / peak)
    loops = list(zip(profile.inertia, profile.stiffness, profile.damping, strict=True))
    largest_period = _radius_boundary(loops, by_margin.period, delay)
    by_radius = Boundary(largest_period, largest_period / period)
    gap = abs(by_radius.period - by_margin.period) / by_margin.period
    use_radius = delay > 0.0 or gap > STIFFNESS_MATTERS
    radii = [_loop(loop, period, delay) for loop in loops]
    return Design(
        period=period,
        delay=delay,
        margin=margin,
        peak_damping_margin=peak,
        peak_time=float(profile.time[peak_index]),
        radius=np.array([loop.radius for loop in radii]),
        by_damping_margin=by_margin,
        by_radius=by_radius,
        bound="spectral radius" if use_radius else "damping margin",
        neutral_modes=max(loop.neutral_modes for loop in radii),
    )


def _loop(
    loop: tuple[np.ndarray, np.ndarray, np.ndarray], period: float, delay: float
) -> SampledLoop:
    """The sampled loop of one frozen configuration (H*, K_p, K_v) at ``period``."""
    inertia, stiffness, damping = loop
    return sampled_loop(inertia, JointGains(stiffness, damping), period, delay)


def _radius_boundary(
    loops: list[tuple[np.ndarray, np.ndarray, np.ndarray]], guess: float, delay: float
) -> float:
    """The smallest period at which some frozen loop's radius reaches 1 [s].

    Bracketed on a geometric grid from ``guess`` (the μ boundary), then bisected.
    """

    def stable(period: float) -> bool:
        return all(_loop(loop, period, delay).radius < 1.0 for loop in loops)

    low = high = guess
    if stable(guess):
        while stable(high := high * BRACKET_STEP):
            low = high
            if high > 1e6 * guess:
                raise GainError("the sampled loop stays stable at every period tried")
    else:
        while not stable(low := low / BRACKET_STEP):
            high = low
            if low < 1e-9 * guess:
                raise GainError(
                    "the sampled loop is unstable at every period tried: the law does not "
                    "stabilize the frozen linearization"
                )
    while high - low > BISECTION_TOLERANCE * low:
        middle = math.sqrt(low * high)
        low, high = (middle, high) if stable(middle) else (low, middle)
    return low
