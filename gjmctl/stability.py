"""Theorem 1 read from a run record: its conditions (20)–(21) and the Lyapunov increments.

Theorem 1 (docs/theory.md#theorem-1) makes the rest at the target asymptotically stable on the
discrete model (7) for n = 6 if, along the motion,

* (20) the 6 × 6 GJM has full rank: its smallest singular value σ_min(J*) stays above zero
  (the record's ``gjm_min_singular``), and
* (21) the hand's rotation from the target stays below π:
  n_Eᵀn_T + s_Eᵀs_T + a_Eᵀa_T = tr(A_Eᵀ A_T) = 1 + 2 cos φ > −1 (the derived channel
  ``rotation_trace`` of :class:`~gjmctl.record.RunRecord`, from the recorded
  ``frame_rotation`` and ``target_rotation``).

At φ = π the orientation error (16) vanishes although A_E ≠ A_T, so the law exerts no moment
there: W keeps ½ k_A ‖E_A‖² = 4 k_A and the target is never reached. The proof's ΔW ≤ 0 (32)
assumes H*(k) ≈ H*(k−1); :func:`theorem_1_check` measures how far W rises in a run.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gjmctl.record import RunRecord


class Theorem1Check(NamedTuple):
    """Theorem 1's conditions and W's increments along a run, per control step k."""

    rank_margin: np.ndarray
    """σ_min(J*(k)) [-], shape (steps,) (the smallest over the robots of a cooperative run):
    condition (20) holds where it is above zero."""
    rotation_trace: np.ndarray
    """tr(A_Eᵀ(k) A_T(k)) = 1 + 2 cos φ(k) [-], shape (steps,): condition (21) holds where it
    is above −1."""
    conditions_hold: np.ndarray
    """Both conditions at step k, shape (steps,), bool."""
    largest_increase: float
    """max_k W(k) − W(k−1) [J]; negative when W fell at every step."""
    relative_increase: float
    """``largest_increase`` / W(0) [-]."""


def theorem_1_check(
    record: RunRecord, rank_tolerance: float = 1e-9, trace_tolerance: float = 1e-12
) -> Theorem1Check:
    """Conditions (20)–(21) at every recorded step and W's largest rise (module doc).

    Args:
        record: A run record with ``lyapunov``, ``gjm_min_singular``, ``frame_rotation`` and
            ``target_rotation`` (every run of the basic and tracking laws has them).
        rank_tolerance: σ_min at or below this counts as rank-deficient (20) [-]; the
            default is well above the rounding of a singular J* (about 1e-16 of its norm).
        trace_tolerance: A trace at or below −1 + this counts as φ = π (21) [-]: the
            trace is −1 + (π − φ)² near π, so the default takes φ within 1e-6 rad of π as
            π; a hand turned exactly by π reads −1 + 2e-16 after rounding.
    """
    rank_margin = np.min(np.atleast_2d(record["gjm_min_singular"].T).T, axis=1)
    trace = record["rotation_trace"]
    lyapunov = record["lyapunov"]
    increase = float(np.max(np.diff(lyapunov))) if lyapunov.size > 1 else 0.0
    return Theorem1Check(
        rank_margin=rank_margin,
        rotation_trace=trace,
        conditions_hold=(rank_margin > rank_tolerance) & (trace > -1.0 + trace_tolerance),
        largest_increase=increase,
        relative_increase=increase / float(lyapunov[0]) if lyapunov[0] > 0 else 0.0,
    )
