"""The headline numbers of one sweep point, read from its run record."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gjmctl.record import RunRecord, peak
from gjmctl.summary import summarize

#: Settling band: ‖e_L‖ ≤ max(SETTLING_RELATIVE · ‖e_L(0)‖, SETTLING_ABSOLUTE).
SETTLING_RELATIVE = 0.01
SETTLING_ABSOLUTE = 1e-3  # [m]
#: Metric columns of the results table, in order.
METRICS = (
    "final_position_error",
    "final_orientation_error",
    "settling_time",
    "peak_torque",
    "momentum_drift",
    "peak_damping_margin",
    "peak_plant_damping_margin",
    "simulated_time",
    "wall_time",
)

#: Each metric's unit ("" for a dimensionless one), for the results table's CSV header.
METRIC_UNITS = {
    "final_position_error": "m",
    "final_orientation_error": "",
    "settling_time": "s",
    "peak_torque": "N·m",
    "momentum_drift": "kg·m/s or kg·m²/s",
    "peak_damping_margin": "",
    "peak_plant_damping_margin": "",
    "simulated_time": "s",
    "wall_time": "s",
}


class SweepMetrics(NamedTuple):
    """The headline numbers of one point (NaN where the record has none)."""

    final_position_error: float
    """‖e_L‖ at the last recorded step [m]."""
    final_orientation_error: float
    """‖e_A‖ at the last recorded step [-]."""
    settling_time: float
    """See :func:`settling_time` [s]."""
    peak_torque: float
    """max over joints and steps of |τ_i(k)| [N·m]."""
    momentum_drift: float
    """max_k of the largest |P| or |L| component [kg·m/s, kg·m²/s]."""
    peak_damping_margin: float
    """max_k μ(k) [-]."""
    peak_plant_damping_margin: float
    """max_k μ(k) on the plant's model (§dispersion): the dispersed one's, else the same μ [-]."""
    simulated_time: float
    """Last recorded time [s]."""


def settling_time(
    record: RunRecord,
    relative: float = SETTLING_RELATIVE,
    absolute: float = SETTLING_ABSOLUTE,
) -> float:
    """The first time after which the position error stays in its settling band.

    The band is ‖e_L(k)‖ ≤ max(relative · ‖e_L(0)‖, absolute) (1 % of the
    initial error, but never tighter than 1 mm). The settling time is the time
    kT of the first step k from which every later recorded step is in the band:
    0 if the run starts in it and stays, NaN if the last step is outside it or
    the run is incomplete (diverged).

    Args:
        record: A run record with ``time`` and ``position_error`` channels.
        relative: Band as a fraction of ‖e_L(0)‖ [-].
        absolute: Smallest band [m].

    Returns:
        Settling time [s].
    """
    if not record.complete or record.steps == 0:
        return math.nan
    error = np.linalg.norm(record["position_error"], axis=1)
    band = max(relative * float(error[0]), absolute)
    outside = np.flatnonzero(~(error <= band))
    if outside.size == 0:
        return float(record["time"][0])
    last = int(outside[-1])
    if last == len(error) - 1:
        return math.nan
    return float(record["time"][last + 1])


def metrics(record: RunRecord | None) -> SweepMetrics:
    """The headline numbers of a point's record (all NaN without a record)."""
    if record is None or record.steps == 0:
        return SweepMetrics(*([math.nan] * len(SweepMetrics._fields)))
    summary = summarize(record)
    torque = summary.peak_torque
    return SweepMetrics(
        final_position_error=summary.final_position_error,
        final_orientation_error=summary.final_orientation_error,
        settling_time=settling_time(record),
        peak_torque=float(np.nanmax(torque)) if np.isfinite(torque).any() else math.nan,
        momentum_drift=summary.momentum_drift,
        peak_damping_margin=summary.peak_damping_margin,
        peak_plant_damping_margin=peak(record["plant_damping_margin"])
        if "plant_damping_margin" in record.channels
        else summary.peak_damping_margin,
        simulated_time=summary.simulated_time,
    )
