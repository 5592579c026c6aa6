"""The plant's state inside a control period: dense output of the held-torque plant.

A record holds the state at the control instants kT only. Under a torque held
over [kT, (k+1)T) the joint rates are not constant inside the period — the
reason the torque law (18)/(38) cannot simply be sent to velocity servos once
per period (docs/theory.md#two-rate). :func:`advance_dense` integrates one
period exactly as :meth:`gjmctl.plant.TorquePlant.advance` does (the same RK4
steps, fixed or error-controlled, :meth:`~gjmctl.plant.TorquePlant.advance_steps`)
and samples θ and θ̇ at evenly spaced instants inside it,
by cubic Hermite interpolation between the step ends: on a step [t_i, t_i + h]
with s = (t − t_i)/h,

    θ̇(t) = h₀₀(s) θ̇_i + h h₁₀(s) θ̈_i + h₀₁(s) θ̇_{i+1} + h h₁₁(s) θ̈_{i+1},
    h₀₀ = 2s³ − 3s² + 1,  h₁₀ = s³ − 2s² + s,  h₀₁ = −2s³ + 3s²,  h₁₁ = s³ − s²,

with θ̈ from the plant's ABA at the step ends (and θ likewise from θ, θ̇).
The interpolant is exact for cubics, its error O(h⁴): measured against the
plant at a 64× finer step on robot A at h = 2.5 ms under torques up to 50 N·m,
≤ 2.0e-8 rad/s mid-step (the rates vary by 1.1 rad/s inside the period) and
≤ 1.3e-9 at the step ends, the RK4 error itself (``tests/test_dense.py``).
The sampled instants need not be integrator steps, and the end state is the
one ``advance`` gives, bit for bit.

In a scenario, ``[simulation] dense_samples = N`` makes the simulation loop
record these samples every period (:data:`~gjmctl.record_schema.DENSE_CHANNELS`; a single robot on
the held-torque plant).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gjmctl.plant import PlantState, TorquePlant


class DenseOutput(NamedTuple):
    """One period of a held-torque plant, sampled inside."""

    state: PlantState
    """The state at the period's end (as :meth:`TorquePlant.advance` gives it)."""
    times: np.ndarray
    """Sampling instants from the period's start, j·duration/samples, shape (samples,) [s]."""
    theta: np.ndarray
    """θ at those instants, shape (samples, n) [rad]."""
    theta_dot: np.ndarray
    """θ̇ at those instants, shape (samples, n) [rad/s]."""


def hermite(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The cubic Hermite basis h₀₀, h₁₀, h₀₁, h₁₁ at s ∈ [0, 1] (module doc)."""
    s2, s3 = s * s, s * s * s
    return 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2


def advance_dense(
    plant: TorquePlant, state: PlantState, torque: np.ndarray, duration: float, samples: int
) -> DenseOutput:
    """Advance the plant over ``duration`` [s] with ``torque`` held, sampling it inside.

    Args:
        plant: A held-torque plant (its RK4 loop and ABA).
        state: The state at the period's start.
        torque: Joint torques held over the period [N·m].
        duration: The period [s].
        samples: Instants sampled, j·duration/samples for j = 0 … samples − 1.
    """
    instants, ends = plant.advance_steps(state, torque, duration)  # advance's steps
    angles = np.array([end.q[7:] for end in ends])
    rates = np.array([end.v[6:] for end in ends])
    accelerations = np.array([plant.acceleration(end.q, end.v, torque)[6:] for end in ends])
    times = duration * np.arange(samples) / samples
    index = np.clip(np.searchsorted(instants, times, side="right") - 1, 0, len(ends) - 2)
    step = (instants[index + 1] - instants[index])[:, None]
    s = (times - instants[index]) / step[:, 0]
    h00, h10, h01, h11 = (basis[:, None] for basis in hermite(s))
    theta = h00 * angles[index] + step * h10 * rates[index]
    theta = theta + h01 * angles[index + 1] + step * h11 * rates[index + 1]
    theta_dot = h00 * rates[index] + step * h10 * accelerations[index]
    theta_dot = theta_dot + h01 * rates[index + 1] + step * h11 * accelerations[index + 1]
    return DenseOutput(ends[-1], times, theta, theta_dot)
