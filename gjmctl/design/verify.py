"""The suggestion checked by a run: its torques within the limits, its plant as accurate (§design).

The boundary's suggestion (m times it) says nothing about the torques, and the gains
scaled by κ ask for κ² times the torques along the same motion
(:mod:`gjmctl.design.scaling`), while a motor gives at most its URDF
``<limit effort>`` (Pinocchio's ``model.effortLimit``) and, where the scenario has one,
its ``[digital] torque_limit`` (the lower of the two binds). :func:`checked_suggestion`
runs the suggested scenario and reads its peak commanded torque per joint:

* with ``change="gains"``, where a joint exceeds its limit, κ is lowered until the
  run's peak torque is within the limits and within :data:`TORQUE_TOLERANCE` of the
  nearest (each guess from τ ∝ κᵖ through the last run, p = 2 at first and then the
  power the last two runs show, kept inside the bracket of runs already made, and
  verified by a run of its own: measured, not assumed), and the limit that binds is
  named;
* with ``change="period"`` the gains, and so the torques, stay: a joint over its limit
  is reported, not fixed.

The run's momentum drift is compared with the scenario's own run's: above
:data:`DRIFT_GROWTH` times it (and :data:`DRIFT_FLOOR`) the plant has lost accuracy.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import numpy as np

from gjmctl.design.suggest import CHANGES, ScenarioDesign, suggested_scenario
from gjmctl.exceptions import DivergenceError, GainError
from gjmctl.record import RunRecord
from gjmctl.sim.build import build
from gjmctl.sim.limits import JointLimitWarning
from gjmctl.sim.loop import run
from gjmctl.sim.spec import Scenario
from gjmctl.summary import summarize

#: A torque-bound suggestion's peak torque lies within this fraction below the limit [-].
TORQUE_TOLERANCE = 0.01
#: The torque search stops when its bracket of κ is this narrow (relative) [-].
SCALE_TOLERANCE = 1e-4
#: How the peak torque grows with κ before two runs say better: τ ∝ κ² (module doc).
QUADRATIC = 2.0
#: Runs the torque search makes at most after the first.
SEARCH_RUNS = 12
#: A designed run whose momentum drift exceeds this many times the scenario's run's (and
#: :data:`DRIFT_FLOOR`) is said to have lost the plant's accuracy [-].
DRIFT_GROWTH = 10.0
#: Drift below which no run is said to lose accuracy (the bundled scenarios keep theirs
#: below it) [kg·m/s, kg·m²/s].
DRIFT_FLOOR = 1e-8


class DesignedRun(NamedTuple):
    """What a run of a suggested scenario measured."""

    scale: float
    """The gain scale κ of the run (1: the scenario's gains) [-]."""
    period: float
    """Its control period T [s]."""
    peak_torque: np.ndarray
    """max_k |τ_i(k)| of the commanded torque per joint, shape (n,) [N·m]."""
    momentum_drift: float
    """max_k of the largest change of a P or L component [kg·m/s, kg·m²/s]."""
    peak_damping_margin: float
    """max_k μ(k) of the controller's model [-]."""
    status: str
    """The record's status (``"complete"``, or why it stopped)."""
    complete: bool
    """Whether the run went to its end."""


class Suggestion(NamedTuple):
    """The suggested scenario, checked by its run (module doc)."""

    scenario: Scenario
    """The scenario to write (:func:`~gjmctl.design.suggest.write_scenario`)."""
    change: str
    """What it changes: ``"gains"`` or ``"period"``."""
    margin_scale: float
    """The gain scale the stability margin allows (m times the boundary) [-]."""
    scale: float
    """The gain scale κ chosen (1 with ``change="period"``) [-]."""
    period: float
    """Its control period T [s]."""
    joints: tuple[str, ...]
    """The joint names, in torque order."""
    limits: np.ndarray
    """Each joint's torque limit (the lower of effort and ``[digital] torque_limit``),
    shape (n,); ``inf`` where none [N·m]."""
    limit_kinds: tuple[str, ...]
    """Each limit's source: ``"effort limit"`` or ``"[digital] torque_limit"``."""
    run: DesignedRun
    """The suggested scenario's run."""
    margin_run: DesignedRun
    """The run at the margin's suggestion (:attr:`run` unless a torque limit lowered κ)."""
    stability_bound: str
    """The design's boundary: ``"damping margin"`` or ``"spectral radius"``."""
    limited: bool
    """Whether a torque limit set κ (lowered below :attr:`margin_scale`); never with
    ``change="period"``, whose T the stability sets (a joint over its limit is
    :attr:`over_limits`)."""
    nominal_drift: float
    """The momentum drift of the scenario's own run [kg·m/s, kg·m²/s]."""
    runs: int
    """Runs the check made."""

    @property
    def ratios(self) -> np.ndarray:
        """Each joint's peak torque over its limit, shape (n,) [-]."""
        return self.run.peak_torque / self.limits

    @property
    def binding_joint(self) -> int:
        """The joint nearest (or furthest over) its limit."""
        return int(np.argmax(self.ratios))

    @property
    def within_limits(self) -> bool:
        """Whether the run kept every joint's torque within its limit."""
        return bool(np.all(self.ratios <= 1.0))

    @property
    def over_limits(self) -> tuple[str, ...]:
        """The joints whose peak torque exceeds their limit."""
        return tuple(name for name, r in zip(self.joints, self.ratios, strict=True) if r > 1.0)

    @property
    def bound(self) -> str:
        """What binds: the stability boundary, or a joint's limit.

        E.g. ``"damping margin"``, ``"effort limit of joint2 (100 N·m)"``.
        """
        if not self.limited:
            return self.stability_bound
        joint = self.binding_joint
        return f"{self.limit_kinds[joint]} of {self.joints[joint]} ({self.limits[joint]:.4g} N·m)"

    @property
    def drift_grew(self) -> bool:
        """Whether the run's momentum drift is far above the scenario's run's (module doc)."""
        return drift_grew(self.run.momentum_drift, self.nominal_drift)


def drift_grew(drift: float, nominal: float) -> bool:
    """Whether a designed run's momentum drift is far above the scenario's run's (module doc).

    Above :data:`DRIFT_GROWTH` times ``nominal`` and :data:`DRIFT_FLOOR` (the floor alone
    when ``nominal`` is not finite) [kg·m/s, kg·m²/s].
    """
    allowed = max(DRIFT_GROWTH * nominal, DRIFT_FLOOR) if math.isfinite(nominal) else DRIFT_FLOOR
    return not drift <= allowed


def torque_limits(scenario: Scenario) -> tuple[tuple[str, ...], np.ndarray, tuple[str, ...]]:
    """The joints, each one's torque limit [N·m] (``inf``: none) and where it comes from.

    The limit is the lower of the model's effort limit (``model.effortLimit``; a
    URDF's ``<limit effort>``) and the scenario's ``[digital] torque_limit``.
    """
    setup = build(scenario)
    robot = setup.robot
    effort = np.asarray(robot.model.effortLimit[robot.model.nv - robot.n :], dtype=float)
    effort = np.where(effort > 0.0, effort, np.inf)  # 0 or unset: no limit given
    digital = getattr(setup.digital, "torque_limit", None)
    digital = np.full(robot.n, np.inf) if digital is None else np.broadcast_to(digital, robot.n)
    kinds = tuple(
        "[digital] torque_limit" if d < e else "effort limit"
        for e, d in zip(effort, digital, strict=True)
    )
    return tuple(robot.joint_names), np.minimum(effort, digital), kinds


def measure(scenario: Scenario, scale: float, duration: float | None = None) -> DesignedRun:
    """Run ``scenario`` (for ``duration`` [s], default its own) and read what the check needs.

    A run that diverges is read up to where it stopped (``complete`` false).
    """
    if duration is not None:
        scenario = scenario.with_overrides({"simulation.duration": duration})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", JointLimitWarning)  # the design's own run told them
        try:
            record: RunRecord = run(build(scenario))
        except DivergenceError as error:
            record = error.record
    summary = summarize(record)
    return DesignedRun(
        scale,
        scenario.simulation.period,
        summary.peak_torque,
        summary.momentum_drift,
        summary.peak_damping_margin,
        str(record.meta.get("status")),
        record.complete,
    )


def checked_suggestion(result: ScenarioDesign, change: str = "gains", note: str = "") -> Suggestion:
    """The suggested scenario, its torques checked by a run and kept within the limits.

    Args:
        result: The design (:func:`~gjmctl.design.suggest.design_scenario`, or a
            dispersion's :attr:`~gjmctl.design.dispersed.DispersedDesign.for_all`).
        change: ``"gains"`` (κ lowered where a torque limit binds) or ``"period"``
            (the torques reported).
        note: Words added to the suggested scenario's description.

    Raises:
        GainError: ``change`` is not one of :data:`~gjmctl.design.suggest.CHANGES`.
    """
    if change not in CHANGES:
        raise GainError(f"change must be one of {', '.join(CHANGES)}; got {change!r}")
    design = result.design
    margin_scale = design.suggested.scale
    first = suggested_scenario(result, change, note=note)
    joints, limits, kinds = torque_limits(first)
    scale = margin_scale if change == "gains" else 1.0
    tried = [(scale, first, measure(first, scale, result.duration))]
    if change == "gains" and _ratio(tried[0][2], limits) > 1.0:
        _search(result, note, limits, tried)
    fits = [entry for entry in tried if _fits(entry[2], limits)]
    if fits:  # the largest κ whose run kept the limits
        scale, scenario, designed = max(fits, key=lambda entry: entry[0])
    else:  # none did (or the gains are kept): the run nearest the limits, reported over them
        scale, scenario, designed = min(tried, key=lambda entry: _ratio(entry[2], limits))
    over = bool(np.any(designed.peak_torque > limits))
    limited = change == "gains" and (over or scale < margin_scale)  # T is set by stability
    return Suggestion(
        scenario=scenario,
        change=change,
        margin_scale=margin_scale,
        scale=scale,
        period=designed.period,
        joints=joints,
        limits=limits,
        limit_kinds=kinds,
        run=designed,
        margin_run=tried[0][2],
        stability_bound=design.bound,
        limited=limited,
        nominal_drift=result.motion.momentum_drift,
        runs=len(tried),
    )


def _ratio(designed: DesignedRun, limits: np.ndarray) -> float:
    """The largest peak torque over its limit [-]; ``inf`` for a run that did not go through."""
    return float(np.max(designed.peak_torque / limits)) if designed.complete else math.inf


def _fits(designed: DesignedRun, limits: np.ndarray) -> bool:
    return _ratio(designed, limits) <= 1.0


def _search(
    result: ScenarioDesign,
    note: str,
    limits: np.ndarray,
    tried: list[tuple[float, Scenario, DesignedRun]],
) -> None:
    """Lower κ until a run's peak torque is within the limits and near them (module doc).

    ``tried`` holds the first run (over a limit); each run made is added to it.
    """
    aim = 1.0 - TORQUE_TOLERANCE / 2.0
    low, high = 0.0, tried[0][0]
    last, power = (high, _ratio(tried[0][2], limits)), QUADRATIC
    for _ in range(SEARCH_RUNS):
        scale, ratio = last
        guess = scale * (aim / ratio) ** (1.0 / power) if math.isfinite(ratio) else 0.5 * scale
        if not low < guess < high:  # the guess left the bracket: its middle
            guess = math.sqrt(low * high) if low > 0.0 else 0.5 * high
        scenario = suggested_scenario(result, "gains", guess, note)
        designed = measure(scenario, guess, result.duration)
        tried.append((guess, scenario, designed))
        new = (guess, _ratio(designed, limits))
        if math.isfinite(ratio) and math.isfinite(new[1]) and new[1] != ratio:
            power = min(max(math.log(new[1] / ratio) / math.log(guess / scale), 0.5), 4.0)
        last = new
        if new[1] <= 1.0:
            low = guess
            if new[1] >= 1.0 - TORQUE_TOLERANCE:
                return
        else:
            high = guess
        if low > 0.0 and high - low <= SCALE_TOLERANCE * low:
            return
