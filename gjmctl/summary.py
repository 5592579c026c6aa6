"""A run's headline numbers: final errors, peak torques, conservation, speed.

:func:`summarize` reads them from a run record (:mod:`gjmctl.record`); ``str(summary)`` is the
text ``gjmctl run`` prints.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from gjmctl.exceptions import RunRecordError
from gjmctl.record import RunRecord, load_run, peak, require_channels


class RunSummary(NamedTuple):
    """The headline numbers of a run."""

    final_position_error: float
    """‖e_L‖ at the last step [m]."""
    final_orientation_error: float
    """‖e_A‖ at the last step [-]."""
    peak_torque: np.ndarray
    """max_k |τ_i(k)| of the commanded torque per joint, shape (n,) [N·m]."""
    peak_applied_torque: np.ndarray
    """max_k |τ_i(k)| of the torque the plant received (after a delay or limits), per
    joint, shape (n,); NaN for a joint that received none (velocity servos, locked) [N·m]."""
    momentum_drift: float
    """max_k of the largest change of a P or L component from its start [kg·m/s, kg·m²/s]
    (a robot starts with zero momentum; a capture run with the target's)."""
    com_drift: float
    """max_k ‖c(k) − c(0)‖ of the system CoM [m]."""
    peak_damping_margin: float
    """max_k μ(k) [-]."""
    simulated_time: float
    """Last recorded time [s]."""
    wall_time: float
    """Wall-clock time of the run [s]."""

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.simulated_time / self.wall_time if self.wall_time > 0 else float("inf")

    def lines(self) -> list[str]:
        """The summary as ``gjmctl run`` prints it (the applied torque where it differs)."""
        torque = f"  peak |tau| {np.array2string(self.peak_torque, precision=2)} N·m"
        applied = self.peak_applied_torque
        if np.isfinite(applied).any() and not np.allclose(applied, self.peak_torque):
            torque += f" commanded, {np.array2string(applied, precision=2)} N·m applied"
        return [
            f"  final |e_L| {self.final_position_error:.3e} m, "
            f"|e_A| {self.final_orientation_error:.3e} (≈ rad)",
            torque,
            f"  momentum drift {self.momentum_drift:.2e} kg·m/s or kg·m²/s, "
            f"CoM drift {self.com_drift:.2e} m, peak mu {self.peak_damping_margin:.3f}",
            f"  wall time {self.wall_time:.2f} s, {self.real_time_factor:.1f}x real time",
        ]

    def __str__(self) -> str:
        """The text ``gjmctl run`` prints."""
        return "\n".join(line.strip() for line in self.lines())


_SUMMARY_CHANNELS = (
    "time",
    "position_error",
    "orientation_error",
    "torque_command",
    "torque_applied",
    "momentum_linear",
    "momentum_angular",
    "center_of_mass",
    "damping_margin",
)


def summarize(record: RunRecord | str | Path) -> RunSummary:
    """The headline numbers of a run record (or of the record file at a path).

    Raises:
        RunRecordError: The record lacks a channel the summary needs, has no step, or the
            file is not a run record.
    """
    if not isinstance(record, RunRecord):
        record = load_run(record)
    require_channels(record, _SUMMARY_CHANNELS)
    if len(record["time"]) == 0:
        raise RunRecordError("the record has no step to summarize")
    com = record["center_of_mass"]
    momentum = np.concatenate([record["momentum_linear"], record["momentum_angular"]], axis=1)
    return RunSummary(
        final_position_error=float(np.linalg.norm(record["position_error"][-1])),
        final_orientation_error=float(np.linalg.norm(record["orientation_error"][-1])),
        peak_torque=_column_peaks(record["torque_command"]),
        peak_applied_torque=_column_peaks(record["torque_applied"]),
        momentum_drift=float(np.abs(momentum - momentum[0]).max()),
        com_drift=float(np.linalg.norm(com - com[0], axis=1).max()),
        peak_damping_margin=peak(record["damping_margin"]),
        simulated_time=float(record["time"][-1]),
        wall_time=_number(record.meta.get("wall_time")),
    )


def _column_peaks(values: np.ndarray) -> np.ndarray:
    """max_k |x_i(k)| of each column ignoring NaN (as :func:`peak`), NaN for an all-NaN column."""
    magnitude = np.abs(np.asarray(values, dtype=float))
    given = ~np.isnan(magnitude)
    largest = np.where(given, magnitude, -np.inf).max(axis=0, initial=-np.inf)
    return np.where(given.any(axis=0), largest, np.nan)


def _number(value: Any) -> float:
    """A real number of ``meta`` as a float, NaN when it is missing or not one."""
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    return float(value) if ok else float("nan")


__all__ = ["RunSummary", "summarize"]
