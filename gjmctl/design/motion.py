"""μ, det J* and σ_min along a scenario's motion (§design).

The motion is the configurations of a run of the scenario on its own plant.
A run that diverges keeps its configurations up to the divergence
(:class:`~gjmctl.exceptions.DivergenceError` ``.record``), but those end in
the divergence itself; the run is then repeated with its gains scaled down
(:mod:`gjmctl.design.scaling`) from the μ it met, until one runs through, and
that run's motion is used (and only its warnings, e.g. joint limits, are told).
:func:`motion_profile` evaluates any robot model (the scenario's, or a dispersed
one) at the configurations of a motion.
"""

from __future__ import annotations

import warnings
from typing import Any, NamedTuple

import numpy as np

from gjmctl.control.transpose import TransposeLaw
from gjmctl.design.linear import joint_gains
from gjmctl.design.scaling import scaled_gains
from gjmctl.exceptions import DivergenceError, ScenarioError
from gjmctl.record import RunRecord
from gjmctl.robot import Robot
from gjmctl.sim.build import build
from gjmctl.sim.loop import run
from gjmctl.sim.spec import Scenario
from gjmctl.summary import summarize

#: Runs tried before giving up on a scenario that keeps diverging.
ATTEMPTS = 4
#: μ a scaled-down retry aims at (with at least a halving of the gains each time).
RETRY_MARGIN = 1.6


class Motion(NamedTuple):
    """Configurations of the scenario's robot along one run (§design)."""

    time: np.ndarray
    """Instants kT of the configurations, shape (k,) [s]."""
    q: np.ndarray
    """Pinocchio configurations [p_B, quat_B, θ], shape (k, nq)."""
    scale: float
    """The gain scale κ of the run they come from (1: the scenario's gains) [-]."""
    diverged: tuple[str, ...]
    """The status of each run that diverged before this one (empty if none did)."""
    peak_torque: np.ndarray = np.zeros(0)
    """max_k |τ_i(k)| of the run's commanded torque per joint, shape (n,) [N·m]."""
    momentum_drift: float = float("nan")
    """max_k of the run's largest change of a P or L component (the plant's accuracy)
    [kg·m/s, kg·m²/s]."""


class MotionProfile(NamedTuple):
    """What the design reads at each configuration of a motion (§design)."""

    time: np.ndarray
    """Instants of the configurations, shape (k,) [s]."""
    damping_margin: np.ndarray
    """μ(k) at the scenario's period with its gains (scale 1), shape (k,) [-]."""
    determinant: np.ndarray
    """det J*, shape (k,) (NaN if J* is not square) [task units]."""
    min_singular: np.ndarray
    """σ_min(J*), shape (k,) [task units]."""
    inertia: np.ndarray
    """H*, shape (k, n, n) [kg·m²]."""
    stiffness: np.ndarray
    """K_p = J*ᵀK_eJ* at scale 1, shape (k, n, n) [N·m/rad]."""
    damping: np.ndarray
    """K_v = J*ᵀK_dJ* + D at scale 1, shape (k, n, n) [N·m·s/rad]."""


def check_designable(scenario: Scenario) -> None:
    """Refuse what the design rule does not cover, naming the key and the valid values.

    Raises:
        ScenarioError: A cooperative scenario, a plant other than the
            held-torque one, or a law other than the transpose-type ones.
    """
    where = scenario.where
    if scenario.coop is not None:
        raise ScenarioError(f"{where}: [coop]: the design covers single-robot scenarios only")
    if scenario.simulation.plant != "torque":
        raise ScenarioError(
            f"{where}: [simulation] plant = {scenario.simulation.plant!r}: the design covers "
            "the held-torque plant only; valid: 'torque'"
        )
    if scenario.controller.law not in ("transpose", "tracking"):
        raise ScenarioError(
            f"{where}: [controller] law = {scenario.controller.law!r}: the design covers the "
            "transpose-type laws only; valid: 'transpose', 'tracking'"
        )


def run_motion(scenario: Scenario, duration: float | None = None) -> Motion:
    """The configurations of a run of ``scenario`` (module doc), every control step.

    Args:
        scenario: A single-robot held-torque scenario with a transpose-type law.
        duration: Run length [s]; default the scenario's.

    Raises:
        ScenarioError: The scenario is not one the design covers (:func:`check_designable`).
        DivergenceError: Every run diverged (after :data:`ATTEMPTS` tries).
    """
    check_designable(scenario)
    scale, diverged, last = 1.0, [], None
    base = {} if duration is None else {"simulation.duration": duration}
    for _ in range(ATTEMPTS):
        overrides = {**base, **(scaled_gains(scenario.controller, scale) if scale != 1 else {})}
        attempt = scenario.with_overrides(overrides) if overrides else scenario
        with warnings.catch_warnings(record=True) as caught:  # told for the run that is used
            warnings.simplefilter("always")
            try:
                record = run(build(attempt))
            except DivergenceError as error:
                last = error.record
                diverged.append(str(last.meta.get("status")))
                scale *= _retry_factor(last)
                continue
        for warning in caught:
            warnings.warn_explicit(
                warning.message, warning.category, warning.filename, warning.lineno
            )
        summary = summarize(record)
        return Motion(
            record["time"],
            record["q"],
            scale,
            tuple(diverged),
            summary.peak_torque,
            summary.momentum_drift,
        )
    raise DivergenceError(
        f"{scenario.where}: every run diverged, the last with the gains scaled by {scale:.3g}: "
        f"{diverged[-1]}",
        last,
    )


def _retry_factor(record: RunRecord) -> float:
    """How much to scale the gains down after a diverged run: at least by half."""
    margins = record["damping_margin"][: max(1, record.steps // 2)]
    peak = float(np.nanmax(margins)) if np.isfinite(margins).any() else np.inf
    return min(0.5, RETRY_MARGIN / peak)


def sample(motion: Motion, samples: int) -> Motion:
    """At most ``samples`` configurations of ``motion``, evenly spaced, the first and last kept."""
    count = len(motion.time)
    if count <= samples:
        return motion
    index = np.unique(np.linspace(0, count - 1, samples).round().astype(int))
    return motion._replace(time=motion.time[index], q=motion.q[index])


def motion_profile(robot: Robot, law: Any, motion: Motion, period: float) -> MotionProfile:
    """μ, det J*, σ_min and the frozen loop's matrices of ``robot`` along ``motion``.

    Args:
        robot: The model to evaluate (the scenario's, or another one of the same
            joints and frame, e.g. a dispersed one).
        law: A transpose-type law (its nominal gains and joint damping).
        motion: The configurations (e.g. :func:`sample` of :func:`run_motion`).
        period: The period T μ is given for [s].

    Raises:
        ScenarioError: ``law`` is not a transpose-type law.
    """
    if not isinstance(law, TransposeLaw):
        raise ScenarioError(
            f"the design needs a transpose-type law (TransposeLaw, TrackingLaw), got "
            f"{type(law).__name__}"
        )
    margins, determinants, singular, inertias, stiffnesses, dampings = ([] for _ in range(6))
    for q in motion.q:
        state = robot.state_at(q)  # at rest: μ and the frozen loop depend on q only
        gains = joint_gains(state, law)
        margins.append(law.damping_margin(state, period))
        measures = state.singularity
        determinants.append(measures.determinant)
        singular.append(measures.smallest_singular_value)
        inertias.append(state.reduced_inertia)
        stiffnesses.append(gains.stiffness)
        dampings.append(gains.damping)
    return MotionProfile(
        np.asarray(motion.time, dtype=float),
        np.array(margins),
        np.array(determinants),
        np.array(singular),
        np.array(inertias),
        np.array(stiffnesses),
        np.array(dampings),
    )
