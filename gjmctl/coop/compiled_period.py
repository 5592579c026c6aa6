"""The cooperative robots' control period as one compiled call (:mod:`gjmctl.sim.compiled`).

For M robots holding one object under their distributed laws (§distributed-gjm), the loop's
step (the tree's measured state, every robot's measurement and law (18)/(38) with its Jʰ
(46), μʰ(k), the record row, the plant to (k+1)T) is a sequence of the compiled module's
pieces. ``gjmctl._native.CoopPeriod`` (native/coop_period.cpp) takes the same pieces — the
very objects the Python step calls: the tree's pass, the robot views, each law's share model
and ``TaskLaw``, the plant's RK4 loop or servo period — in one call a period, and writes the
row straight into the record's arrays (:meth:`gjmctl.record.Recorder.table`).

It applies only where it computes what the Python step computes (tests/test_coop_period.py
compares whole records): the system's plant is its own tree (no dispersed models); robot h's
controller is a :class:`~gjmctl.coop.DistributedLaw` with a compiled kernel (law (18)/(38),
``damping="gjm"``), or on velocity servos that law inside a plain
:class:`~gjmctl.coop.two_rate.CoopTwoRateConverter`; the held-torque plant with its compiled
RK4 loop or the cooperative velocity-servo plant; no dense output, no digital effect;
breakdowns only of mode ``"limp"`` and only under held torques. A bundled class's subclass
qualifies where it redefines none of the methods the kernel replaces
(:func:`gjmctl.native.redefined`). Anything else takes the Python step, and the record says
why.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from gjmctl.coop.compiled_servos import CompiledServoPeriod, converter_refusal
from gjmctl.coop.control import DistributedLaw
from gjmctl.coop.plant import CoopTorquePlant, CoopVelocityServoPlant
from gjmctl.native import compiled, redefined, step_control
from gjmctl.sim.compiled.route import Declined, PeriodKernel
from gjmctl.sim.divergence import DIVERGED_RATE


def compiled_period(setup: Any) -> PeriodKernel | Declined:
    """The cooperative robots' whole control period as one ``CoopPeriod`` call, or why not."""
    system = setup.system
    tree = system.tree
    declined = _plant_refusal(setup) or _law_refusal(setup)
    if declined is not None:
        return Declined(declined)
    laws = _laws(setup)
    kernel = compiled.CoopPeriod(
        tree=tree.dynamics.kernel,
        views=system.views.kernel,
        models=[law.compiled.kernel for law in laws],
        laws=[law.kernel for law in laws],
        v_indices=[list(law.branch.v_indices) for law in laws],
        poi=tree.poi.to_se3().homogeneous,
        shares=system.share_rows,
        plant=_period_plant(setup),
        period=setup.period,
        diverged_rate=DIVERGED_RATE,
    )
    return PeriodKernel(kernel, _broken_flags(system))


def _laws(setup: Any) -> list[DistributedLaw]:
    """Robot h's law at index h (inside the converters on velocity servos)."""
    controllers = list(setup.controllers)
    return [c.law for c in controllers] if setup.rate_period is not None else controllers


def _law_refusal(setup: Any) -> str | None:
    """Why robot h's law is not one ``CoopPeriod`` computes: a compiled law on this tree."""
    tree = setup.system.tree
    if setup.rate_period is not None:
        declined = converter_refusal(setup.controllers)
        if declined is not None:
            return declined
    laws = _laws(setup)
    if len(laws) != tree.count:
        return f"{len(laws)} controllers for {tree.count} robots"
    for h, law in enumerate(laws):
        base, changed = redefined(law, (DistributedLaw,))
        if base is None or changed:
            return f"robot {h}'s controller {type(law).__name__} is not the DistributedLaw (46)"
        if law.system is not tree or law.index != h:
            return f"robot {h}'s law is not robot {h}'s of this tree"
        if law.kernel is None or law.compiled is None:
            return f"robot {h}'s law has no compiled kernel ({law.kernel_refusal})"
    return None


def _plant_refusal(setup: Any) -> str | None:
    """Why the plant is not one ``CoopPeriod`` drives (module doc)."""
    plant, system = setup.plant, setup.system
    if system.plant_tree is not system.tree or plant.system is not system.tree:
        return "the plant's tree is not the controllers' (a dispersed plant, §dispersion)"
    if setup.rate_period is not None:
        base, changed = redefined(plant, (CoopVelocityServoPlant,))
        if base is None or changed:
            return f"the plant {type(plant).__name__} is not the CoopVelocityServoPlant"
        return "faults with velocity servos are the Python step's" if system.faults else None
    base, changed = redefined(plant, (CoopTorquePlant,))
    if base is None or changed:
        return f"the plant {type(plant).__name__} is not the CoopTorquePlant"
    if not isinstance(plant.loop, compiled.HeldTorqueRK4):
        return "the plant's RK4 loop is not the compiled one"
    if any(fault.mode != "limp" for fault in system.faults):
        return "a 'lock' breakdown is an impulse, then a constrained plant (the Python step's)"
    return None


def _period_plant(setup: Any) -> Any:
    """The plant as ``CoopPeriod`` drives it: the held-torque RK4 loop, or the servo period."""
    plant = setup.plant
    if setup.rate_period is None:
        return compiled.CoopHeldTorque(
            plant.loop, duration=setup.period, control=step_control(plant)
        )
    servos = CompiledServoPeriod(setup.controllers, plant, setup.rate_period)
    return compiled.CoopServoTwoRate(servos.kernel, servos.observer_states(), plant.object_wrench)


def _broken_flags(system: Any) -> Callable[[float], tuple[list[bool]]]:
    """The step's argument after the target: which robots are broken (limp) at t."""
    robots = range(system.count)
    intact = ([False] * system.count,)

    def broken(t: float) -> tuple[list[bool]]:
        if not system.faults:
            return intact
        now = system.broken(t)
        return ([h in now for h in robots],)

    return broken
