"""Fourth-order Runge–Kutta on the configuration manifold (docs/theory.md#lie-group-rk4).

Every plant integrates a configuration ``q`` of a model whose root is a free
flyer: q = (base placement in SE(3), joint angles in Rⁿ), with the velocity
``ξ`` in Pinocchio's convention (the base twist ``[v_B; ω_B]`` in the base's
LOCAL frame, then the joint rates), so that q̇ = q·ξ. Some plants carry a
vector ``x`` beside q (the velocity v for the torque plants, the momentum for
a cooperative velocity-servo plant): ẋ = f(q, x).

Classical RK4 applied to q through ``pin.integrate`` — the stages reached
from q with the weighted velocities, the step applied once with their
average — is fourth order in the joint angles but only **second order in the
base pose**: it treats SE(3) as if its velocities commuted. The
Runge–Kutta–Munthe-Kaas method (RKMK4) writes each stage as
q_i = q ∘ exp(Θ_i) and integrates the Lie-algebra coordinates Θ, whose rate is
not ξ but

    Θ̇ = dexp⁻¹_{−Θ}(ξ) = ξ + ½[Θ, ξ] + (1/12)[Θ, [Θ, ξ]] + …,

with [·, ·] the Lie bracket of se(3) (the spatial cross product of twists,
``pin.Motion.cross``); the joints are abelian and keep ξ. Truncated after the
second bracket the method keeps the classical tableau's order four (the
neglected terms are O(h⁴) in each stage rate, O(h⁵) in a step); measured:
base position, base orientation and joints all converge at order 4.0
(``tests/test_integrator.py``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

#: field(q, x) -> (ξ, ẋ): the velocity of q (Pinocchio's v, shape (nv,)) and the rate of x.
Field = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def algebra_rate(theta: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Θ̇ = ξ + ½[Θ, ξ] + (1/12)[Θ, [Θ, ξ]] on the root free flyer, ξ on the joints.

    The bracket of se(3) for twists [v; ω] is [a, b] = (ω_a × v_b + v_a × ω_b,
    ω_a × ω_b), the commutator of their 4×4 forms: Pinocchio's motion cross
    product ``pin.Motion(a).cross(pin.Motion(b))``.

    Args:
        theta: Θ, the stage's Lie-algebra coordinates from q, shape (nv,).
        velocity: ξ at the stage, shape (nv,).
    """
    base = pin.Motion(theta[:6])
    once = base.cross(pin.Motion(velocity[:6]))
    rate = np.array(velocity, dtype=float)
    rate[:6] += 0.5 * once.vector + base.cross(once).vector / 12.0
    return rate


def lie_rk4_step(
    model: pin.Model, q: np.ndarray, x: np.ndarray, step: float, field: Field
) -> tuple[np.ndarray, np.ndarray]:
    """One RKMK4 step of q̇ = q·ξ(q, x), ẋ = f(q, x) (module doc).

    The classical tableau: stages at Θ = 0, ½K₁, ½K₂, K₃ (K_i = h Θ̇_i) and
    x + 0, ½hF₁, ½hF₂, hF₃; the step applies (K₁ + 2K₂ + 2K₃ + K₄)/6 with
    ``pin.integrate`` and adds h(F₁ + 2F₂ + 2F₃ + F₄)/6 to x.

    Args:
        model: The Pinocchio model (its root joint a free flyer; no other).
        q: Configuration, shape (nq,).
        x: The vector carried beside q (any shape; may be empty).
        step: Step h [s].
        field: ``field(q, x) -> (ξ, ẋ)``.

    Returns:
        q and x after the step.
    """
    velocity, rate = field(q, x)
    k1 = step * velocity  # the rate of Θ at Θ = 0 is ξ itself
    theta = 0.5 * k1
    velocity, rate2 = field(pin.integrate(model, q, theta), x + 0.5 * step * rate)
    k2 = step * algebra_rate(theta, velocity)
    theta = 0.5 * k2
    velocity, rate3 = field(pin.integrate(model, q, theta), x + 0.5 * step * rate2)
    k3 = step * algebra_rate(theta, velocity)
    theta = k3
    velocity, rate4 = field(pin.integrate(model, q, theta), x + step * rate3)
    k4 = step * algebra_rate(theta, velocity)
    q_next = pin.integrate(model, q, (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0)
    return q_next, x + step / 6.0 * (rate + 2.0 * rate2 + 2.0 * rate3 + rate4)
