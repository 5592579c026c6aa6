"""What a capture run achieved, read from its record (docs/experiments.md#grasp).

Success is defined here, once: the run completed, the grasp closed, the target ends held
still — its rate below ``still`` from some instant on to the end (the target's own rate
where the record has it, ``object_twist``, else the hand's, which holds it) — and every
commanded joint torque stayed within the URDF's effort limits. A cage
(:mod:`gjmctl.capture.cage`) succeeds when it held (outcome ``"caged"``) with every torque
within its limit; its target need not come to rest. The rest are the issue's
capture metrics: when the hand first touched the target and when the grasp closed (both at
t = 0 without an approach), the impulses and the peak contact force, what the base felt from
the start, how long the target took to come to rest, and the plant's momentum drift. A
capture run writes them into its record (``meta["capture"]["metrics"]``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.capture.detumble import still_from
from gjmctl.exceptions import RunRecordError
from gjmctl.record import RunRecord, require_channels
from gjmctl.summary import summarize

#: The rate below which the target counts as still, as the targets state it [rad/s].
STILL = float(np.deg2rad(0.1))


class CaptureMetrics(NamedTuple):
    """A capture run's outcome (module doc)."""

    success: bool
    """Completed, every torque within its limit, and grasped with the target still from
    ``detumble_time`` on, or caged."""
    outcome: str
    """``"grasped"``, ``"bounced"`` or ``"missed"`` (:mod:`gjmctl.capture.phases`), or a
    cage's ``"caged"`` or ``"escaped"``."""
    first_contact: float
    """When the hand first touched the target [s]; NaN if never."""
    grasp_time: float
    """When the grasp closed [s]; NaN if it did not."""
    strike_impulse: float
    """|∫ F dt| on the hand through the compliant contact before the grasp [N·s]."""
    peak_contact_force: float
    """The largest contact force before the grasp [N]."""
    grasp_impulse: float
    """|linear part| of the grasp's impulsive wrench on the hand [N·s]."""
    grasp_energy_lost: float
    """Kinetic energy the grasp took [J]."""
    base_attitude_change: float
    """The base's largest rotation from its attitude at the start [deg]."""
    peak_base_rate: float
    """max |ω_B| [deg/s]."""
    final_target_rate: float
    """The target's rate at the end [deg/s]."""
    detumble_time: float
    """The first instant from which the target's rate stays below ``still``; NaN if never [s]."""
    peak_torque_ratio: float
    """max over joints and steps of |τ_i| over joint i's effort limit [-]."""
    momentum_drift: float
    """:attr:`~gjmctl.summary.RunSummary.momentum_drift` [kg·m/s, kg·m²/s]."""
    caged_for: float = float("nan")
    """A cage's: how long the target stayed in the hands' envelope once they had closed
    [s]; NaN for a grasp."""

    def lines(self) -> list[str]:
        """The metrics as the command line prints them."""
        at = "never" if np.isnan(self.detumble_time) else f"from {self.detumble_time:.2f} s"
        if np.isnan(self.caged_for):
            held = (
                f"grasp at {self.grasp_time:.2f} s, impulse {self.grasp_impulse:.3g} N·s, "
                f"{self.grasp_energy_lost:.3g} J lost"
            )
        else:
            held = f"in the hands' envelope for {self.caged_for:.2f} s after they closed"
        return [
            f"  capture: {'success' if self.success else 'failure'} ({self.outcome}); first "
            f"touch at {self.first_contact:.2f} s, peak force {self.peak_contact_force:.3g} N, "
            f"impulse {self.strike_impulse:.3g} N·s; {held}",
            f"  target still (below {np.rad2deg(STILL):.2g}°/s) {at}, "
            f"{self.final_target_rate:.2g}°/s at the end; base turned "
            f"{self.base_attitude_change:.3g}°, peak {self.peak_base_rate:.3g}°/s; "
            f"torques at most {self.peak_torque_ratio:.2f} of their limits",
        ]


def capture_metrics(
    record: RunRecord, still: float = STILL, capture: dict | None = None
) -> CaptureMetrics:
    """The capture metrics of a ``[capture]`` run's record.

    Args:
        record: The run's record.
        still: The target's rate below which it is still [rad/s].
        capture: What the run did (its ``meta["capture"]``, the default), given by the
            run itself as it ends.

    Raises:
        RunRecordError: The record is not a capture run's, or lacks a channel.
    """
    capture = record.meta.get("capture") if capture is None else capture
    if capture is None:
        raise RunRecordError("the record is not a capture run's (no meta['capture'])")
    require_channels(record, ("time", "frame_twist", "base_rotation", "v", "torque_command"))
    time = np.asarray(record["time"], dtype=float)
    if "object_twist" in record.channels:  # the target's own, before and after the grasp
        spin = np.asarray(record["object_twist"], dtype=float)[:, 3:]
    else:  # grasped at t = 0: the hand's is the target's
        twist = np.asarray(record["frame_twist"], dtype=float)
        planar = record.meta.get("task", "spatial") != "spatial"
        spin = twist[:, -1:] if planar else twist[:, 3:]
    rate = np.linalg.norm(spin, axis=1)
    detumbled = still_from(time, rate, still)
    base = np.asarray(record["base_rotation"], dtype=float)
    turned = [np.linalg.norm(pin.log3(base[0].T @ rotation)) for rotation in base]
    efforts = pin.buildModelFromXML(record.meta["model_urdf"]).effortLimit
    torque = np.abs(np.asarray(record["torque_command"], dtype=float))
    ratio = float(np.nanmax(torque / efforts[: torque.shape[1]])) if torque.size else 0.0
    summary = summarize(record)
    outcome = capture.get("outcome", "grasped")
    held = (outcome == "grasped" and not np.isnan(detumbled)) or outcome == "caged"
    return CaptureMetrics(
        success=bool(record.complete and held and ratio <= 1.0),
        outcome=outcome,
        first_contact=float(capture.get("first_contact", 0.0)),
        grasp_time=float(capture.get("grasp_time", 0.0)),
        strike_impulse=float(np.linalg.norm(capture.get("strike_impulse", np.zeros(3)))),
        peak_contact_force=float(capture.get("peak_contact_force", 0.0)),
        grasp_impulse=float(np.linalg.norm(capture["grasp_impulse"][:3])),
        grasp_energy_lost=float(capture["grasp_energy_lost"]),
        base_attitude_change=float(np.rad2deg(max(turned))),
        peak_base_rate=float(np.rad2deg(np.linalg.norm(record["v"][:, 3:6], axis=1).max())),
        final_target_rate=float(np.rad2deg(rate[-1])),
        detumble_time=detumbled,
        peak_torque_ratio=ratio,
        momentum_drift=summary.momentum_drift,
        caged_for=float(capture.get("caged_for", np.nan)),
    )
