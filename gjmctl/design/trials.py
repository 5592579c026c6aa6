"""A candidate's run and what the tuned design reads from it (§tuned-design).

:func:`trial` runs a scenario — a diverging run is read up to where it stopped — and
keeps its configurations, peak μ, peak torque per joint, momentum drift, the joints that
left their limits and its :func:`settling_time`. :func:`better` orders two trials: the
one that settles first, else the one whose errors end smaller.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import numpy as np

from gjmctl.exceptions import DivergenceError
from gjmctl.record import RunRecord, peak
from gjmctl.sim.build import build
from gjmctl.sim.limits import JointLimitWarning
from gjmctl.sim.loop import run
from gjmctl.sim.spec import Scenario
from gjmctl.summary import summarize

#: Settling band: each error within this fraction of its largest value over the run [-].
SETTLING_FRACTION = 0.01
#: Errors below this never count as outside the band (a run that starts at its target) [m, -].
SETTLING_FLOOR = 1e-12


class Trial(NamedTuple):
    """What a run of a candidate scenario measured."""

    scenario: Scenario
    """The scenario run."""
    time: np.ndarray
    """The instants of its steps, shape (k,) [s]."""
    q: np.ndarray
    """Its configurations, shape (k, nq)."""
    peak_damping_margin: float
    """max_k μ(k) [-]."""
    peak_torque: np.ndarray
    """max_k |τ_i(k)| of the commanded torque per joint, shape (n,) [N·m]."""
    momentum_drift: float
    """max_k of the largest |P| or |L| component [kg·m/s, kg·m²/s]."""
    settling_time: float
    """:func:`settling_time` [s]; ``inf`` if the errors do not settle within the run."""
    final_errors: tuple[float, float]
    """‖e_L‖ and ‖e_A‖ at the end over their largest values [-]."""
    joint_limits: tuple[str, ...]
    """The joints that left their URDF limits."""
    status: str
    """The record's status (``"complete"``, or why it stopped)."""
    complete: bool
    """Whether the run went to its end."""

    @property
    def settled(self) -> bool:
        """Whether both errors settled within the run."""
        return math.isfinite(self.settling_time)

    def keeps(self, margin: float, limits: np.ndarray) -> bool:
        """Whether it ran through with μ ≤ 2m and every peak torque within its limit."""
        return (
            self.complete
            and self.peak_damping_margin <= 2.0 * margin * (1.0 + 1e-9)
            and bool(np.all(self.peak_torque <= limits))
        )


def settling_time(record: RunRecord, fraction: float = SETTLING_FRACTION) -> float:
    """The first time from which both pose errors stay within ``fraction`` of their largest.

    The band of each error is ``fraction`` times its largest value over the run — for a
    stationary target its initial error unless the run overshoots it — and never below
    :data:`SETTLING_FLOOR`. Unlike the sweeps' ``settling_time`` (position only, with a
    1 mm floor) both ‖e_L‖ and ‖e_A‖ count.

    Returns:
        The time of the first step from which every later step is in both bands [s];
        ``inf`` if the last step is outside one or the run is incomplete.
    """
    if not record.complete or record.steps == 0:
        return math.inf
    inside = np.ones(record.steps, dtype=bool)
    for channel in ("position_error", "orientation_error"):
        error = np.linalg.norm(record[channel], axis=1)
        inside &= error <= max(fraction * float(error.max()), SETTLING_FLOOR)
    outside = np.flatnonzero(~inside)
    if outside.size == 0:
        return float(record["time"][0])
    if outside[-1] == record.steps - 1:
        return math.inf
    return float(record["time"][outside[-1] + 1])


def trial(scenario: Scenario) -> Trial:
    """Run ``scenario`` and read it (module doc); a run that diverges is read where it stopped."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", JointLimitWarning)  # its meta holds them
        try:
            record: RunRecord = run(build(scenario))
        except DivergenceError as error:
            record = error.record
    summary = summarize(record)
    finals = []
    for channel in ("position_error", "orientation_error"):
        error = np.linalg.norm(record[channel], axis=1)
        largest = float(error.max()) if error.size else 0.0
        finals.append(float(error[-1]) / largest if largest > 0.0 else 0.0)
    return Trial(
        scenario=scenario,
        time=np.asarray(record["time"], dtype=float),
        q=np.asarray(record["q"], dtype=float),
        peak_damping_margin=peak(record["damping_margin"]),
        peak_torque=summary.peak_torque,
        momentum_drift=summary.momentum_drift,
        settling_time=settling_time(record),
        final_errors=(finals[0], finals[1]),
        joint_limits=tuple(record.meta.get("joint_limits") or ()),
        status=str(record.meta.get("status")),
        complete=record.complete,
    )


def better(first: Trial, second: Trial) -> bool:
    """Whether ``first`` settles sooner than ``second`` (or, neither settling, ends nearer)."""
    if first.settled or second.settled:
        return first.settling_time < second.settling_time
    return max(first.final_errors) < max(second.final_errors)
