"""The limits chosen gains must keep, and gains brought inside them (§tuned-design).

* the damping margin: μ_k ≤ 2m at every frozen configuration (m the design margin);
* the spectral radius with the same margin: ρ_k < 1 at the period T/m (the gains at T
  scaled by 1/m, :mod:`gjmctl.design.scaling`); without delay at T/m less
  :data:`~gjmctl.design.bounds.STIFFNESS_MATTERS`, within which the design takes μ's
  boundary for the radius's (μ ≤ 2m puts the flip at T/m exactly);
* the torques: the start torque J*ᵀ K_e ē(0) (exact at rest, linear in k_L and k_A) times
  an amplification — how far the last run's peak torque exceeded it, relative to the
  limits; 1 before any run — within each joint's limit.

:func:`inside` brings any gains inside the three: by a common scale κ ≤ 1 of the free
blocks (:meth:`~gjmctl.design.gain_blocks.GainBlocks.scaled`) for the margin and the
radius, and by lowering the free stiffnesses alone for the torques.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from gjmctl.design.approach import Approach
from gjmctl.design.bounds import STIFFNESS_MATTERS
from gjmctl.design.frozen import FrozenLoops
from gjmctl.design.gain_blocks import GainBlocks

#: Bisection steps of κ where kept blocks make the limits not homogeneous in κ.
SCALE_STEPS = 30
#: Relative width to which the radius's κ is bisected [-].
SCALE_TOLERANCE = 1e-3
#: The smallest common scale the bisections of κ go down to [-].
SMALLEST_SCALE = 1e-6
#: Radii this close above 1 count as 1 (loops of tiny gains, all eigenvalues near 1) [-].
ROUNDING = 1e-9


class Limits(NamedTuple):
    """What the chosen gains must keep (module doc)."""

    period: float
    """Control period T [s]."""
    delay: float
    """Computation delay d [periods]."""
    margin: float
    """Design margin m in (0, 1]: μ ≤ 2m, and ρ < 1 at T/m [-]."""
    torque_limits: np.ndarray
    """Each joint's torque limit, shape (n,); ``inf`` where none [N·m]."""
    start_torque: np.ndarray
    """J*ᵀ K_e ē(0) per unit factor of k_L (row 0) and of k_A (row 1), shape (2, n) [N·m]."""
    amplification: float
    """The last run's largest peak torque over its limit, over the start torque's (1 before
    any run) [-]."""
    approach: Approach | None = None
    """The start errors the settling time is predicted from (``None``: the decay alone)."""
    damping_ratio: float | None = None
    """The smallest damping ratio ζ asked of every mode; ``None``: none asked [-]."""
    joints: tuple[str, ...] = ()
    """The joint names, in torque order (for messages)."""


def inside(
    loops: FrozenLoops,
    blocks: GainBlocks,
    limits: Limits,
    factors: np.ndarray,
    radius: bool = True,
) -> np.ndarray:
    """``factors`` brought inside the margin, the torques and the radius (module doc).

    First the largest common scale κ ≤ 1 of the free blocks that keeps μ ≤ 2m (μ is
    linear in κ; kept blocks make it affine, and κ is bisected); then the free stiffnesses
    alone times the largest λ ≤ 1 that keeps the start torques (linear in k_L and k_A: the
    dampings, which the torque at rest does not see, are left as they are); then, unless
    ``radius=False`` (the search checks it only where it matters), the common scale that
    keeps the radius's margin.
    """
    if not blocks.keep:
        scale = min(1.0, limits.margin * 2.0 / damping_margin(loops, blocks, limits, factors))
    else:
        scale = largest_share(
            lambda s: (
                damping_margin(loops, blocks, limits, blocks.scaled(factors, s))
                <= 2.0 * limits.margin
            )
        )
    factors = blocks.scaled(factors, scale)
    torque = torque_ratio(blocks, limits, factors).max()
    if torque > 1.0:
        if not blocks.keep:
            factors = softened(blocks, factors, 1.0 / torque)
        else:
            factors = softened(
                blocks,
                factors,
                largest_share(
                    lambda s: (
                        torque_ratio(blocks, limits, softened(blocks, factors, s)).max() <= 1.0
                    )
                ),
            )
    if radius and not stable_with_margin(loops, blocks, limits, factors):
        factors = radius_inside(loops, blocks, limits, factors)
    return factors


def softened(blocks: GainBlocks, factors: np.ndarray, share: float) -> np.ndarray:
    """``factors`` with the free stiffnesses (k_L, k_A) alone times ``share``."""
    return np.where(blocks.free & (blocks.powers == 2.0), factors * share, factors)


def radius_inside(
    loops: FrozenLoops, blocks: GainBlocks, limits: Limits, factors: np.ndarray
) -> np.ndarray:
    """``factors`` scaled down (free blocks) until the radius keeps its margin.

    κ is bracketed by halving and bisected in log κ to :data:`SCALE_TOLERANCE`, on the
    configurations that break the margin at κ = 1 only (a smaller common scale is a
    shorter period, which does not unsettle a stable loop here), then checked on all.
    """
    values = eigenvalues(loops, blocks, limits, factors, _margin_period(limits))
    failing = loops.subset(np.nanmax(np.abs(values), axis=1) >= 1.0 + ROUNDING)

    def keeps(scale: float, among: FrozenLoops = failing) -> bool:
        return stable_with_margin(among, blocks, limits, blocks.scaled(factors, scale))

    high, low = 1.0, 0.5
    while not keeps(low) and low > SMALLEST_SCALE:
        high, low = low, 0.5 * low
    while high / low > 1.0 + SCALE_TOLERANCE:
        middle = math.sqrt(low * high)
        low, high = (middle, high) if keeps(middle) else (low, middle)
    while not keeps(low, loops) and low > SMALLEST_SCALE:
        low *= 0.5
    return blocks.scaled(factors, low)


def eigenvalues(
    loops: FrozenLoops,
    blocks: GainBlocks,
    limits: Limits,
    factors: np.ndarray,
    period: float | None = None,
) -> np.ndarray:
    """The controlled eigenvalues of every frozen loop for ``factors`` at ``period`` (default T)."""
    gains = blocks.matrices(factors)
    joint = loops.joint_gains(*gains)
    damped = gains.joint_damping is not None
    return loops.eigenvalues(joint, period or limits.period, limits.delay, damped)


def damping_margin(
    loops: FrozenLoops, blocks: GainBlocks, limits: Limits, factors: np.ndarray
) -> float:
    """The largest μ over the frozen configurations for ``factors`` at T [-]."""
    velocity = loops.joint_gains(*blocks.matrices(factors)).damping
    return float(loops.damping_margins(velocity, limits.period).max())


def torque_ratio(blocks: GainBlocks, limits: Limits, factors: np.ndarray) -> np.ndarray:
    """Each joint's modelled peak torque (start torque × amplification) over its limit [-]."""
    torque = np.abs(factors[0] * limits.start_torque[0] + factors[1] * limits.start_torque[1])
    return torque * limits.amplification / limits.torque_limits


def stable_with_margin(
    loops: FrozenLoops, blocks: GainBlocks, limits: Limits, factors: np.ndarray
) -> bool:
    """Whether every frozen loop is stable at T/m (the gains at T scaled by 1/m).

    Without delay the period is T/m less :data:`~gjmctl.design.bounds.STIFFNESS_MATTERS`:
    within that the design takes μ's boundary for the radius's, and μ ≤ 2m puts the flip at
    T/m exactly. Radii within :data:`ROUNDING` of 1 count as 1 (tiny gains).
    """
    values = eigenvalues(loops, blocks, limits, factors, _margin_period(limits))
    return bool(np.nanmax(np.abs(values)) < 1.0 + ROUNDING)


def _margin_period(limits: Limits) -> float:
    """The period the radius is checked at: T/m, less 1 % without delay (:func:`inside`)."""
    period = limits.period / limits.margin
    return period * (1.0 - STIFFNESS_MATTERS) if limits.delay == 0.0 else period


def largest_share(keeps: Callable[[float], bool]) -> float:
    """The largest κ (a scale or a share) in [:data:`SMALLEST_SCALE`, 1] that ``keeps(κ)``.

    Bisected in log κ; the smallest if none does.
    """
    if keeps(1.0):
        return 1.0
    low, high = math.log(SMALLEST_SCALE), 0.0  # log κ
    if not keeps(math.exp(low)):
        return math.exp(low)
    for _ in range(SCALE_STEPS):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if keeps(math.exp(middle)) else (low, middle)
    return math.exp(low)
