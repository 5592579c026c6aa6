"""Corrections of a tuned design, each verified by a run (§tuned-design).

* :func:`within_limits` — the free blocks scaled until the run keeps μ ≤ 2m and the
  torque limits;
* :func:`toward` — the tuned gains moved toward the uniform scaling's until the run keeps
  the joint limits the uniform one keeps;
* :func:`slowed` — the gains slowed down to settle just within a time asked;
* :func:`accurate` — the plant's RK4 step halved until the momentum drift is the
  scenario's run's order;
* :func:`binding` — what the written run reaches.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from gjmctl.design.fastest import Choice
from gjmctl.design.gain_blocks import GainBlocks
from gjmctl.design.inside import Limits
from gjmctl.design.scaling import scaled_gains
from gjmctl.design.trials import Trial, trial
from gjmctl.design.verify import drift_grew

#: Runs of the common-scale correction at most.
CORRECTIONS = 6

#: The correction aims this fraction below the margin and the limits [-].
AIM = 1e-3

#: Runs of the move toward the uniform scaling that keeps the joint limits.
TOWARD_RUNS = 3

#: Halvings of the plant's RK4 step at most, for a run that lost the plant's accuracy.
FINER = 3

#: Runs of the slow-down to a settling time asked at most.
SLOWING_RUNS = 6

#: A settling time within this fraction below the one asked is close enough [-].
SETTLE_TOLERANCE = 0.05

#: Closeness to a limit at which the written run is said to reach it [-].
REACHES = 0.01

#: A smallest damping ratio within this factor of the one asked reaches it (the search
#: keeps it as a penalty, and the run's motion differs from the one searched) [-].
RATIO_REACHES = 1.1

#: ``progress(done, total)`` of the searches and runs made.
Progress = Callable[[int, int], None]


class RunCounter:
    """Counts searches and runs, telling ``progress(done, total)``; the total grows if passed."""

    def __init__(self, progress: Progress | None, total: int) -> None:
        self.progress, self.total, self.done = progress, total, 0

    def step(self) -> None:
        """One more search or run done."""
        self.done += 1
        self.total = max(self.total, self.done)
        if self.progress is not None:
            self.progress(self.done, self.total)


def within_limits(
    blocks: GainBlocks,
    limits: Limits,
    factors: np.ndarray,
    tried: Trial,
    candidate: Callable[[np.ndarray], Trial],
) -> tuple[np.ndarray, Trial]:
    """``factors`` scaled (free blocks) until their run keeps μ ≤ 2m and the torque limits.

    Each scale is m(1 − :data:`AIM`)·2/μ_peak or (1 − :data:`AIM`)·√(limit/τ_peak) of the
    last run, whichever is smaller (μ is linear in it along the same motion, the torques
    about quadratic), and is verified by a run; a run that diverged halves the gains.
    """
    for _ in range(CORRECTIONS):
        if tried.keeps(limits.margin, limits.torque_limits):
            break
        scale = 0.5
        if tried.complete:
            torque = float(np.max(tried.peak_torque / limits.torque_limits))
            scale = min(
                1.0,
                2.0 * limits.margin * (1.0 - AIM) / tried.peak_damping_margin,
                (1.0 - AIM) / math.sqrt(torque) if torque > 0.0 else 1.0,
            )
        factors = blocks.scaled(factors, scale)
        tried = candidate(factors)
    return factors, tried


def toward(
    blocks: GainBlocks,
    limits: Limits,
    tuned: tuple[np.ndarray, Trial],
    scale: float,
    allowed: tuple[str, ...],
    candidate: Callable[[np.ndarray], Trial],
) -> tuple[np.ndarray, Trial]:
    """The tuned factors moved toward the uniform scaling's until the run keeps the joint limits.

    The factors f_λ = f^(1−λ) f_u^λ (f_u: the free blocks scaled by the uniform scaling's
    κ, whose run keeps every joint but those ``allowed``) are bisected in λ over
    :data:`TOWARD_RUNS` runs; the nearest to the tuned ones whose run keeps the joint
    limits, the margin and the torques is kept, the tuned ones (``tuned``: factors and
    run) where none does.
    """
    factors = tuned[0]
    target = blocks.scaled(np.ones(len(factors)), scale)
    low, high, best = 0.0, 1.0, tuned
    for _ in range(TOWARD_RUNS):
        middle = 0.5 * (low + high)
        moved = np.exp((1.0 - middle) * np.log(factors) + middle * np.log(target))
        tried = candidate(moved)
        keeps = tried.keeps(limits.margin, limits.torque_limits)
        if keeps and set(tried.joint_limits) <= set(allowed):
            high, best = middle, (moved, tried)
        else:
            low = middle
    return best


def slowed(run: Trial, settle: float, counter: RunCounter) -> Trial:
    """``run``'s gains scaled down (every block) until it settles just within ``settle``.

    A common scale κ runs the motion about 1/κ times slower (:mod:`~gjmctl.design.scaling`),
    so each guess is κ times the last run's settling time over the middle of the window
    [(1 − :data:`SETTLE_TOLERANCE`) settle, settle] (κ ≤ 1: never faster than ``run``), and is
    verified by a run; the slowest run that settles within ``settle`` is kept.
    """
    aim = (1.0 - 0.5 * SETTLE_TOLERANCE) * settle
    best, last, scale = run, run, 1.0
    for _ in range(SLOWING_RUNS):
        scale = min(1.0, scale * (last.settling_time / aim if last.settled else 1.5))
        slower = run.scenario.with_overrides(scaled_gains(run.scenario.controller, scale))
        last = trial(slower)
        counter.step()
        if last.settled and best.settling_time < last.settling_time <= settle:
            best = last
        if best.settling_time >= (1.0 - SETTLE_TOLERANCE) * settle:
            break
    return best


def accurate(run: Trial, nominal: float, counter: RunCounter) -> Trial:
    """``run`` with its plant's RK4 step halved until its momentum drift is the scenario's order.

    Halved while the drift is far above the scenario's run's
    (:func:`~gjmctl.design.verify.drift_grew`), at most :data:`FINER` times: gains faster
    than the scenario's run its motion faster, with more drift per RK4 step. Each step is
    verified by a run; the last is kept where none is accurate enough.
    """
    for _ in range(FINER):
        if not (run.complete and drift_grew(run.momentum_drift, nominal)):
            break
        simulation = run.scenario.simulation
        step = 0.5 * (simulation.max_step or simulation.period)
        run = trial(run.scenario.with_overrides({"simulation.max_step": step}))
        counter.step()
    return run


def binding(
    run: Trial,
    limits: Limits,
    joints: tuple[str, ...],
    kinds: tuple[str, ...],
    settle: float | None,
    choice: Choice | None,
) -> tuple[str, ...]:
    """What the written run reaches, within :data:`REACHES`.

    E.g. ``("damping margin (mu 1.598)", "effort limit of wrist_1_joint (28 N·m)")``; also
    the settling time asked and, for tuned gains (``choice``), the spectral radius's margin
    and the damping ratio asked; ``("none: ...",)`` if none (the search's optimum lies
    inside the limits).
    """
    found = []
    if settle is not None and run.settled and run.settling_time >= (1 - SETTLE_TOLERANCE) * settle:
        found.append(f"the settling time asked ({settle:g} s)")
    margin = limits.margin
    peak = max(run.peak_damping_margin, choice.damping_margin if choice is not None else 0.0)
    if peak >= 2.0 * margin * (1.0 - REACHES):
        found.append(f"damping margin (mu {peak:.4g})")
    if choice is not None and choice.radius_reached:
        found.append(f"spectral radius (radius 1 at T/{margin:g})")
    for name, kind, peak, limit in zip(
        joints, kinds, run.peak_torque, limits.torque_limits, strict=True
    ):
        if peak >= (1.0 - REACHES) * limit:
            found.append(f"{kind} of {name} ({limit:.4g} N·m)")
    asked = limits.damping_ratio
    if choice is not None and asked is not None and choice.damping_ratio <= asked * RATIO_REACHES:
        found.append(f"damping ratio asked ({asked:g})")
    return tuple(found) or ("none: the fastest the frozen loops allow",)
