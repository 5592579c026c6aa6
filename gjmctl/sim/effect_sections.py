"""The sections of what sets a run apart from the ideal loop: ``[digital]`` and ``[dispersion]``.

One frozen dataclass per TOML table, as in :mod:`gjmctl.sim.sections` (which lists every
section in ``SECTIONS``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from gjmctl.sim.section_key import key


@dataclass(frozen=True)
class DigitalSpec:
    """``[digital]``: what a real digital controller adds — delay, sensor noise, limits.

    Every key is off by default; the controller sees only the corrupted
    measurements, the plant stays exact (:mod:`gjmctl.sim.digital`,
    §digital-effects). A per-joint key takes one number for every joint or
    one per joint (record order: robot 0's joints first).
    """

    delay: float = field(
        default=0.0, metadata=key("a delay in control periods T (≥ 0)", nonnegative=True)
    )
    """Computation delay d [periods T]: the command computed at kT is applied from kT + dT."""
    seed: int = field(
        default=0, metadata=key("the noise seed, a whole number ≥ 0", nonnegative=True)
    )
    """Seed of the measurement noise (a sweep point that does not set it keeps this one)."""
    theta_noise: float | tuple[float, ...] | None = field(
        default=None, metadata=key("σ of θ in rad, ≥ 0, one or one per joint", nonnegative=True)
    )
    """Standard deviation of the joint-angle noise [rad]."""
    theta_dot_noise: float | tuple[float, ...] | None = field(
        default=None,
        metadata=key("σ of θ̇ in rad/s, ≥ 0, one or one per joint", nonnegative=True),
    )
    """Standard deviation of the joint-rate noise [rad/s]."""
    base_pose_noise: tuple[float, ...] | None = field(
        default=None,
        metadata=key("[σ position in m, σ orientation in rad]", size=2, nonnegative=True),
    )
    """Base pose noise: σ of each position axis [m] and of each rotation-vector axis [rad]."""
    base_twist_noise: tuple[float, ...] | None = field(
        default=None,
        metadata=key("[σ linear in m/s, σ angular in rad/s]", size=2, nonnegative=True),
    )
    """Base twist noise (base frame): σ of each linear [m/s] and angular [rad/s] axis."""
    object_pose_noise: tuple[float, ...] | None = field(
        default=None,
        metadata=key("[σ position in m, σ orientation in rad]", size=2, nonnegative=True),
    )
    """``[coop]``: object pose noise as each robot measures it, as ``base_pose_noise`` [m, rad]."""
    object_twist_noise: tuple[float, ...] | None = field(
        default=None,
        metadata=key("[σ linear in m/s, σ angular in rad/s]", size=2, nonnegative=True),
    )
    """``[coop]``: object twist noise (world axes) as each robot measures it [m/s, rad/s]."""
    encoder_resolution: float | tuple[float, ...] | None = field(
        default=None,
        metadata=key("an encoder step in rad, > 0, one or one per joint", positive=True),
    )
    """Encoder quantization step [rad]: the measured θ is a whole multiple of it."""
    torque_limit: float | tuple[float, ...] | None = field(
        default=None,
        metadata=key("a torque limit in N·m, > 0, one or one per joint", positive=True),
    )
    """Torque saturation |τ_i| ≤ limit_i [N·m] of the applied torque (torque plant)."""
    rate_limit: float | tuple[float, ...] | None = field(
        default=None,
        metadata=key("a rate limit in rad/s, > 0, one or one per joint", positive=True),
    )
    """Rate-command saturation |θ̇_d,i| ≤ limit_i [rad/s] (velocity servos)."""


@dataclass(frozen=True)
class DispersionSpec:
    """``[dispersion]``: the plant's inertias dispersed from the model's (the controller's stay).

    Every spread is 0 (off) by default and lies in [0, 1). Each value is drawn
    uniformly within its spread: a mass as m (1 + s u), each CoM coordinate as
    c + s ρ u (ρ = √(tr I_c / 2m), the body's RMS mass radius), each second
    moment of mass as σ (1 + s u), which keeps the inertia physically valid and
    its principal moments within ±s; u uniform in [−1, 1] (§dispersion,
    :mod:`gjmctl.dispersion`).
    """

    mass: float = field(default=0.0, metadata=key("a relative spread in [0, 1)", nonnegative=True))
    """Relative spread of the arm bodies' masses [-]."""
    com: float = field(default=0.0, metadata=key("a relative spread in [0, 1)", nonnegative=True))
    """Spread of the arm bodies' CoM coordinates, in RMS mass radii ρ [-]."""
    inertia: float = field(
        default=0.0, metadata=key("a relative spread in [0, 1)", nonnegative=True)
    )
    """Relative spread of the arm bodies' second moments of mass (so of their inertias) [-]."""
    base_mass: float = field(
        default=0.0, metadata=key("a relative spread in [0, 1)", nonnegative=True)
    )
    """Relative spread of the base's mass (fuel spent or left) [-]."""
    base_com: float = field(
        default=0.0, metadata=key("a relative spread in [0, 1)", nonnegative=True)
    )
    """Spread of the base's CoM coordinates, in its RMS mass radius ρ [-]."""
    base_inertia: float = field(
        default=0.0, metadata=key("a relative spread in [0, 1)", nonnegative=True)
    )
    """Relative spread of the base's second moments of mass [-]."""
    seed: int = field(default=0, metadata=key("a seed, a whole number ≥ 0", nonnegative=True))
    """Seed of the draws (``numpy.random.default_rng``); one seed, one dispersed model."""
