"""The sampled, zero-order-hold linearization of law (18) at a frozen configuration.

At one configuration along the motion, H*, J* are frozen and the law is
linearized about the target (§sampled-linearization):

    H* θ̈ = τ,   τ(k) = −K_p δθ(k) − K_v θ̇(k),
    K_p = J*ᵀ K_e J*,   K_v = J*ᵀ K_d J* + D,

with δθ the joint offset from the target (ē ≈ −J* δθ), K_e, K_d the law's
task stiffness and damping and D its joint damping (zero when off). The plant
holds each command over one period (zero-order hold), and the command
computed from the measurement at kT acts from kT + dT (a computation delay of
d ≥ 0 periods, whole or fractional). Over one period the double integrator is
discretized exactly; the held commands join the state, and the closed loop is
one matrix whose spectral radius says whether the sampled loop is stable.

Modes the law does not act on — joint offsets in the null space of K_p and
self-motion rates in the null spaces of both K_p and K_v (a redundant arm
without joint damping) — keep the eigenvalue 1 exactly; they are left out
(quotiented away) and counted, so that the radius is that of the controlled
modes.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from gjmctl.dynamics import State
from gjmctl.exceptions import GainError

#: Singular values below this fraction of the largest count as zero (null spaces).
RANK_TOLERANCE = 1e-10


class JointGains(NamedTuple):
    """A law's gains seen in joint space at one configuration (§sampled-linearization)."""

    stiffness: np.ndarray
    """K_p = J*ᵀ K_e J*, shape (n, n) [N·m/rad]."""
    damping: np.ndarray
    """K_v = J*ᵀ K_d J* + D, shape (n, n) [N·m·s/rad]."""


class SampledLoop(NamedTuple):
    """The sampled closed loop at one configuration (§sampled-linearization)."""

    matrix: np.ndarray
    """Transition matrix of the controlled modes over one period T (square) [-]."""
    radius: float
    """Its spectral radius; the sampled loop is stable while it is < 1 [-]."""
    neutral_modes: int
    """How many modes the law does not act on (eigenvalue 1, left out of ``matrix``)."""


def joint_gains(state: State, law: Any, scale: float = 1.0) -> JointGains:
    """K_p, K_v of ``law`` at ``state``, its gains scaled by κ (K → κK, k → κ²k).

    Args:
        state: The configuration (uses J*).
        law: A transpose-type law (:class:`~gjmctl.control.TransposeLaw` or a
            subclass): its nominal gains, and its ``joint_damping`` D if it has one.
        scale: The common gain scale κ > 0 [-]: dampings times κ, stiffnesses
            times κ², so the damping ratio is kept.
    """
    gains = law.task_gains(law.gains)
    gjm = state.gjm
    stiffness = gjm.T @ gains.stiffness @ gjm
    damping = gjm.T @ gains.damping @ gjm
    joint = getattr(law, "joint_damping", None)
    if joint is not None:
        damping = damping + np.asarray(joint, dtype=float)
    return JointGains(scale * scale * stiffness, scale * damping)


def sampled_loop(
    inertia: np.ndarray, gains: JointGains, period: float, delay: float = 0.0
) -> SampledLoop:
    """The exact zero-order-hold closed loop of H* θ̈ = −K_p δθ − K_v θ̇ with a delay.

    The state is z(k) = [w(k); θ̇(k); u(k−1); …; u(k−M)], with w = Pᵀδθ the
    joint offset on the range P of K_p and the M = ⌈d⌉ commands still held.
    For d = m + f (m whole, 0 ≤ f < 1) the plant gets u(k−m−1) over
    [kT, kT + fT) and u(k−m) over [kT + fT, (k+1)T):

        x(k+1) = Φ(T) x(k) + Γ((1−f)T) u(k−m) + Φ((1−f)T) Γ(fT) u(k−m−1),
        Φ(t) = [[E, t Pᵀ], [0, E]],   Γ(t) = [t²/2 Pᵀ H*⁻¹; t H*⁻¹],

    exact because the double integrator's matrix is nilpotent.

    Args:
        inertia: H*, symmetric positive definite, shape (n, n) [kg·m²].
        gains: K_p and K_v at the same configuration (:func:`joint_gains`).
        period: Sampling period T > 0 [s].
        delay: Computation delay d ≥ 0 in periods (whole or fractional) [-].

    Raises:
        GainError: ``period`` or ``delay`` is not valid.
    """
    check_timing(period, delay)
    basis = _range_basis(gains.stiffness)
    rank, n = basis.shape[1], inertia.shape[0]
    matrix = loop_matrix(np.linalg.inv(inertia), gains, period, delay, basis)
    total = matrix.shape[0]
    size = rank + n
    neutral = _null_basis(np.vstack((gains.damping, basis.T)))  # self-motion rates: θ̈ = 0, ẇ = 0
    free = neutral.shape[1]
    if free:  # quotient by the invariant subspace {(0, v, 0, …): v ∈ null}, eigenvalue 1
        embedded = np.zeros((total, free))
        embedded[rank:size] = neutral
        complement = _null_basis(embedded.T)
        matrix = complement.T @ matrix @ complement
    radius = float(np.abs(np.linalg.eigvals(matrix)).max(initial=0.0))
    return SampledLoop(matrix, radius, free + n - rank)


def check_timing(period: float, delay: float) -> None:
    """Refuse a period that is not a positive finite time or a delay that is not ≥ 0.

    Raises:
        GainError: ``period`` or ``delay`` is not valid.
    """
    if not (math.isfinite(period) and period > 0.0):
        raise GainError(f"period must be a positive finite time [s], got {period!r}")
    if not (math.isfinite(delay) and delay >= 0.0):
        raise GainError(f"delay must be a finite number of periods >= 0, got {delay!r}")


def loop_matrix(
    inverse: np.ndarray,
    gains: JointGains,
    period: float,
    delay: float = 0.0,
    basis: np.ndarray | None = None,
) -> np.ndarray:
    """The zero-order-hold loop matrix of :func:`sampled_loop`, before any mode is left out.

    The state is z = [w; θ̇; u(k−1); …; u(k−M)] with w = Pᵀδθ (:func:`sampled_loop`);
    every array may carry leading axes (one loop per configuration of a motion), which
    the result keeps.

    Args:
        inverse: H*⁻¹, shape (…, n, n) [1/(kg·m²)].
        gains: K_p and K_v, shape (…, n, n) each.
        period: Sampling period T > 0 [s].
        delay: Computation delay d ≥ 0 in periods [-].
        basis: P, an orthonormal basis of the offsets kept, shape (…, n, r); default
            every offset (P = E).

    Returns:
        The transition matrix, shape (…, r + n + M n, r + n + M n) [-].
    """
    n = inverse.shape[-1]
    basis = np.eye(n) if basis is None else basis
    rank = basis.shape[-1]
    size = rank + n
    whole = math.floor(delay)
    fraction = delay - whole
    held = whole + 1 if fraction > 0.0 else whole  # commands u(k−1) … u(k−M) in the state
    batch = np.broadcast_shapes(inverse.shape[:-2], gains.stiffness.shape[:-2], basis.shape[:-2])
    projection = np.swapaxes(basis, -1, -2)  # Pᵀ

    def phi(t: float) -> np.ndarray:
        matrix = np.zeros((*batch, size, size))
        matrix[..., :, :] = np.eye(size)
        matrix[..., :rank, rank:] = t * projection
        return matrix

    def gamma(t: float) -> np.ndarray:
        return _joined(batch, (0.5 * t * t * projection @ inverse, t * inverse), axis=-2)

    feedback = _joined(batch, (gains.stiffness @ basis, gains.damping), axis=-1)  # u = −F x
    inputs = {whole: gamma((1.0 - fraction) * period)}
    if fraction > 0.0:
        inputs[whole + 1] = phi((1.0 - fraction) * period) @ gamma(fraction * period)
    total = size + held * n
    matrix = np.zeros((*batch, total, total))
    matrix[..., :size, :size] = phi(period)
    for age, gain in inputs.items():  # u(k − age) enters x(k+1) through ``gain``
        if age == 0:
            matrix[..., :size, :size] -= gain @ feedback
        else:
            start = size + (age - 1) * n
            matrix[..., :size, start : start + n] += gain
    if held:
        matrix[..., size : size + n, :size] = -feedback  # the new held command u(k)
        for slot in range(1, held):  # u(k−j) moves to the next slot
            rows = slice(size + slot * n, size + (slot + 1) * n)
            matrix[..., rows, rows.start - n : rows.stop - n] = np.eye(n)
    return matrix


def sampled_spectral_radius(
    state: State, law: Any, period: float, delay: float = 0.0, scale: float = 1.0
) -> float:
    """Spectral radius of law (18)'s sampled loop at ``state`` (§sampled-linearization) [-].

    The loop is expected stable while it is < 1. On the damping loop alone and
    without delay this is the bound μ < 2 of §damping-margin; stiffness adds the
    bound T < 2K/k of one mode, and a one-period delay turns μ < 2 into μ < 1.

    Args:
        state: The configuration (uses J*, H*).
        law: A transpose-type law; its nominal gains and joint damping.
        period: Sampling period T > 0 [s].
        delay: Computation delay d ≥ 0 in periods [-].
        scale: Common gain scale κ (K → κK, k → κ²k) [-].
    """
    return sampled_loop(state.reduced_inertia, joint_gains(state, law, scale), period, delay).radius


def _joined(batch: tuple[int, ...], blocks: tuple[np.ndarray, ...], axis: int) -> np.ndarray:
    """``blocks`` joined along ``axis`` (−1 or −2), their leading axes broadcast to ``batch``."""
    return np.concatenate([np.broadcast_to(b, (*batch, *b.shape[-2:])) for b in blocks], axis=axis)


def _range_basis(matrix: np.ndarray) -> np.ndarray:
    """An orthonormal basis of the range of a symmetric positive semi-definite matrix."""
    values, vectors = np.linalg.eigh(matrix)
    keep = values > RANK_TOLERANCE * max(float(values.max(initial=0.0)), 0.0)
    return vectors[:, keep] if values.size and values.max() > 0.0 else vectors[:, :0]


def _null_basis(matrix: np.ndarray) -> np.ndarray:
    """An orthonormal basis of the null space of ``matrix`` (its columns' space)."""
    columns = matrix.shape[1]
    if matrix.size == 0:
        return np.eye(columns)
    _, values, rows = np.linalg.svd(matrix)
    largest = float(values.max(initial=0.0))
    rank = int(np.count_nonzero(values > RANK_TOLERANCE * largest)) if largest > 0.0 else 0
    return rows[rank:].T
