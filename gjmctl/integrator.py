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

**Error control** (docs/theory.md#step-control). The classical tableau has a
free embedded third-order solution: with K₅ the algebra rate at the step's
end (Θ = the step's increment, x its new value; within a hold interval the
next step's first stage, "first same as last"), the weights
(1/6, 1/3, 1/3, 0, 1/6) are of order three, so the fourth-order step's local
error is estimated by (K₄ − K₅)/6 and h(F₄ − F₅)/6 (:func:`lie_rk4_pair`).
:func:`integrate_interval` steps a hold interval with it: a step is accepted
when the largest of these, in SI units (m, rad, m/s, rad/s, or kg·m/s and
kg·m²/s for a momentum), is at most the tolerance, and the next step follows
one rule, the same in the compiled plants (native/step_control.hpp): h·min(5,
max(0.2, 0.9 ε^(−1/4))), ε the estimate over the tolerance, never longer than
``max_step``, the rest of the interval split into equal steps no longer than
that, so the interval's end is met exactly and an interval without rejected
steps is the fixed-step grid. Where a step below :data:`SMALLEST_STEP` ×
``max_step`` would be needed (a motion that has left any tolerance behind: a
torque of 1e13 N·m, rates on their way to the divergence check) the rule gives
up on the interval and takes its rest in fixed steps (``StepCount.gave_up``);
the loop's divergence check and conservation monitor judge what follows.

**Compensated sums** (docs/theory.md#step-control). Each accepted step adds its increment
to the joint angles and to x; in floating point every such sum loses up to half an ulp of
the larger term, and over the hundreds of thousands of steps of a fast, long run that
rounding walks the momentum away (``coop_singular`` at 40 s: 3e-8 kg·m²/s). The held-torque
plants therefore add with Kahan's compensated sum: the rounding each step loses is kept
(:class:`Compensation`) and taken off the next increment, through a hold interval and into
the next one where it starts at the state the last ended on. The free flyers' poses move
by the exponential map and are not compensated; their rounding rotates the whole system,
which leaves its momentum's size alone.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import pinocchio as pin

#: field(q, x) -> (ξ, ẋ): the velocity of q (Pinocchio's v, shape (nv,)) and the rate of x.
Field = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def algebra_rate(
    theta: np.ndarray, velocity: np.ndarray, free_flyers: tuple[int, ...] = (0,)
) -> np.ndarray:
    """Θ̇ = ξ + ½[Θ, ξ] + (1/12)[Θ, [Θ, ξ]] on each free flyer, ξ on the joints.

    The bracket of se(3) for twists [v; ω] is [a, b] = (ω_a × v_b + v_a × ω_b,
    ω_a × ω_b), the commutator of their 4×4 forms: Pinocchio's motion cross
    product ``pin.Motion(a).cross(pin.Motion(b))``.

    Args:
        theta: Θ, the stage's Lie-algebra coordinates from q, shape (nv,).
        velocity: ξ at the stage, shape (nv,).
        free_flyers: Where each free flyer's six coordinates start in v: for a robot the
            root's alone, at 0; a capture scene adds its target's (:func:`free_flyers`).
    """
    rate = np.array(velocity, dtype=float)
    for start in free_flyers:
        block = slice(start, start + 6)
        base = pin.Motion(theta[block])
        once = base.cross(pin.Motion(velocity[block]))
        rate[block] += 0.5 * once.vector + base.cross(once).vector / 12.0
    return rate


def free_flyers(model: pin.Model) -> tuple[int, ...]:
    """Where each free-flyer joint's velocity starts in v, in joint order."""
    return tuple(
        model.idx_vs[j]
        for j in range(1, model.njoints)
        if model.joints[j].shortname() == "JointModelFreeFlyer"
    )


#: The default tolerance on each coordinate's local error estimate per step [m, rad, m/s, rad/s]
#: (docs/theory.md#step-control: every bundled run's momentum within 1e-8).
DEFAULT_TOLERANCE = 1e-13
#: The step controller's bounds on one change of the step, and its safety factor.
GROWTH, SHRINK, SAFETY = 5.0, 0.2, 0.9
#: Below this fraction of ``max_step`` the rule gives up on an interval (module doc).
SMALLEST_STEP = 1e-7


class StepControl(NamedTuple):
    """How the RKMK4 steps of a hold interval are chosen (module doc)."""

    max_step: float
    """The longest step h_max [s]: the fixed step's bound, or the adaptive steps' ceiling."""
    tolerance: float = DEFAULT_TOLERANCE
    """The bound on each coordinate's local error estimate (adaptive) [SI units]."""
    adaptive: bool = True
    """Error-controlled steps; ``False``: equal steps no longer than ``max_step``."""


class StepCount(NamedTuple):
    """Where an interval's error-controlled steps ended."""

    proposal: float
    """The step the controller proposes for the next interval [s]."""
    accepted: int
    """Steps accepted."""
    rejected: int
    """Steps rejected (tried again shorter)."""
    gave_up: int = 0
    """Intervals finished in fixed steps: the step would have fallen below its floor."""


def equal_steps(duration: float, longest: float) -> int:
    """How many equal steps, none longer than ``longest`` [s], make up ``duration`` [s]."""
    return max(1, math.ceil(duration / longest - 1e-9))


def next_step(step: float, ratio: float) -> float:
    """The step after one of ``step`` [s] whose error estimate is ``ratio`` × the tolerance.

    h·min(5, max(0.2, 0.9·ratio^(−1/4))): the exponent of a third-order estimate; a zero
    estimate grows the step fivefold.
    """
    if ratio <= 0.0:
        return GROWTH * step
    return step * min(GROWTH, max(SHRINK, SAFETY * ratio**-0.25))


class Compensation:
    """The rounding the compensated sums have lost so far (module doc): one plant's.

    Args:
        model: The plant's model: its one-coordinate (revolute) joints' angles are summed
            with compensation, the free flyers' poses are not.
    """

    def __init__(self, model: pin.Model) -> None:
        joints = [j for j in range(1, model.njoints) if model.nqs[j] == 1]
        self.angles = np.array([model.idx_qs[j] for j in joints], dtype=int)
        """Where the revolute joints' angles are in q."""
        self.rates = np.array([model.idx_vs[j] for j in joints], dtype=int)
        """Where their increments are in v (and in Θ)."""
        self._last: tuple[np.ndarray, np.ndarray, Lost] | None = None  # where it ended, lost

    def resume(self, q: np.ndarray, x: np.ndarray) -> Lost:
        """The rounding carried into an interval from (q, x).

        The last interval's where it ended at (q, x); else none (the state was set anew).
        """
        last = self._last
        if last is not None and np.array_equal(last[0], q) and np.array_equal(last[1], x):
            return last[2]
        return Lost(np.zeros(len(self.angles)), np.zeros(np.shape(x)))

    def keep(self, q: np.ndarray, x: np.ndarray, lost: Lost) -> None:
        """An interval ended at (q, x) having lost ``lost``."""
        self._last = (q, x, lost)


class Lost(NamedTuple):
    """What the compensated sums have lost to rounding (:class:`Compensation`)."""

    angles: np.ndarray
    """The joint angles' [rad], in :attr:`Compensation.angles` order."""
    x: np.ndarray
    """x's, shape of x."""


def lie_rk4_step(
    model: pin.Model,
    q: np.ndarray,
    x: np.ndarray,
    step: float,
    field: Field,
    flyers: tuple[int, ...] = (0,),
) -> tuple[np.ndarray, np.ndarray]:
    """One RKMK4 step of q̇ = q·ξ(q, x), ẋ = f(q, x) (module doc).

    The classical tableau: stages at Θ = 0, ½K₁, ½K₂, K₃ (K_i = h Θ̇_i) and
    x + 0, ½hF₁, ½hF₂, hF₃; the step applies (K₁ + 2K₂ + 2K₃ + K₄)/6 with
    ``pin.integrate`` and adds h(F₁ + 2F₂ + 2F₃ + F₄)/6 to x.

    Args:
        model: The Pinocchio model (its root joint a free flyer).
        q: Configuration, shape (nq,).
        x: The vector carried beside q (any shape; may be empty).
        step: Step h [s].
        field: ``field(q, x) -> (ξ, ẋ)``.
        flyers: Where each free flyer's six coordinates start in v (:func:`free_flyers`);
            the root's alone by default.

    Returns:
        q and x after the step.
    """
    q_next, x_next, _, _, _, _ = _rk4_stages(model, q, x, step, field, field(q, x), flyers)
    return q_next, x_next


def _rk4_stages(
    model: pin.Model,
    q: np.ndarray,
    x: np.ndarray,
    step: float,
    field: Field,
    first: tuple[np.ndarray, np.ndarray],
    flyers: tuple[int, ...],
    carried: tuple[Compensation, Lost] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, Lost | None]:
    """The four RKMK4 stages from ``first`` = field(q, x) (:func:`lie_rk4_step`).

    With ``carried`` (the plant's :class:`Compensation` and what it has lost so far) the
    step's increments are added to the joint angles and to x by compensated sums.

    Returns:
        q and x after the step; then Θ, the step's algebra increment, K₄ = h Θ̇₄ and F₄,
        the last stage's rate of x (what :func:`lie_rk4_pair` compares with the step's end);
        and what the compensated sums have lost after it (``None`` without ``carried``).
    """
    velocity, rate = first
    k1 = step * velocity  # the rate of Θ at Θ = 0 is ξ itself
    theta = 0.5 * k1
    velocity, rate2 = field(pin.integrate(model, q, theta), x + 0.5 * step * rate)
    k2 = step * algebra_rate(theta, velocity, flyers)
    theta = 0.5 * k2
    velocity, rate3 = field(pin.integrate(model, q, theta), x + 0.5 * step * rate2)
    k3 = step * algebra_rate(theta, velocity, flyers)
    theta = k3
    velocity, rate4 = field(pin.integrate(model, q, theta), x + step * rate3)
    k4 = step * algebra_rate(theta, velocity, flyers)
    theta = (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
    q_next = pin.integrate(model, q, theta)
    rise = step / 6.0 * (rate + 2.0 * rate2 + 2.0 * rate3 + rate4)
    if carried is None:
        return q_next, x + rise, theta, k4, rate4, None
    compensation, lost = carried
    # Kahan: take off what the earlier sums lost, keep what this one loses
    angles = q[compensation.angles]
    turn = theta[compensation.rates] - lost.angles
    q_next[compensation.angles] = angles + turn
    rise = rise - lost.x
    x_next = x + rise
    kept = Lost((q_next[compensation.angles] - angles) - turn, (x_next - x) - rise)
    return q_next, x_next, theta, k4, rate4, kept


def lie_rk4_pair(
    model: pin.Model,
    q: np.ndarray,
    x: np.ndarray,
    step: float,
    field: Field,
    first: tuple[np.ndarray, np.ndarray],
    flyers: tuple[int, ...] = (0,),
    carried: tuple[Compensation, Lost] | None = None,
) -> tuple[np.ndarray, np.ndarray, float, tuple[np.ndarray, np.ndarray], Lost | None]:
    """One RKMK4 step (:func:`lie_rk4_step`, the same arithmetic) and its error estimate.

    Args:
        model: The Pinocchio model (its root joint a free flyer).
        q: Configuration, shape (nq,).
        x: The vector carried beside q.
        step: Step h [s].
        field: ``field(q, x) -> (ξ, ẋ)``.
        first: ``field(q, x)``, already evaluated (the previous step's last).
        flyers: Where each free flyer's six coordinates start in v (:func:`free_flyers`);
            the root's alone by default.
        carried: The compensated sums' :class:`Compensation` and what they have lost so far.

    Returns:
        q and x after the step; the largest entry of the local error estimate
        (K₄ − K₅)/6, h(F₄ − F₅)/6 [the units of q's algebra and of x]; ``field`` at the
        step's end (the next step's first stage); and what the compensated sums have lost
        after the step (``None`` without ``carried``).
    """
    q_next, x_next, theta, k4, rate4, lost = _rk4_stages(
        model, q, x, step, field, first, flyers, carried
    )
    last = field(q_next, x_next)
    k5 = step * algebra_rate(theta, last[0], flyers)
    error = float(np.abs(k4 - k5).max(initial=0.0)) / 6.0
    if x.size:
        error = max(error, step * float(np.abs(rate4 - last[1]).max()) / 6.0)
    return q_next, x_next, error, last, lost


def integrate_interval(
    model: pin.Model,
    q: np.ndarray,
    x: np.ndarray,
    duration: float,
    field: Field,
    control: StepControl,
    proposal: float,
    ends: list[tuple[float, np.ndarray, np.ndarray]] | None = None,
    flyers: tuple[int, ...] = (0,),
    compensation: Compensation | None = None,
) -> tuple[np.ndarray, np.ndarray, StepCount]:
    """Error-controlled RKMK4 steps of q̇ = q·ξ(q, x), ẋ = f(q, x) over one hold interval.

    The rule of the module doc: each try splits the rest of the interval into equal
    steps no longer than min(proposal, ``max_step``) and takes the first; it is accepted
    when its error estimate is at most ``control.tolerance`` (or not finite: the state
    has stopped being finite, which the caller's divergence check reports), else tried
    again with the step :func:`next_step` gives.

    Args:
        model: The Pinocchio model (its root joint a free flyer).
        q: Configuration at the interval's start, shape (nq,).
        x: The vector carried beside q.
        duration: The interval [s].
        field: ``field(q, x) -> (ξ, ẋ)``, fixed over the interval (the held command).
        control: The step rule (``adaptive``).
        proposal: The step proposed by the previous interval [s] (``max_step`` at a run's
            start).
        ends: If given, each accepted step's (time from the interval's start [s], q, x) is
            appended to it.
        flyers: Where each free flyer's six coordinates start in v (:func:`free_flyers`);
            the root's alone by default.
        compensation: The plant's compensated sums (module doc), carried on from the last
            interval where this one starts at its end; none by default.

    Returns:
        q and x at the interval's end, and the proposal and step counts.

    A step shorter than :data:`SMALLEST_STEP` × ``max_step`` is never tried: the rest of
    the interval is then taken in equal steps no longer than ``max_step``, whatever their
    estimates (module doc), and counted in ``gave_up``.
    """
    remaining, accepted, rejected = duration, 0, 0
    first = field(q, x)
    lost = None if compensation is None else compensation.resume(q, x)

    def attempt(step: float) -> tuple:
        carried = None if compensation is None else (compensation, lost)
        return lie_rk4_pair(model, q, x, step, field, first, flyers, carried)

    def ended(count: StepCount) -> tuple[np.ndarray, np.ndarray, StepCount]:
        if compensation is not None:
            compensation.keep(q, x, lost)
        return q, x, count

    while True:
        pieces = equal_steps(remaining, min(proposal, control.max_step))
        step = remaining / pieces
        if step < SMALLEST_STEP * control.max_step:  # the rest in fixed steps
            rest = equal_steps(remaining, control.max_step)
            fixed = remaining / rest
            for _ in range(rest):
                q, x, _, first, lost = attempt(fixed)
                remaining = remaining - fixed
                if ends is not None:
                    ends.append((duration - remaining, q, x))
            return ended(StepCount(control.max_step, accepted + rest, rejected, 1))
        q_next, x_next, error, last, lost_next = attempt(step)
        ratio = error / control.tolerance
        if ratio <= 1.0 or not math.isfinite(ratio):
            accepted += 1
            q, x, first, lost, remaining = q_next, x_next, last, lost_next, remaining - step
            proposal = next_step(step, ratio) if math.isfinite(ratio) else step
            if ends is not None:
                ends.append((duration - remaining, q, x))
            if pieces == 1:
                return ended(StepCount(proposal, accepted, rejected))
        else:
            rejected += 1
            proposal = next_step(step, ratio)
