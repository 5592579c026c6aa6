"""The tuned design: each gain block chosen for settling, checked on its own run (§tuned-design).

:func:`tuned_suggestion` starts from a scenario's design
(:func:`~gjmctl.design.suggest.design_scenario`) and

1. chooses the gains predicted to settle fastest within the limits from their frozen
   loops (:func:`~gjmctl.design.fastest.fastest`) at :data:`CONFIGURATIONS`
   configurations of the motion read, runs them, adds that run's configurations and its
   torque amplification, and chooses again — at most :data:`ROUNDS` times, until a run
   keeps the margin and the torques;
2. brings the last run within them by a common scale of the free blocks, each scale
   verified by a run (:func:`within_limits`): μ is linear in it and the torques about
   quadratic along the same motion;
3. runs the uniform scaling's checked suggestion
   (:func:`~gjmctl.design.verify.checked_suggestion`); where the tuned run takes a joint
   out of its limits that the uniform one keeps, moves the tuned gains toward the
   uniform ones until it does not (:func:`toward`);
4. runs the scenario's own gains (where its motion read ran through) and writes the
   fastest to settle of the three among those that keep the margin, the torques and the
   joint limits — so the design is never slower than the uniform scaling or the
   scenario's gains;
5. with a settling time asked, slows the written gains down by a common scale until their
   run settles within it (:func:`slowed`).

The corrections, each verified by a run, are :mod:`gjmctl.design.adjust`'s; what binds
is read from the written run (:func:`~gjmctl.design.adjust.binding`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any, NamedTuple

import numpy as np

from gjmctl.control.task import task_error
from gjmctl.design.adjust import (
    Progress,
    RunCounter,
    accurate,
    binding,
    slowed,
    toward,
    within_limits,
)
from gjmctl.design.approach import start_approach
from gjmctl.design.fastest import Choice, check_kept, describe, fastest
from gjmctl.design.frozen import frozen_loops
from gjmctl.design.gain_blocks import GainBlocks, gain_blocks
from gjmctl.design.inside import Limits
from gjmctl.design.suggest import ScenarioDesign, scenario_delay
from gjmctl.design.trials import Trial, better, trial
from gjmctl.design.verify import checked_suggestion, torque_limits
from gjmctl.exceptions import GainError
from gjmctl.sim.build import build
from gjmctl.sim.spec import Scenario

#: Configurations of each motion the search evaluates (evenly spaced, first and last kept).
CONFIGURATIONS = 24
#: Configurations the search evaluates at most: the last run's and evenly spaced earlier ones.
MOST_CONFIGURATIONS = 48
#: Searches (each followed by a run) at most.
ROUNDS = 3
#: What a tuned suggestion may write, best first in a tie.
SOURCES = ("tuned gains", "uniform scaling", "scenario's gains")


class TunedSuggestion(NamedTuple):
    """The tuned design's suggestion, its run and the runs it was compared with."""

    scenario: Scenario
    """The scenario to write (:func:`~gjmctl.design.suggest.write_scenario`)."""
    written: str
    """Which gains it holds: one of :data:`SOURCES`."""
    run: Trial
    """Its run."""
    tuned: Trial
    """The tuned gains' run (within the limits, before any slow-down)."""
    uniform: Trial
    """The uniform scaling's checked suggestion's run."""
    uniform_scale: float
    """The uniform scaling's gain scale κ (within the torque limits) [-]."""
    own: Trial | None
    """The scenario's own gains' run, where their motion read ran through (else ``None``)."""
    choice: Choice
    """What the frozen loops of the written run's motion show for the tuned gains."""
    blocks: GainBlocks
    """The gain blocks, and which were kept."""
    joints: tuple[str, ...]
    """The joint names, in torque order."""
    limits: np.ndarray
    """Each joint's torque limit, shape (n,); ``inf`` where none [N·m]."""
    limit_kinds: tuple[str, ...]
    """Each limit's source: ``"effort limit"`` or ``"[digital] torque_limit"``."""
    margin: float
    """The design margin m [-]."""
    settle: float | None
    """The settling time asked [s]; ``None``: the fastest."""
    binds: tuple[str, ...]
    """What the written run reaches (:func:`binding`)."""
    factors: np.ndarray
    """The tuned gains as factors on the scenario's (:class:`GainBlocks`)."""
    runs: int
    """Runs made (the design's own first run not counted)."""
    limits_kept: Limits
    """The limits it was designed for (the margin, the torques, the damping ratio asked)."""
    nominal_drift: float
    """The momentum drift of the scenario's run the design read [kg·m/s, kg·m²/s]."""

    @property
    def period(self) -> float:
        """Its control period T [s]."""
        return self.scenario.simulation.period


def tuned_suggestion(
    result: ScenarioDesign,
    keep: Iterable[str] = (),
    settle: float | None = None,
    damping_ratio: float | None = None,
    note: str = "",
    progress: Progress | None = None,
    seeds: Iterable[np.ndarray] = (),
) -> TunedSuggestion:
    """The tuned suggestion for a scenario's design (module doc).

    Args:
        result: The design (:func:`~gjmctl.design.suggest.design_scenario`).
        keep: Gain blocks kept as the scenario has them (``kL``, ``kA``, ``KL``, ``KA``,
            ``joint_damping``).
        settle: A settling time asked [s] (> 0); default: the fastest.
        damping_ratio: The smallest damping ratio asked of every mode, in (0, 1] [-].
        note: Words added to the suggested scenario's description.
        progress: Told ``progress(done, total)`` after each search and run.
        seeds: Factors the first search also starts from (:func:`~gjmctl.design.fastest.fastest`).

    Raises:
        GainError: A bad block name, settling time or damping ratio, or kept blocks that
            alone break the margin or a torque limit.
    """
    if settle is not None and not (math.isfinite(settle) and settle > 0.0):
        raise GainError(f"the settling time asked must be a time in s > 0, got {settle!r}")
    if damping_ratio is not None and not 0.0 < damping_ratio <= 1.0:
        raise GainError(f"the damping ratio asked must be in (0, 1], got {damping_ratio!r}")
    scenario, design = result.scenario, result.design
    setup = build(scenario)
    start = setup.robot.state_from_qv(setup.initial.q, setup.initial.v)
    blocks = gain_blocks(setup.controller, scenario.controller, start.reduced_inertia,
                         design.period, keep)  # fmt: skip
    joints, torques, kinds = torque_limits(scenario)
    target = setup.trajectory.target(0.0)
    limits = Limits(
        design.period,
        design.delay,
        design.margin,
        torques,
        start_torque(setup.controller, start, target),
        1.0,
        start_approach(setup.controller, start, target),
        damping_ratio,
        joints,
    )
    counter = RunCounter(progress, 2 * ROUNDS + 3)  # searches and runs
    configurations = _spaced(result.motion.q)
    loops = frozen_loops(setup.robot, configurations)
    check_kept(loops, blocks, limits)
    candidate = _candidates(result, blocks, note, counter)
    factors = None
    for _ in range(ROUNDS):
        searched = configurations
        if factors is not None:
            loops = frozen_loops(setup.robot, searched)
        choice = fastest(loops, blocks, limits, factors, seeds if factors is None else ())
        counter.step()
        factors = choice.factors
        tried = candidate(factors)
        limits = limits._replace(amplification=_amplification(tried, limits, factors))
        configurations = np.vstack(
            (_spaced(configurations, MOST_CONFIGURATIONS - CONFIGURATIONS), _spaced(tried.q))
        )
        if tried.keeps(design.margin, torques):
            break
    factors, tuned = within_limits(blocks, limits, factors, tried, candidate)
    checked = checked_suggestion(result, "gains", note)
    uniform = trial(checked.scenario)
    counter.step()
    if not set(tuned.joint_limits) <= set(uniform.joint_limits):
        factors, tuned = toward(
            blocks, limits, (factors, tuned), checked.scale, uniform.joint_limits, candidate
        )
    runs = {SOURCES[0]: tuned} if blocks.keep else {SOURCES[0]: tuned, SOURCES[1]: uniform}
    if result.motion.scale == 1.0:  # the scenario's own gains ran through
        runs[SOURCES[2]] = trial(_own(result, note))
        counter.step()
    written = _fastest_fitting(runs, design.margin, torques, uniform.joint_limits)
    read = np.vstack((searched, _spaced(tuned.q)))  # what the last search and the run saw
    choice = describe(frozen_loops(setup.robot, read), blocks, limits, factors, 0)
    fastest_run = runs[written]
    suggestion = TunedSuggestion(
        scenario=fastest_run.scenario,
        written=written,
        run=fastest_run,
        tuned=tuned,
        uniform=uniform,
        uniform_scale=checked.scale,
        own=runs.get(SOURCES[2]),
        choice=choice,
        blocks=blocks,
        joints=joints,
        limits=torques,
        limit_kinds=kinds,
        margin=design.margin,
        settle=None,
        binds=(),
        factors=factors,
        runs=counter.done,
        limits_kept=limits,
        nominal_drift=result.motion.momentum_drift,
    )
    return settled_within(suggestion, settle, counter)


def settled_within(
    suggestion: TunedSuggestion, settle: float | None, counter: RunCounter | None = None
) -> TunedSuggestion:
    """``suggestion`` slowed down to settle just within ``settle``, and what binds.

    :func:`slowed` where it settles sooner than ``settle``, as it is otherwise (or without
    ``settle``); :func:`binding` for what its run reaches.
    """
    counter = counter or RunCounter(None, 0)
    before = counter.done
    run = suggestion.run
    if settle is not None and run.settled and run.settling_time < settle:
        run = slowed(run, settle, counter)
    run = accurate(run, suggestion.nominal_drift, counter)
    choice = suggestion.choice if suggestion.written == SOURCES[0] else None
    binds = binding(run, suggestion.limits_kept, suggestion.joints, suggestion.limit_kinds,
                    settle, choice)  # fmt: skip
    return suggestion._replace(
        scenario=run.scenario,
        run=run,
        settle=settle,
        binds=binds,
        runs=suggestion.runs + counter.done - before,
    )


def start_torque(law: Any, state: Any, target: Any) -> np.ndarray:
    """J*ᵀ K_e ē(0) per unit factor of k_L (row 0) and of k_A (row 1), shape (2, n) [N·m].

    At rest the law's torque is its stiffness part alone (the damping acts on θ̇ = 0).
    """
    errors = task_error(state, target, law.split, law.eL_max, law.eA_max)
    gjm, gains = state.gjm, law.gains
    linear = gains.position_stiffness * gjm[law.split.linear].T @ errors.linear
    angular = gains.orientation_stiffness * gjm[law.split.angular].T @ errors.angular
    return np.vstack((linear, angular))


def _candidates(
    result: ScenarioDesign, blocks: GainBlocks, note: str, counter: RunCounter
) -> Callable[[np.ndarray], Trial]:
    """``candidate(factors)``: the run of the scenario with the gains ``factors`` choose.

    The scenario is named and described as the tuned design's, and holds the delay
    designed for where that is not the scenario's.
    """
    scenario, design = result.scenario, result.design
    fixed: dict[str, Any] = {"name": f"{scenario.name}_designed"}
    if design.delay != scenario_delay(scenario):
        fixed["digital.delay"] = design.delay
    if result.duration is not None:
        fixed["simulation.duration"] = result.duration
    words = f"tuned, margin {design.margin:g}" + (
        f", delay {design.delay:g} T" if design.delay else ""
    )
    kept = f", {', '.join(sorted(blocks.keep))} kept" if blocks.keep else ""

    def candidate(factors: np.ndarray) -> Trial:
        gains = blocks.overrides(factors)
        what = ", ".join(f"{key.split('.')[1]} {_short(value)}" for key, value in gains.items())
        description = (
            f"{scenario.name} designed by gjmctl design ({words}{kept}{note}): each gain block "
            f"chosen for settling at T = {design.period:g} s: {what}"
        )
        tried = trial(scenario.with_overrides({**gains, **fixed, "description": description}))
        counter.step()
        return tried

    return candidate


def _own(result: ScenarioDesign, note: str) -> Scenario:
    """The scenario with its own gains, named and described as the design's suggestion."""
    scenario = result.scenario
    overrides: dict[str, Any] = {
        "name": f"{scenario.name}_designed",
        "description": f"{scenario.name} designed by gjmctl design (tuned{note}): the "
        "scenario's own gains, which settle first",
    }
    if result.duration is not None:
        overrides["simulation.duration"] = result.duration
    return scenario.with_overrides(overrides)


def _short(value: Any) -> str:
    """A gain for a description: 4 significant digits, lists in brackets."""
    if isinstance(value, list):
        return "[" + ", ".join(_short(item) for item in value) + "]"
    return f"{value:.4g}"


def _amplification(tried: Trial, limits: Limits, factors: np.ndarray) -> float:
    """The run's largest torque over its limit, over the start torque's largest (≥ 1).

    A run that diverged tells nothing of the torques of one that does not: the last
    amplification is kept.
    """
    start = np.abs(factors[0] * limits.start_torque[0] + factors[1] * limits.start_torque[1])
    modelled = float(np.max(start / limits.torque_limits))
    measured = float(np.max(tried.peak_torque / limits.torque_limits))
    if not (tried.complete and modelled > 0.0 and math.isfinite(measured)):
        return limits.amplification
    return max(1.0, measured / modelled)


def _fastest_fitting(
    runs: dict[str, Trial], margin: float, torques: np.ndarray, joints: tuple[str, ...]
) -> str:
    """The source whose run settles first among those that keep the limits.

    The limits are the margin, the torques and the joint limits the uniform scaling's run
    keeps; where no run keeps them, all runs count.
    """
    fitting = [
        source
        for source, run in runs.items()
        if run.keeps(margin, torques) and set(run.joint_limits) <= set(joints)
    ] or list(runs)
    written = fitting[0]
    for source in fitting[1:]:
        if better(runs[source], runs[written]):
            written = source
    return written


def _spaced(configurations: np.ndarray, count: int = CONFIGURATIONS) -> np.ndarray:
    """At most ``count`` rows of ``configurations``, evenly spaced, the first and last kept."""
    index = np.unique(np.linspace(0, len(configurations) - 1, count).round().astype(int))
    return configurations[index]
