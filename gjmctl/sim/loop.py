"""The one simulation loop: controllers at T (and T1), a plant, a run record.

:func:`run` runs any :class:`Setup` — one robot or several holding an object,
any law (a bundled one or your own :class:`~gjmctl.control.Controller`), any
plant — and returns a :class:`~gjmctl.record.RunRecord`. A run starts with
every controller's :meth:`~gjmctl.control.Controller.begin` (a held torque or an
observer's estimate left by an earlier run is forgotten). At every control
instant kT each controller sees only its measurement built from the plant's
q and v, and the target at kT:

1. the system prepares the state (a cooperative robot that breaks down at kT
   is locked or goes limp);
2. every controller computes its command; a broken robot's torque is zero;
3. the plant advances to (k+1)T with the torques held — or, with velocity
   servos, the two-rate converters give rate commands at every T1 and the
   plant advances T1 by T1; the implicit discrete model (7) takes the law;
4. the system writes the record row: what it measured, the pose error and
   twist it computes itself, and the controllers' commands, W and μ.

Where a setup allows it (one robot, law (18) or (38), on the held-torque plant or
on velocity servos under the plain two-rate conversion, no dense output or
digital effects; or the cooperative robots under their distributed laws), steps
1–4 are one compiled call, whose records equal those of the Python step to
rounding. :func:`~gjmctl.sim.compiled.choose_route`, called once, decides, and
the record keeps the route and why (``meta["route"]``, ``meta["route_reason"]``;
:mod:`gjmctl.sim.compiled`).

A setup's ``digital`` effects (:mod:`gjmctl.sim.digital`) sit between the
two: the controllers see the measurements through its sensors (noise,
quantization) and the plant holds their commands delayed and clipped; the
record keeps the true state.

On the Python step every controller is called through a
:class:`~gjmctl.sim.controller_checks.ControllerGuard`, which checks what it returns every
period; a controller that fails ends the run at that period, whose row is recorded.

A run that diverges (:mod:`gjmctl.sim.divergence`: a non-finite state, or
joint rates above ``DIVERGED_RATE``) or whose controller fails stops with
:class:`~gjmctl.exceptions.DivergenceError`, an interrupted one (Ctrl-C, raised
after the period it came in: :mod:`gjmctl.sim.interrupts`) with
``KeyboardInterrupt``; both carry or save the partial record
(``complete: false``), saved first to the output path if one was given — or,
if that write fails, to the temporary folder (``record.path``,
``record.save_error``). The output is checked before the run starts; a joint
that leaves its URDF limits is noted in the record and
warned about once (:mod:`gjmctl.sim.limits`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gjmctl.control.base import Controller
from gjmctl.dense import advance_dense
from gjmctl.exceptions import DivergenceError, GjmctlError, RecordWriteError
from gjmctl.file_io import check_output
from gjmctl.plant import Plant, PlantState
from gjmctl.record import Recorder, RunRecord, keep_record, peak
from gjmctl.sim.compiled.route import choose_route
from gjmctl.sim.compiled.stepper import kernel_stepper
from gjmctl.sim.conservation import DEFAULT_DRIFT, monitor
from gjmctl.sim.controller_checks import ControllerGuard, begin_controllers
from gjmctl.sim.digital import IDEAL, DigitalRun, DigitalSettings
from gjmctl.sim.divergence import divergence
from gjmctl.sim.interrupts import PeriodInterrupts
from gjmctl.sim.limits import note_joint_limits
from gjmctl.sim.system import StepValues
from gjmctl.trajectory import Trajectory


@dataclass(frozen=True)
class Setup:
    """Everything a run needs (:func:`gjmctl.sim.build.build` makes one from a scenario).

    Attributes:
        system: What is simulated (:class:`~gjmctl.sim.system.RobotSystem` or
            :class:`~gjmctl.sim.system.CoopRobotsSystem`).
        controllers: One controller per robot (wrapped in a two-rate
            converter for velocity servos).
        trajectory: The desired pose of the controlled frame over time.
        plant: The plant (:class:`~gjmctl.plant.Plant`).
        initial: The initial (zero-momentum) plant state.
        period: Control period T [s].
        duration: Planned run length [s].
        meta: Scenario entries of the record's ``meta``.
        rate_period: T1 [s] of velocity servos, ``None`` for torque plants.
        dense_samples: Instants recorded inside each period (the held-torque
            plant's dense output, :mod:`gjmctl.dense`); 0: none.
        digital: Computation delay, sensor noise and actuator limits
            (:mod:`gjmctl.sim.digital`); default none.
        route: ``"auto"``, ``"python"`` or ``"compiled"``
            (:func:`~gjmctl.sim.compiled.choose_route`).
        momentum_drift: The conservation monitor's bound, relative to the run's own scale
            (:mod:`gjmctl.sim.conservation`) [-].
    """

    system: Any
    controllers: Sequence[Controller]
    trajectory: Trajectory
    plant: Plant
    initial: PlantState
    period: float
    duration: float
    meta: dict[str, Any]
    rate_period: float | None = None
    dense_samples: int = 0
    digital: DigitalSettings = IDEAL
    route: str = "auto"
    momentum_drift: float = DEFAULT_DRIFT

    @property
    def robot(self) -> Any:
        """The robot of a single-robot setup."""
        return self.system.robot

    @property
    def controller(self) -> Controller:
        """The controller of a single-robot setup."""
        return self.controllers[0]

    def with_controller(self, controller: Controller) -> Setup:
        """The same run with the single robot's controller replaced (e.g. your own law)."""
        meta = {**self.meta, "controller": type(controller).__name__}
        return dataclasses.replace(self, controllers=[controller], meta=meta)


def run(
    setup: Setup,
    output: str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> RunRecord:
    """Run the closed loop for the setup's duration (module doc).

    Args:
        setup: What to run.
        output: Where to save the record (atomically), also when the run
            fails part-way.
        progress: Called as ``progress(step, steps)`` after each control step.

    Returns:
        The complete run record (``meta["wall_time"]`` set).

    Raises:
        OutputError: ``output`` cannot be written (checked before the run starts).
        DivergenceError: The state exploded, a controller failed (its ``__cause__`` is the
            :class:`~gjmctl.exceptions.ControllerError`, :mod:`gjmctl.sim.controller_checks`),
            or the plant raised a :class:`~gjmctl.GjmctlError` or a numerical ``ValueError``
            (a singular matrix) part-way; ``.record`` is the partial record.
        RecordWriteError: The run is complete but ``output`` could not be
            written; ``.record.path`` is its copy in the temporary folder.
        ControllerError: A controller's ``begin()`` raised (before the first period).
        KeyboardInterrupt: Ctrl-C: raised after the period it came in (whose row is recorded)
            or after the record is saved (:mod:`gjmctl.sim.interrupts`); the record — partial,
            or complete when the run had finished — is saved to ``output`` and is the
            exception's ``record`` attribute.
        Exception: Anything else raised part-way (your ``progress``): the partial record is
            kept as well, as the exception's ``record`` attribute, and a note says where.
    """
    if output is not None:  # refused before the run (OutputError), not after it
        check_output(output, "run record")
    system, plant, period = setup.system, setup.plant, setup.period
    steps = round(setup.duration / period)
    system.begin(plant)
    begin_plant = getattr(plant, "begin", None)  # the step rule's proposal and counts
    if begin_plant is not None:
        begin_plant()
    begin_controllers(setup.controllers)  # every run of a setup starts alike
    plan = choose_route(setup)
    meta = {**system.meta(), **setup.meta, "digital": setup.digital.meta(), **plan.route.meta()}
    recorder = Recorder({**meta, "duration": setup.duration}, capacity=steps + 1)
    if plan.kernel is not None:
        kernel = plan.kernel
        step_once = kernel_stepper(kernel.kernel, setup, recorder, steps, kernel.conditions)
    else:
        step_once = _stepper(setup, recorder, steps, plan.servos)
    watch = monitor(setup, recorder, meta)
    started = time.perf_counter()
    name = setup.meta.get("scenario_name", "run")
    interrupts = PeriodInterrupts()  # Ctrl-C: after the period it comes in, never in a save

    def finish(complete: bool, status: str) -> RunRecord:
        interrupts.saving = True  # a Ctrl-C from here on waits: the record is written whole
        record = recorder.record(complete, status)
        record.meta["wall_time"] = time.perf_counter() - started
        record.meta["plant_steps"] = _plant_steps(plant, plan)
        record.meta["conservation"] = watch.meta()
        note_joint_limits(record, system)
        record.meta.update(system.closing_meta(record))  # what the system reads from its run
        if output is not None and not keep_record(record, output) and complete:
            raise RecordWriteError(f"{name}: the run is complete, but {record.save_error}", record)
        return record  # a partial record's save_error is read by whoever catches the exception

    def drifted(rows: int, force: bool) -> None:
        """End the run at the first row that drifted, if one did (gjmctl.sim.conservation)."""
        drift = watch.check(rows, force)
        if drift is not None:
            row, cause = drift
            recorder.wrote(row + 1)  # the record ends where the drift is first seen
            message = f"conservation failed at t = {row * period:.3f} s: {cause}"
            raise DivergenceError(f"{name}: {message}", finish(False, message))

    step = 0
    try:
        for step in range(steps + 1):
            cause = step_once(step)
            if cause is not None:
                drifted(recorder.count, force=True)  # judged up to the divergence
                message = f"diverged at t = {(step + 1) * period:.3f} s: {cause}"
                raise DivergenceError(f"{name}: {message}", finish(False, message))
            drifted(recorder.count, force=step == steps)
            if progress is not None:
                progress(step, steps)
            interrupts.check()  # a Ctrl-C during the period: raised now, its row recorded
    except KeyboardInterrupt as interrupt:
        interrupt.record = finish(False, f"interrupted at t = {step * period:.3f} s")
        raise
    except (GjmctlError, ArithmeticError, ValueError) as exc:  # gave up part-way: keep the record
        if isinstance(exc, DivergenceError):
            raise
        kind = "" if isinstance(exc, GjmctlError) else f"{type(exc).__name__}: "
        message = f"failed at t = {step * period:.3f} s: {kind}{exc}"
        raise DivergenceError(f"{name}: {message}", finish(False, message)) from exc
    except Exception as exc:  # anything else (your progress callback, a bug): the record kept
        record = finish(False, f"failed at t = {step * period:.3f} s: {type(exc).__name__}: {exc}")
        exc.add_note(f"{name}: {record.save_error or f'partial record kept in {record.path}'}")
        exc.record = record  # type: ignore[attr-defined]
        raise
    else:
        record = finish(True, "complete")
        interrupts.check(record)  # a Ctrl-C during the final save: raised now, the record kept
        return record
    finally:
        interrupts.close()


def _stepper(
    setup: Setup, recorder: Recorder, steps: int, servos: Callable[..., tuple] | None
) -> Callable[[int], str | None]:
    """One control step k: record it, advance the plant to (k+1)T, say why it diverged if it did.

    The reference step, for every setup (:mod:`gjmctl.sim.compiled` takes the same step in
    one compiled call where it applies). ``servos``: the compiled servo period where it
    applies (:class:`~gjmctl.sim.compiled.RoutePlan`), else ``None``.
    """
    guard = ControllerGuard(setup.controllers)  # what the controllers return is checked
    system, plant, controllers, period = setup.system, setup.plant, guard.controllers, setup.period
    target_at = setup.trajectory.target
    none = np.full(system.n, np.nan)
    none.flags.writeable = False  # the "no torque / no rate" row, shared, never copied
    samples = setup.dense_samples
    offsets = period * np.arange(samples) / samples  # the dense instants from kT
    no_samples = np.full((samples, system.n), np.nan)  # the last instant's: no period follows
    state = setup.initial
    digital = setup.digital.start(period, setup.rate_period)

    margins_so_far: list[float] = []  # the record's μ(k), for a divergence's message

    def step_once(step: int) -> str | None:
        nonlocal state
        t = step * period
        state = system.prepare(state, t, plant)
        measured = system.measure(state)
        target = target_at(t)
        measurements = digital.sense(system.measurements(measured))
        outputs = [c.command(m, target) for c, m in zip(controllers, measurements, strict=True)]
        broken = system.broken(t)
        torques = [
            np.zeros_like(out.torque) if h in broken else out.torque
            for h, out in enumerate(outputs)
        ]
        applied, rates, estimates, dense = none, none, None, None
        if step < steps and guard.failure is None:  # a failed controller's period is the last
            if samples:  # one held torque a period (a whole delay, checked)
                held = digital.torques(torques, broken)[-1][1]
                dense = advance_dense(plant, state, system.stack(held), period, samples)
                state, applied = dense.state, _applied(system, held, none)
            elif servos is not None:
                state, rates, estimates = servos(state, measured)
            elif setup.rate_period is not None:
                state, rates, estimates = _servo_period(setup, state, measurements, digital, broken)
                if hasattr(plant, "period_torques"):  # drives with a torque behind them
                    applied = _applied(system, plant.period_torques(), none)
            elif plant.implicit:
                target_next = target_at(t + period)
                law = controllers[0]
                state = plant.advance(state, lambda s: law.command(s, target_next).torque, period)
                applied = plant.last_torque
            else:  # the last of the period's held torques is recorded (gjmctl.sim.digital)
                for part, held in digital.torques(torques, broken):
                    state = plant.advance(state, system.stack(held), part * period)
                applied = _applied(system, held, none)
        elif setup.rate_period is not None:  # the last instant: observers still see it
            for controller, measurement in zip(controllers, measurements, strict=True):
                controller.observe(measurement)
            estimates = _estimates(controllers)
        margins = [
            np.nan if h in broken else _margin(c, m, period)
            for h, (c, m) in enumerate(zip(controllers, measurements, strict=True))
        ]
        plant_margins = [  # μ of the same gains on the plant's dispersed model (§dispersion)
            np.nan if h in broken else _margin(c, m, period)
            for h, (c, m) in enumerate(system.on_plant(measured, controllers))
        ]
        values = StepValues(outputs, torques, applied, rates, margins, estimates, plant_margins)
        row = system.row(t, measured, target, values)
        row.update(digital.row(measurements))
        if samples:  # θ, θ̇ inside [kT, (k+1)T) (gjmctl.dense)
            inside = (no_samples, no_samples) if dense is None else (dense.theta, dense.theta_dot)
            row.update(
                dense_time=t + offsets,
                dense_theta=inside[0],
                dense_theta_dot=inside[1],
            )
        recorder.append(**row)
        guard.check(step)  # a controller that failed ends the run, its period's row kept
        margins_so_far.append(peak(margins))
        return divergence(state, margins_so_far)  # read only on a divergence

    return step_once


def _servo_period(
    setup: Setup, state: PlantState, measurements: list, digital: DigitalRun, broken: dict[int, str]
) -> tuple[PlantState, np.ndarray, np.ndarray | None]:
    """One period T on velocity servos: n = T/T1 rate commands (eq. (40)/(48)) and plant steps.

    The servos hold each rate command as :meth:`DigitalRun.rates` gives it (delayed,
    clipped), and the converters see the measurements through its sensors. The drives of
    the ``broken`` robots are switched off (torque servos, :mod:`gjmctl.torque_servo`).

    Returns:
        The state at (k+1)T, the first T1 rate commands of the period
        (stacked robot by robot, each in its own θ order) and the observers'
        estimates right after their update at kT (``None`` without observers).
    """
    system, controllers, plant = setup.system, setup.controllers, setup.plant
    first = estimates = None
    for _ in range(controllers[0].substeps):
        rates = [c.rate_command(m) for c, m in zip(controllers, measurements, strict=True)]
        if first is None:
            first, estimates = np.concatenate(rates), _estimates(controllers)
            if broken and hasattr(plant, "switch_off"):  # a broken robot's drives give none
                off = [np.full(len(r), float(h in broken)) for h, r in enumerate(rates)]
                plant.switch_off(system.stack(off) > 0.0)
        for part, held in digital.rates(rates):
            state = plant.advance(state, system.stack(held), part * setup.rate_period)
        measurements = digital.sense(system.measurements(system.measure(state)))
    return state, first, estimates


def _plant_steps(plant: Plant, plan: Any) -> dict[str, int] | None:
    """The plant's RK4 steps over the run; ``None`` for a plant that counts none.

    Counted where they were taken: the compiled period, the compiled servo period, or the
    plant (:class:`~gjmctl.plant.SteppedPlant`): steps accepted and rejected, and hold
    intervals where the error control gave up (:class:`~gjmctl.integrator.StepCount`).
    """
    if plan.kernel is not None:
        counts = plan.kernel.kernel.plant_steps
    elif plan.servos is not None:
        counts = plan.servos.plant_steps
    elif getattr(plant, "count", None) is not None:
        counts = plant.count[1:]
    else:
        return None
    return dict(zip(("accepted", "rejected", "gave_up"), map(int, counts), strict=True))


def _estimates(controllers: Sequence[Any]) -> np.ndarray | None:
    """Each converter's observer estimate f̂ʰ, shape (m, 6), or ``None`` without observers."""
    if controllers[0].estimate is None:
        return None
    return np.array([c.estimate for c in controllers])


def _applied(system: Any, torques: list[np.ndarray], none: np.ndarray) -> np.ndarray:
    """The torque the plant received: NaN on the joints of locked robots."""
    locked = system.locked
    if not locked:
        return torques[0] if len(torques) == 1 else np.concatenate(torques)
    return np.concatenate(
        [np.full(t_h.shape, np.nan) if h in locked else t_h for h, t_h in enumerate(torques)]
    )


def _margin(controller: Controller, measurement: Any, period: float) -> float:
    """μ(k) of a controller at its measurement, NaN for one that states none."""
    damping_margin = getattr(controller, "damping_margin", None)
    return np.nan if damping_margin is None else float(damping_margin(measurement, period))
