"""A team that detects a breakdown and reconfigures (docs/theory.md#fault-tolerance, ours).

The paper's team keeps its shares and lets the broken robot hang limp; run past its 15 s,
the object is lost (docs/experiments.md, "Fault tolerance"). :class:`ReconfiguringSystem`
adds what the team can do with what each robot measures itself:

* **Detection.** Robot h's joint-torque sensors read the torque its joints deliver; its
  controller knows the torque it commanded. When the residual |τ_cmd − τ_meas| of one of
  its joints exceeds ``residual_threshold`` [N·m] in ``residual_periods`` control periods
  in a row, robot h is flagged as broken (a limp joint delivers zero torque). No fault
  flag is read: the residual is the only input, so a breakdown whose command happens to be
  below the threshold goes unseen until the command grows.
* **Response** (``[coop] reconfigure``), from the control instant after the flag on:
  ``"shares"`` gives the broken robot's share A_b to the healthy robots in proportion to
  their own (A_h ← A_h / Σ_healthy A_j, entry by entry, so that Σ A_h = E again,
  eq. (44)); ``"brakes"`` locks its joints (its brakes hold, the ``"lock"`` impulse of
  :mod:`gjmctl.coop.faults`); ``"both"`` does both.

The record gets ``torque_residual`` (each robot's largest joint residual of the period)
and ``robot_detected``; ``robot_broken`` stays the breakdown itself. The compiled period
does not reconfigure: a reconfiguring team takes the Python step, and the record says so.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gjmctl.control.base import Target
from gjmctl.coop.control import DistributedLaw
from gjmctl.coop.faults import Fault
from gjmctl.coop.robots_system import CoopRobotsSystem
from gjmctl.coop.state import CoopState
from gjmctl.coop.system import CooperativeSystem
from gjmctl.exceptions import UnknownNameError
from gjmctl.plant import PlantState
from gjmctl.sim.compiled.route import Declined
from gjmctl.sim.sections import RESPONSES
from gjmctl.sim.system import StepValues


def healthy_shares(shares: list[np.ndarray], broken: set[int]) -> list[np.ndarray]:
    """The shares with the broken robots' given to the others in proportion (Σ A_h = E).

    Args:
        shares: A_h of every robot, 6×6 diagonal, summing to E.
        broken: Indices of the broken robots (their shares become 0).

    Returns:
        The new shares, 6×6 diagonal; the healthy ones sum to E.
    """
    kept = [np.zeros((6, 6)) if h in broken else share for h, share in enumerate(shares)]
    total = np.diag(sum(kept))
    return [np.diag(np.diag(share) / total) for share in kept]


class ReconfiguringSystem(CoopRobotsSystem):
    """The cooperative robots with fault detection and a response (module doc).

    Args:
        tree: The assembled cooperative tree.
        shares: A_h of each robot at the start, 6×6 diagonal.
        faults: Validated breakdowns (the plant's truth; never read by the detector).
        laws: Robot h's :class:`~gjmctl.coop.control.DistributedLaw` at index h.
        response: ``"none"``, ``"shares"``, ``"brakes"`` or ``"both"``.
        threshold: Joint-torque residual that counts [N·m], > 0.
        periods: Periods in a row the residual must exceed it, ≥ 1.

    Raises:
        UnknownNameError: ``response`` is not one of :data:`~gjmctl.sim.sections.RESPONSES`.
    """

    def __init__(
        self,
        tree: CooperativeSystem,
        shares: list[np.ndarray],
        faults: tuple[Fault, ...],
        laws: list[DistributedLaw],
        response: str,
        threshold: float,
        periods: int,
    ) -> None:
        super().__init__(tree, shares, faults)
        if response not in RESPONSES:
            raise UnknownNameError("reconfigure response", response, RESPONSES)
        self.laws, self.response = laws, response
        self.brakes = response in ("brakes", "both")
        """Whether a flagged robot's brakes lock its joints (an impulse that takes energy)."""
        self.threshold, self.periods = float(threshold), int(periods)
        self.start_shares = [share.copy() for share in shares]
        self._reset()

    def _reset(self) -> None:
        self.exceeded = np.zeros(self.count, dtype=int)
        """Periods in a row each robot's residual has exceeded the threshold."""
        self.detected: dict[int, float] = {}
        """Flagged robots -> the time [s] of the period that flagged them."""
        self.answered: set[int] = set()
        """Flagged robots the team has answered (shares, brakes)."""
        self.braked: set[int] = set()

    def begin(self, plant: Any) -> None:
        """Start a run: nobody flagged, the start shares back in every law."""
        super().begin(plant)
        self._reset()
        for law, share in zip(self.laws, self.start_shares, strict=True):
            law.set_share(share)
        self._set_shares(self.start_shares)

    def broken(self, t: float) -> dict[int, str]:
        """Robots broken at t -> their mode; a braked robot is ``"lock"`` from its brakes on."""
        status = super().broken(t)
        status.update({h: "lock" for h in self.braked})
        return status

    def prepare(self, state: PlantState, t: float, plant: Any) -> PlantState:
        """Answer the robots flagged in the period before, then lock what breaks or brakes."""
        newly = set(self.detected) - self.answered
        if newly:
            self.answered |= newly
            if self.response in ("shares", "both"):
                shares = healthy_shares(self.start_shares, self.answered)
                for h, law in enumerate(self.laws):
                    if h not in self.answered:
                        law.set_share(shares[h])
                self._set_shares(shares)
            if self.brakes:
                self.braked |= newly
        return super().prepare(state, t, plant)

    def row(self, t: float, measured: CoopState, target: Target, values: StepValues) -> dict:
        """The record row, with each robot's torque residual; flags robots (module doc)."""
        row = super().row(t, measured, target, values)
        residuals = np.array(
            [
                np.abs(out.torque - delivered).max()
                for out, delivered in zip(values.outputs, values.torques, strict=True)
            ]
        )
        self.exceeded = np.where(residuals > self.threshold, self.exceeded + 1, 0)
        for h in np.flatnonzero(self.exceeded >= self.periods):
            self.detected.setdefault(int(h), t)
        row["torque_residual"] = residuals
        row["robot_detected"] = [1.0 if h in self.detected else 0.0 for h in range(self.count)]
        return row

    def meta(self) -> dict[str, Any]:
        """The cooperative meta, with the response and the detector's settings."""
        meta = super().meta()
        meta["reconfigure"] = {
            "response": self.response,
            "residual_threshold": self.threshold,
            "residual_periods": self.periods,
        }
        return meta

    def compiled_period(self, setup: Any) -> Declined:
        """Never compiled: the compiled period keeps its shares and cannot brake mid-run."""
        return Declined(
            f"[coop] reconfigure = {self.response!r}: the compiled period neither reads "
            "joint-torque residuals nor changes shares or brakes mid-run (the Python step's)"
        )

    def _set_shares(self, shares: list[np.ndarray]) -> None:
        self.shares = shares
        self.share_rows = np.array([np.diag(share) for share in shares])
