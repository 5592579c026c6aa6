"""The sampled loops of many configurations at once, for gains that change (§tuned-design).

:mod:`gjmctl.design.linear` builds the sampled linearization of one frozen configuration;
choosing gains evaluates it for every configuration of a motion at every gain tried.
:class:`FrozenLoops` holds what does not change with the gains — H*, H*⁻¹, the
Cholesky factor's inverse and the GJM's rows at each configuration — and gives, for one
set of gains, every configuration's

* sampled damping margin μ = T λ_max(H*⁻¹ K_v) (§damping-margin);
* controlled eigenvalues of the loop matrix of :func:`~gjmctl.design.linear.loop_matrix`
  (every offset kept; the modes the law does not act on — joint offsets in the null space
  of J*, and without joint damping the self-motion rates — have the eigenvalue 1 exactly
  and are left out, the right number of them nearest 1);
and, from those eigenvalues, the decay rate σ = −ln ρ / T (ρ the spectral radius of the
controlled modes, :func:`decay_rates`; the slowest away from singularities,
:meth:`FrozenLoops.slowest_decay`) and the smallest damping ratio ζ of the modes, read
from s = ln z / T (:func:`damping_ratios`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gjmctl.design.linear import RANK_TOLERANCE, JointGains, check_timing, loop_matrix
from gjmctl.robot import Robot

#: Configurations whose σ_min(J*) is below this fraction of its median are near a
#: singularity: their decay rates do not count (:meth:`FrozenLoops.slowest_decay`) [-].
CONDITIONED = 0.05


class FrozenLoops(NamedTuple):
    """H* and J* at configurations of a motion (:func:`frozen_loops`)."""

    gjm: np.ndarray
    """J* at each configuration, shape (k, rows, n) [task units]."""
    inertia: np.ndarray
    """H*, shape (k, n, n) [kg·m²]."""
    inverse: np.ndarray
    """H*⁻¹, shape (k, n, n) [1/(kg·m²)]."""
    whitening: np.ndarray
    """L⁻¹ for the Cholesky factor H* = L Lᵀ, shape (k, n, n)."""
    offsets: np.ndarray
    """n − rank J* at each configuration: offsets no gain acts on, shape (k,)."""
    conditioned: np.ndarray
    """Whether σ_min(J*) is at least :data:`CONDITIONED` of its median over the
    configurations, shape (k,) bool (:meth:`slowest_decay`)."""

    @property
    def count(self) -> int:
        """How many configurations."""
        return int(self.gjm.shape[0])

    def subset(self, rows: np.ndarray) -> FrozenLoops:
        """The configurations ``rows`` selects (a boolean mask or indices)."""
        return FrozenLoops(*(field[rows] for field in self))

    def slowest_decay(self, values: np.ndarray, period: float) -> float:
        """The slowest decay rate σ over the configurations away from singularities [1/s].

        Near a singularity of J* a frozen loop's slowest mode is set by the direction the
        task is about to lose, whatever the gains; the configurations whose σ_min(J*) is
        below :data:`CONDITIONED` of the median (:attr:`conditioned`) are left out
        (all count if none is left).

        Args:
            values: Controlled eigenvalues (:meth:`eigenvalues`), shape (k, modes).
            period: Sampling period T [s].
        """
        rates = decay_rates(values, period)
        kept = rates[self.conditioned] if self.conditioned.any() else rates
        return float(kept.min())

    def joint_gains(
        self, stiffness: np.ndarray, damping: np.ndarray, joint_damping: np.ndarray | None
    ) -> JointGains:
        """K_p = J*ᵀ K_e J*, K_v = J*ᵀ K_d J* + D at every configuration, shape (k, n, n) each.

        Args:
            stiffness: K_e in task-row order, shape (rows, rows).
            damping: K_d in task-row order, shape (rows, rows).
            joint_damping: D, shape (n, n); ``None`` when off.
        """
        transposed = np.swapaxes(self.gjm, 1, 2)
        velocity = transposed @ (damping @ self.gjm)
        if joint_damping is not None:
            velocity = velocity + joint_damping
        return JointGains(transposed @ (stiffness @ self.gjm), velocity)

    def damping_margins(self, damping: np.ndarray, period: float) -> np.ndarray:
        """μ = T λ_max(H*⁻¹ K_v) at every configuration, shape (k,) [-]."""
        whitened = self.whitening @ damping @ np.swapaxes(self.whitening, 1, 2)
        return period * np.linalg.eigvalsh(whitened)[:, -1]

    def eigenvalues(
        self, gains: JointGains, period: float, delay: float = 0.0, damped: bool = False
    ) -> np.ndarray:
        """The controlled eigenvalues z of each configuration's sampled loop, NaN for the others.

        Args:
            gains: K_p, K_v at every configuration (:meth:`joint_gains`).
            period: Sampling period T > 0 [s].
            delay: Computation delay d ≥ 0 [periods].
            damped: Whether a joint damping D > 0 acts (then no self-motion rate is neutral).

        Returns:
            Shape (k, 2n + ⌈d⌉ n), complex; the neutral modes (eigenvalue 1) are NaN.
        """
        check_timing(period, delay)
        values = np.linalg.eigvals(loop_matrix(self.inverse, gains, period, delay))
        neutral = self.offsets if damped else 2 * self.offsets
        if neutral.any():
            order = np.argsort(np.argsort(np.abs(values - 1.0), axis=1), axis=1)  # rank by |z − 1|
            values = np.where(order < neutral[:, None], np.nan, values)
        return values


def decay_rates(values: np.ndarray, period: float) -> np.ndarray:
    """σ = −ln ρ / T of each configuration, ρ the radius of its controlled modes [1/s].

    Args:
        values: Controlled eigenvalues, NaN for the others (:meth:`FrozenLoops.eigenvalues`),
            shape (k, modes).
        period: Sampling period T [s].

    Returns:
        Shape (k,); negative for an unstable loop.
    """
    with np.errstate(divide="ignore"):  # a radius of 0 (every mode gone in one period): inf
        return -np.log(np.nanmax(np.abs(values), axis=1)) / period


def damping_ratios(values: np.ndarray) -> np.ndarray:
    """The smallest damping ratio ζ = −Re s / |s|, s = ln z / T, of each configuration's modes.

    A real eigenvalue in (0, 1) has ζ = 1; a negative one (a sign that alternates every
    period) has Im s = π / T and ζ < 1, the further below 1 the slower it decays.

    Args:
        values: Controlled eigenvalues, NaN for the others, shape (k, modes).

    Returns:
        Shape (k,) [-].
    """
    with np.errstate(divide="ignore"):  # z = 0 (a mode gone in one period): s T = −inf
        exponents = np.log(values.astype(complex))  # s T; NaN stays NaN
    size = np.abs(exponents)
    finite = np.isfinite(size) & (size > 0.0)
    ratios = np.ones(values.shape)  # z = 0, z = 1: ζ = 1
    ratios[finite] = -exponents.real[finite] / size[finite]
    return np.nanmin(np.where(np.isnan(values), np.inf, ratios), axis=1)


def frozen_loops(robot: Robot, configurations: np.ndarray) -> FrozenLoops:
    """H*, H*⁻¹, L⁻¹ and J* of ``robot`` at each row of ``configurations`` (at rest).

    Args:
        robot: The model (the scenario's).
        configurations: Pinocchio configurations, shape (k, nq).
    """
    gjm, inertia = [], []
    for q in configurations:
        state = robot.state_at(q)  # μ and the frozen loop depend on q only
        gjm.append(state.gjm)
        inertia.append(state.reduced_inertia)
    gjms, inertias = np.array(gjm), np.array(inertia)
    singular = np.linalg.svd(gjms, compute_uv=False)
    rank = np.count_nonzero(singular > RANK_TOLERANCE * singular[:, :1], axis=1)
    smallest = singular[:, -1]
    return FrozenLoops(
        gjm=gjms,
        inertia=inertias,
        inverse=np.linalg.inv(inertias),
        whitening=np.linalg.inv(np.linalg.cholesky(inertias)),
        offsets=robot.n - rank,
        conditioned=smallest >= CONDITIONED * np.median(smallest),
    )
