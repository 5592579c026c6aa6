"""The cooperative loop's control step as one compiled call, where a setup allows it.

For M robots holding one object under their distributed laws (§distributed-gjm),
the loop's step (:func:`gjmctl.sim.loop._stepper` with
:class:`~gjmctl.sim.system.CoopRobotsSystem`: the tree's measured state, every
robot's measurement and law (18)/(38) with its Jʰ (46), μʰ(k), the record row,
the plant to (k+1)T) calls the compiled module's pieces one after another with
Python bookkeeping between them: ≈ 570 µs a period for the three robots of
``coop_tracking``, of which the compiled pieces take ≈ 110 (≈ 980 µs and ≈ 300
on velocity servos, ``coop_velocity``). ``gjmctl._native.CoopPeriod``
(native/coop_period.cpp) takes the same pieces — the very objects the Python
step calls: the tree's pass, the robot views, each law's share model and
``TaskLaw``, the plant's RK4 loop or servo period — in one call a period, and
writes the row straight into the record's arrays
(:meth:`gjmctl.record.Recorder.table`): ≈ 80 µs a period on ``coop_tracking``,
≈ 300 µs on ``coop_velocity`` (docs/performance.md).

It applies only where it computes exactly what the Python step computes
(tests/test_coop_period.py compares whole records): a
:class:`~gjmctl.sim.system.CoopRobotsSystem` whose plant is its own tree (no
dispersed models); robot h's controller a :class:`~gjmctl.coop.DistributedLaw`
itself, with a compiled kernel (law (18)/(38) as bundled, ``damping="gjm"``), or
on velocity servos that law inside a plain
:class:`~gjmctl.coop.two_rate.CoopTwoRateConverter` with the compiled servo
period; the held-torque plant with its compiled RK4 loop or the cooperative
velocity-servo plant; no dense output, no digital effect; breakdowns only of
mode ``"limp"`` and only under held torques. Anything else takes the Python step.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from gjmctl.coop.control import DistributedLaw
from gjmctl.coop.plant import CoopTorquePlant, CoopVelocityServoPlant
from gjmctl.coop.servo_period import CompiledServoPeriod
from gjmctl.coop.two_rate import CoopTwoRateConverter
from gjmctl.native import compiled
from gjmctl.plant import rk4_steps
from gjmctl.record import Recorder
from gjmctl.sim.divergence import DIVERGED_RATE
from gjmctl.sim.kernel_step import kernel_stepper
from gjmctl.sim.system import CoopRobotsSystem


def coop_laws(setup: Any) -> list[DistributedLaw] | None:
    """Robot h's law at index h where the compiled period computes them, else ``None``.

    On a torque plant the controllers themselves; on velocity servos the laws inside
    plain cooperative converters. Each must be a :class:`DistributedLaw` itself with its
    compiled kernel and share pass, on the system's own tree, robot h at index h.
    """
    system = setup.system
    if compiled is None or type(system) is not CoopRobotsSystem:
        return None
    tree = system.system
    if system.physical is not tree:
        return None
    controllers = list(setup.controllers)
    if setup.rate_period is not None:
        if not all(type(c) is CoopTwoRateConverter for c in controllers):
            return None
        controllers = [c.law for c in controllers]
    if len(controllers) != tree.count:
        return None
    for h, law in enumerate(controllers):
        if type(law) is not DistributedLaw or law.kernel is None or law.compiled is None:
            return None
        if law.system is not tree or law.index != h:
            return None
    return controllers


def coop_plant_applies(setup: Any) -> bool:
    """Whether ``gjmctl._native.CoopPeriod`` can drive the setup's plant (module doc).

    The system's own tree, no dense output, no digital effect; the held-torque plant with
    its compiled RK4 loop and no lock (a lock is an impulse, then a constrained plant,
    :mod:`gjmctl.coop.plant`), or the cooperative velocity-servo plant without faults
    (whose converters :func:`coop_laws` has checked).
    """
    plant, tree, faults = setup.plant, setup.system.system, setup.system.faults
    if setup.dense_samples or not setup.digital.ideal or plant.system is not tree:
        return False
    if setup.rate_period is None:
        held = type(plant) is CoopTorquePlant and isinstance(plant._loop, compiled.HeldTorqueRK4)
        return held and all(fault.mode == "limp" for fault in faults)
    return type(plant) is CoopVelocityServoPlant and not faults


def coop_plant(setup: Any) -> Any:
    """The setup's plant as ``gjmctl._native.CoopPeriod`` drives it (:func:`coop_plant_applies`).

    The held-torque plant's compiled RK4 loop (``CoopHeldTorque``), or the velocity servos'
    compiled period with the converters' observers as they are at the start
    (``CoopServoTwoRate``).
    """
    plant = setup.plant
    if setup.rate_period is None:
        steps = rk4_steps(setup.period, plant.max_step)
        return compiled.CoopHeldTorque(plant._loop, step=setup.period / steps, steps=steps)
    servos = CompiledServoPeriod(setup.controllers, plant, setup.rate_period)
    return compiled.CoopServoTwoRate(servos.kernel, servos.observer_states(), plant.object_wrench)


def coop_period_applies(setup: Any) -> bool:
    """Whether ``setup`` runs on the compiled cooperative period (module doc)."""
    return coop_laws(setup) is not None and coop_plant_applies(setup)


def compiled_coop_stepper(
    setup: Any, recorder: Recorder, steps: int
) -> Callable[[int], str | None] | None:
    """The cooperative loop's step k on ``CoopPeriod``, ``None`` where it does not apply.

    The step and its arguments are :func:`~gjmctl.sim.kernel_step.kernel_stepper`'s.
    """
    if not coop_period_applies(setup):
        return None
    laws, plant, system = coop_laws(setup), coop_plant(setup), setup.system
    tree = system.system
    kernel = compiled.CoopPeriod(
        tree=tree.dynamics.kernel,
        views=system.views.kernel,
        models=[law.compiled.kernel for law in laws],
        laws=[law.kernel for law in laws],
        v_indices=[list(law.branch.v_indices) for law in laws],
        poi=tree.poi.to_se3().homogeneous,
        shares=system.share_rows,
        plant=plant,
        period=setup.period,
        diverged_rate=DIVERGED_RATE,
    )
    robots = range(tree.count)
    intact = ([False] * tree.count,)

    def broken(t: float) -> tuple[list[bool]]:
        """Which robots are broken (limp) at t."""
        if not system.faults:
            return intact
        now = system.broken(t)
        return ([h in now for h in robots],)

    return kernel_stepper(kernel, setup, recorder, steps, broken)
