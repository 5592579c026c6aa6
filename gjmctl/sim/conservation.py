"""What every run conserves, watched as it runs (docs/theory.md#conservation-monitor).

A free-floating system under internal torques conserves its momentum [P; L] (or, with a
constant external wrench [F; τ] on a cooperative object, changes it by F t, and L by τ t
where F = 0); under joint torques held over each period its kinetic energy obeys the
identity T(k) − T(0) = Σ_{j<k} τ(j)ᵀ (θ(j+1) − θ(j)), exactly: a held τ does the work
τᵀ Δθ over the period. A plant whose steps are too coarse for the motion breaks both, and
the record shows it (its ``momentum_*`` and ``kinetic_energy`` channels, written by both
routes).

:class:`ConservationMonitor` reads each row as the loop writes it and compares the drift
with the run's own scale:

* momentum: |P(k) − P(0) − F t_k|∞ against S_P(k) = √(2 M max_{j≤k} T(j)) [kg·m/s], the
  largest momentum the run's kinetic energy so far could give its mass M (Σ_b m_b |v_b|
  ≤ S_P, Cauchy–Schwarz); |L(k) − L(0) − τ t_k|∞ against S_P(k) (ρ + max_{j≤k} |c(j)|)
  [kg·m²/s], ρ the system's radius of gyration about its centre of mass c at the start
  (√(tr I_G / M));
* energy (held torques only, every held torque recorded: not under a fractional delay):
  |T(k) − T(0) − W(k)| against max_{j≤k} T(j) + Σ_{j<k} |τ(j)ᵀ Δθ(j)| [J].

A drift above ``tolerance`` times its scale (:data:`DEFAULT_DRIFT` unless the scenario's
``[simulation] momentum_drift`` says otherwise) ends the run as a failed one, like a
divergence: the partial record up to and including the first row that drifted, its status
naming the quantity, the drift and the tolerance. The rows are checked in blocks of
:data:`BLOCK` periods, so a run that drifts stops at most that many periods later; a run
that diverges is judged on its rows up to the divergence.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.record import Recorder

#: The default drift bound, relative to the run's own scale [-] (docs/theory.md).
DEFAULT_DRIFT = 1e-10
#: Drifts below this never count, whatever the scale [kg·m/s, kg·m²/s, J]: the bound every
#: bundled run meets (docs/theory.md#conservation-monitor).
FLOOR = 1e-8
#: Control periods checked at once.
BLOCK = 100


class Scales(NamedTuple):
    """What the scales need of the system, from its model at the start."""

    mass: float
    """Total mass M [kg]."""
    gyration: float
    """Radius of gyration ρ about the centre of mass, √(tr I_G / M) [m]."""


def system_scales(model: pin.Model, q: np.ndarray) -> Scales:
    """M and ρ of a free-flyer-rooted model at configuration ``q`` (CCRBA's I_G)."""
    data = model.createData()
    pin.ccrba(model, data, q, np.zeros(model.nv))
    inertia = data.Ig
    return Scales(float(inertia.mass), float(np.sqrt(np.trace(inertia.inertia) / inertia.mass)))


class ConservationMonitor:
    """Watches a run's rows for momentum and energy drift (module doc).

    Args:
        recorder: The run's recorder (its rows as the loop writes them).
        scales: The system's mass and radius of gyration.
        tolerance: The drift bound relative to the scale [-].
        wrench: The constant external wrench [F; τ] on the object [N, N·m] (zeros: none).
        joints: The columns of ``q`` that are joint angles, in ``torque_applied``'s order;
            ``None``: no energy identity (the plant does not hold torques, not every held
            torque is recorded, or a lock breakdown's impulse takes energy).
        hint: What to change when the run drifts (one clause).
    """

    def __init__(
        self,
        recorder: Recorder,
        scales: Scales,
        tolerance: float,
        wrench: np.ndarray,
        joints: np.ndarray | None,
        hint: str,
    ) -> None:
        self.recorder, self.scales, self.tolerance = recorder, scales, tolerance
        self.wrench = np.asarray(wrench, dtype=float)
        self.joints, self.hint = joints, hint
        self.checked = 0
        """Rows checked so far."""
        self.largest: dict[str, list[float]] = {}
        """Quantity -> [largest drift (its unit), largest drift / scale] over the rows checked."""
        self._energy_peak = 0.0  # max T so far [J]
        self._distance_peak = 0.0  # max |c| so far [m]
        self._work = 0.0  # Σ τᵀ Δθ so far [J]
        self._work_size = 0.0  # Σ |τᵀ Δθ| so far [J]

    def check(self, rows: int, force: bool = False) -> tuple[int, str] | None:
        """Check the rows written so far, a block at a time (or all with ``force``).

        Args:
            rows: Rows written.
            force: Check every unchecked row (the run's end, a divergence).

        Returns:
            The first row that drifted and the cause, or ``None``.
        """
        if rows - self.checked < (1 if force else BLOCK):
            return None
        start, self.checked = self.checked, rows
        first: tuple[int, str] | None = None
        for name, unit, drift, size in self._drifts(start, rows):
            largest = self.largest.setdefault(name, [0.0, 0.0])
            largest[0] = max(largest[0], float(np.fmax.reduce(drift, initial=0.0)))
            counted = drift > FLOOR  # below it, no drift counts (module doc)
            if not counted.any():
                continue
            ratio = drift[counted] / size[counted]
            largest[1] = max(largest[1], float(np.fmax.reduce(ratio, initial=0.0)))
            over = np.flatnonzero(counted & (drift > self.tolerance * size))
            if over.size and (first is None or start + over[0] < first[0]):
                i = over[0]
                first = (
                    start + int(i),
                    f"{name} drifted by {drift[i]:.3g} {unit} from its start, more than "
                    f"{self.tolerance:g} of the run's scale {size[i]:.3g} {unit}: {self.hint}",
                )
        return first

    def meta(self) -> dict[str, Any]:
        """The record's ``meta["conservation"]``: the bound and each quantity's largest drifts.

        Per quantity: the largest drift (its unit) and the largest drift above :data:`FLOOR`
        over its scale (0 if none).
        """
        return {
            "tolerance": self.tolerance,
            **{
                name.replace(" ", "_"): {"drift": drift, "relative": relative}
                for name, (drift, relative) in self.largest.items()
            },
        }

    def _drifts(self, start: int, rows: int) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
        """(quantity, unit, drift, scale) at rows ``start`` … ``rows − 1`` (module doc)."""
        channel = self.recorder.channel
        time = channel("time")[start:rows]
        linear, angular = channel("momentum_linear"), channel("momentum_angular")
        energy = channel("kinetic_energy")[start:rows]
        peak = np.maximum.accumulate(np.maximum(energy, self._energy_peak))
        distance = np.linalg.norm(channel("center_of_mass")[start:rows], axis=1)
        far = np.maximum.accumulate(np.maximum(distance, self._distance_peak))
        self._energy_peak, self._distance_peak = float(peak[-1]), float(far[-1])
        scale = np.sqrt(2.0 * self.scales.mass * peak)  # [kg·m/s]
        force, torque = self.wrench[:3], self.wrench[3:]
        moved = linear[start:rows] - linear[0]
        if force.any():
            moved -= np.outer(time, force)
        drifts = [("momentum", "kg·m/s", np.abs(moved).max(axis=1), scale)]
        if not force.any():  # L changes by ∫ r_0 × F dt otherwise: not checked
            turned = angular[start:rows] - angular[0]
            if torque.any():
                turned -= np.outer(time, torque)
            size = scale * (self.scales.gyration + far)
            drifts.append(("angular momentum", "kg·m²/s", np.abs(turned).max(axis=1), size))
        if self.joints is not None:
            drifts.append(("energy identity", "J", *self._energy_drift(start, rows, peak)))
        return drifts

    def _energy_drift(
        self, start: int, rows: int, peak: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """|T(k) − T(0) − W(k)| and its scale max T + Σ|τᵀΔθ| at rows ``start`` … ``rows − 1``."""
        channel = self.recorder.channel
        energy = channel("kinetic_energy")
        low = max(start - 1, 0)  # the period from row j to j + 1 counts at row j + 1
        theta = channel("q")[low:rows, self.joints]
        torque = channel("torque_applied")[low : rows - 1]
        torque = np.where(np.isnan(torque), 0.0, torque)  # NaN: locked joints, which do not move
        works = np.einsum("ij,ij->i", torque, np.diff(theta, axis=0))
        if start == 0:
            works = np.concatenate(([0.0], works))
        work = self._work + np.cumsum(works)
        size = self._work_size + np.cumsum(np.abs(works))
        self._work, self._work_size = float(work[-1]), float(size[-1])
        return np.abs(energy[start:rows] - energy[0] - work), peak + size


def monitor(setup: Any, recorder: Recorder, meta: dict[str, Any]) -> ConservationMonitor:
    """The monitor of a run (module doc): the system's scales, the plant's wrench and torques.

    Args:
        setup: The run's :class:`~gjmctl.sim.loop.Setup`.
        recorder: The run's recorder.
        meta: The record's meta so far (its ``robots``, for a cooperative run's joints).
    """
    system, plant = setup.system, setup.plant
    model = getattr(system, "conserving_model", None)  # a capture's scene (robot and target)
    if model is None:
        model = system.tree.model if hasattr(system, "tree") else system.robot.model
    wrench = np.asarray(getattr(plant, "object_wrench", np.zeros(6)), dtype=float)
    held = setup.rate_period is None and not plant.implicit
    every_torque = float(setup.digital.delay).is_integer()
    locks = any(fault.mode == "lock" for fault in getattr(system, "faults", ()))
    locks = locks or getattr(system, "brakes", False)  # a team's brakes lock like a fault
    locks = locks or getattr(system, "dissipative", False)  # contact, a grasp: no work identity
    joints = _joint_columns(meta, setup.initial) if held and every_torque and not locks else None
    if getattr(plant, "adaptive", False):
        hint = "lower [simulation] tolerance or max_step"
    else:
        hint = "use [simulation] integrator = 'adaptive' or a smaller max_step"
    scales = system_scales(model, setup.initial.q)
    return ConservationMonitor(recorder, scales, setup.momentum_drift, wrench, joints, hint)


def _joint_columns(meta: dict[str, Any], initial: Any) -> np.ndarray:
    """The columns of the record's ``q`` that are joint angles, robot by robot (RunRecord.theta)."""
    robots = meta.get("robots")
    if not robots:
        return np.arange(7, len(initial.q))
    slices = [(int(robot["q_slice"][0]), int(robot["q_slice"][1])) for robot in robots]
    return np.concatenate([np.arange(first + 7, last) for first, last in slices])
