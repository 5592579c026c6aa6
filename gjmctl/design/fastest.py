"""The gains whose frozen loops settle fastest within the design's limits (§tuned-design).

Over the factors of :mod:`gjmctl.design.gain_blocks` (in logarithms), minimize the
settling time predicted from the start errors and the slowest decay rate σ = min_k
−ln ρ_k / T of the sampled loops at the frozen configurations (:mod:`gjmctl.design.frozen`,
:func:`~gjmctl.design.approach.predicted_settling`), within the limits of
:mod:`gjmctl.design.inside` and, where asked, a damping ratio ζ ≥ ζ_min of every mode at
every configuration.

Every point tried is first brought inside the limits (:func:`~gjmctl.design.inside.inside`),
so the search — Nelder–Mead from the starting gains and from the best isotropic ones
(:func:`isotropic_starts`) — moves over feasible gains only; the damping ratio is a
penalty, and where the search ends below it the free stiffnesses are lowered until
every mode has it (:mod:`gjmctl.design.simplex` is the search). Among gains about as fast
the search prefers the smaller ones: the cost is the logarithm of the predicted settling
time plus :data:`SMALLER` times the mean logarithm of each free block's factors.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import NamedTuple

import numpy as np

from gjmctl.design.approach import predicted_settling
from gjmctl.design.frozen import FrozenLoops, damping_ratios
from gjmctl.design.gain_blocks import GainBlocks
from gjmctl.design.inside import (
    Limits,
    damping_margin,
    eigenvalues,
    inside,
    largest_share,
    radius_inside,
    softened,
    stable_with_margin,
    torque_ratio,
)
from gjmctl.design.simplex import nelder_mead
from gjmctl.exceptions import GainError

#: Weight of the gains' size in the cost, per unit of log factor (a tie-break) [-].
SMALLER = 0.01
#: Weight of a damping ratio below the one asked, per unit of ζ [-].
RATIO_PENALTY = 100.0
#: How far an axis of a damping may leave its block's mean factor (each way) [-].
AXIS_SPREAD = 100.0
#: Cost evaluations of each Nelder–Mead search, per parameter.
EVALUATIONS = 40
#: Searches of half the evaluations from the best gains kicked at random, after the others.
KICKS = 3
#: Standard deviation of a kick, in log factor (a factor of e^0.7 ≈ 2) [-].
KICK = 0.7
#: Seed of the kicks.
KICK_SEED = 0
#: Initial simplex step, in log factor (a factor of e^1.5 ≈ 4.5).
SIMPLEX_STEP = 1.5
#: How much larger a common scale must be to lose the radius's margin for it to be reached [-].
REACH = 0.01
#: Ratios c_A / c_L of the isotropic starts (:func:`isotropic_starts`) [m²].
RATIOS = np.geomspace(1e-5, 10.0, 19)
#: Multiples of the isotropic starts' stiffnesses also tried [-].
STIFFER = (0.2, 1.0, 5.0)


class Choice(NamedTuple):
    """The chosen factors and what their frozen loops show."""

    factors: np.ndarray
    """The factors on the scenario's gains (:class:`~gjmctl.design.gain_blocks.GainBlocks`)."""
    decay_rate: float
    """The slowest decay rate σ over the configurations [1/s]."""
    damping_margin: float
    """The largest μ over the configurations [-]."""
    damping_ratio: float
    """The smallest damping ratio over the modes and configurations [-]."""
    torque_ratio: np.ndarray
    """Each joint's modelled peak torque (start torque × amplification) over its limit [-]."""
    radius_reached: bool
    """Whether the radius's margin is reached: the free blocks scaled by 1 + :data:`REACH`
    lose it (:func:`~gjmctl.design.inside.stable_with_margin`)."""
    configurations: int
    """How many frozen configurations it was read at."""
    evaluations: int
    """Cost evaluations made."""


def fastest(
    loops: FrozenLoops,
    blocks: GainBlocks,
    limits: Limits,
    start: np.ndarray | None = None,
    seeds: Iterable[np.ndarray] = (),
) -> Choice:
    """The factors whose frozen loops decay fastest within ``limits`` (module doc).

    Without ``start``: two searches, one from the scenario's gains and one from the best
    of :func:`isotropic_starts` and ``seeds``, and a third afresh from the better one; with
    ``start`` (an earlier choice, on other configurations) one search from it. Then
    :data:`KICKS` shorter ones from the best kicked at random: a search that stopped at a
    kink of the cost, where the slowest mode changes, moves on from there.

    Args:
        loops: The frozen configurations.
        blocks: The scenario's gain blocks and which are kept.
        limits: What the gains must keep.
        start: Factors to start from (default: the scenario's gains and the isotropic ones).
        seeds: More factors to start from without ``start`` (e.g. a neighbouring period's).

    Raises nothing for kept blocks that break a limit alone (:func:`check_kept` says so
    first): the search then stays as near the limit as the free blocks allow.
    """
    search = _Search(loops, blocks, limits)
    if start is not None:
        search.descend(np.asarray(start, dtype=float))
    else:
        for candidate in (*isotropic_starts(loops, blocks), *seeds):
            search.cost(np.asarray(candidate, dtype=float))
        isotropic = search.best_factors
        for origin in (np.ones(len(blocks.free)), isotropic, None):
            search.descend(search.best_factors if origin is None else origin)
    kicks = np.random.default_rng(KICK_SEED)  # the same kicks every time: reproducible
    for _ in range(KICKS):
        spread = kicks.normal(0.0, KICK, len(blocks.free))
        search.descend(search.best_factors * np.exp(np.where(blocks.free, spread, 0.0)), 0.5)
    factors = search.best_factors
    if (
        limits.damping_ratio is not None
        and _ratio(loops, blocks, limits, factors) < limits.damping_ratio
    ):
        share = largest_share(  # softer stiffnesses damp every mode more
            lambda s: (
                _ratio(loops, blocks, limits, softened(blocks, factors, s)) >= limits.damping_ratio
            )
        )
        factors = softened(blocks, factors, share)
    return describe(loops, blocks, limits, factors, search.evaluations)


def isotropic_starts(loops: FrozenLoops, blocks: GainBlocks) -> list[np.ndarray]:
    """Gains to start from: isotropic dampings c_L E, c_A E, each stiffness for ζ = 1/√2.

    A task mode of mobility m (an eigenvalue of J* H*⁻¹ J*ᵀ) with damping c and stiffness
    k decays at m c / 2 when underdamped and at about k / c when overdamped; with k = m c²
    / 2 for the least mobile linear and angular directions (ζ = 1/√2 for them) the slower
    modes decay at about m_min c / 2. The ratio c_A / c_L is taken on a geometric grid
    (:data:`RATIOS` [m²]) and the stiffnesses also at :data:`STIFFER` times those; the
    common scale is the search's projection (:func:`~gjmctl.design.inside.inside`).
    """
    split = blocks.split
    mobility = loops.gjm @ loops.inverse @ np.swapaxes(loops.gjm, 1, 2)
    linear, angular = split.linear, split.angular
    least_linear = float(np.linalg.eigvalsh(mobility[:, linear, linear])[:, 0].min())
    least_angular = float(np.linalg.eigvalsh(mobility[:, angular, angular])[:, 0].min())
    names = np.array(blocks.block_of)
    diagonal = {
        "KL": np.diag(blocks.linear_damping),
        "KA": np.diag(blocks.angular_damping),
    }
    starts = []
    for ratio in RATIOS:
        for stiffer in STIFFER:
            factors = np.ones(len(names))
            factors[names == "KL"] = 1.0 / diagonal["KL"]
            factors[names == "KA"] = ratio / diagonal["KA"]
            factors[names == "kL"] = 0.5 * stiffer * least_linear / blocks.stiffness[0]
            factors[names == "kA"] = 0.5 * stiffer * least_angular * ratio**2 / blocks.stiffness[1]
            starts.append(np.where(blocks.free, factors, 1.0))
    return starts


class _Search:
    """The cost of gains (module doc) and Nelder–Mead searches over it; keeps the best seen.

    The radius with margin, the costly limit, is checked only for gains that would be
    the best so far (:func:`inside` without it for the others).
    """

    def __init__(self, loops: FrozenLoops, blocks: GainBlocks, limits: Limits) -> None:
        self.loops, self.blocks, self.limits = loops, blocks, limits
        self.best, self.best_factors, self.evaluations = math.inf, np.ones(len(blocks.free)), 0

    def cost(self, factors: np.ndarray) -> float:
        """The cost of ``factors`` once inside the limits (module doc)."""
        self.evaluations += 1
        loops, blocks, limits = self.loops, self.blocks, self.limits
        factors = inside(loops, blocks, limits, factors, radius=False)
        value = self._value(factors)
        if value < self.best and not stable_with_margin(loops, blocks, limits, factors):
            factors = radius_inside(loops, blocks, limits, factors)
            value = self._value(factors)
        if value < self.best:
            self.best, self.best_factors = value, factors
        return value

    def descend(self, origin: np.ndarray, share: float = 1.0) -> None:
        """A Nelder–Mead search over the free parameters' logarithms from ``origin``.

        It makes at most ``share`` × :data:`EVALUATIONS` evaluations a free parameter.
        """
        free = self.blocks.free
        size = int(free.sum())
        if size == 0:
            self.cost(origin)
            return
        nelder_mead(
            lambda point: self.cost(_factors(self.blocks, origin, point)),
            np.zeros(size),
            SIMPLEX_STEP,
            int(share * EVALUATIONS * size),
        )

    def _value(self, factors: np.ndarray) -> float:
        limits, blocks = self.limits, self.blocks
        values = eigenvalues(self.loops, blocks, limits, factors)
        rate = self.loops.slowest_decay(values, limits.period)
        if rate <= 0.0:
            return 1e3 - rate * limits.period  # unstable: worse than any stable choice
        value = -math.log(rate)
        if limits.approach is not None:
            gains = blocks.matrices(factors)
            split = blocks.split
            value = math.log(
                predicted_settling(
                    limits.approach,
                    (factors[0] * blocks.stiffness[0], factors[1] * blocks.stiffness[1]),
                    gains.damping[split.linear, split.linear],
                    gains.damping[split.angular, split.angular],
                    rate,
                )
            )
        value += SMALLER * _size(blocks, factors)
        if limits.damping_ratio is not None:
            ratio = float(damping_ratios(values).min())
            value += RATIO_PENALTY * max(0.0, limits.damping_ratio - ratio)
        return value


def _ratio(loops: FrozenLoops, blocks: GainBlocks, limits: Limits, factors: np.ndarray) -> float:
    """The smallest damping ratio over the modes and configurations [-]."""
    return float(damping_ratios(eigenvalues(loops, blocks, limits, factors)).min())


def describe(
    loops: FrozenLoops, blocks: GainBlocks, limits: Limits, factors: np.ndarray, evaluations: int
) -> Choice:
    """What the frozen loops show for ``factors`` (:class:`Choice`)."""
    values = eigenvalues(loops, blocks, limits, factors)
    return Choice(
        factors=factors,
        decay_rate=loops.slowest_decay(values, limits.period),
        damping_margin=damping_margin(loops, blocks, limits, factors),
        damping_ratio=float(damping_ratios(values).min()),
        torque_ratio=torque_ratio(blocks, limits, factors),
        radius_reached=not stable_with_margin(
            loops, blocks, limits, blocks.scaled(factors, 1.0 + REACH)
        ),
        configurations=loops.count,
        evaluations=evaluations,
    )


def check_kept(loops: FrozenLoops, blocks: GainBlocks, limits: Limits) -> None:
    """Refuse kept blocks that alone break the margin or a torque limit at the start.

    The start torque is exact (no amplification): a kept stiffness that breaks a limit
    there breaks it in every run.

    Raises:
        GainError: Naming the kept blocks, the margin or torque they give and the limit.
    """
    if not blocks.keep:
        return
    alone = blocks.scaled(np.ones(len(blocks.free)), 0.0)
    kept = ", ".join(sorted(blocks.keep))
    margin = damping_margin(loops, blocks, limits, alone)
    if margin > 2.0 * limits.margin:
        raise GainError(
            f"--keep {kept}: the kept gains alone give mu {margin:.4g} at T = {limits.period:g} s,"
            f" over the design's {2.0 * limits.margin:g} (margin {limits.margin:g}); keep fewer "
            "blocks or set a shorter period"
        )
    torque = torque_ratio(blocks, limits._replace(amplification=1.0), alone)
    if torque.max() > 1.0:
        joint = int(torque.argmax())
        name = limits.joints[joint] if limits.joints else f"joint {joint + 1}"
        raise GainError(
            f"--keep {kept}: the kept stiffness alone asks {torque[joint]:.3g} times the torque "
            f"limit of {name} ({limits.torque_limits[joint]:.4g} N·m) at the start; keep fewer "
            "blocks"
        )


def _factors(blocks: GainBlocks, base: np.ndarray, point: np.ndarray) -> np.ndarray:
    """The factors of a search point: ``base`` times e^point on the free parameters.

    Each axis of a damping stays within :data:`AXIS_SPREAD` of its block's mean factor.
    """
    logs = np.log(base)
    logs[blocks.free] += point
    names = np.array(blocks.block_of)
    for block in ("KL", "KA"):
        axes = names == block
        if axes.sum() > 1:
            mean = logs[axes].mean()
            spread = math.log(AXIS_SPREAD)
            logs[axes] = mean + np.clip(logs[axes] - mean, -spread, spread)
    return np.exp(logs)


def _size(blocks: GainBlocks, factors: np.ndarray) -> float:
    """The mean, over the free blocks, of each block's mean log factor [-]."""
    names = np.array(blocks.block_of)
    logs = np.log(factors)
    means = [logs[names == b].mean() for b in dict.fromkeys(names[blocks.free].tolist())]
    return float(np.mean(means)) if means else 0.0
