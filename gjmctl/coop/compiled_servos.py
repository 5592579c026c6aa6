"""One control period of the cooperative loop on velocity servos, in one compiled call.

On velocity servos the loop's Python step (``gjmctl.sim.loop._servo_period``) spends each
period T in n = T/T1 rounds of: every robot's observer update (50) and rate
command (48) from its share model (47)
(:class:`~gjmctl.coop.two_rate.CoopTwoRateConverter`), then one T1 of the
servo plant (:class:`~gjmctl.coop.plant.CoopVelocityServoPlant`). In Python that
is ~ 80 small NumPy and Pinocchio calls a T1. :class:`CompiledServoPeriod` runs
the same rounds, in the same order, in one call of
``gjmctl._native.CoopServoPeriod`` (the Python route is the reference it is
tested against, ``tests/test_coop_share_pass.py``). The laws still run in
Python at kT: it takes each converter's held torque τ_dʰ(k), and it reads and
writes back each robot's observer state, so the converters stay the single
record of the run (the last instant's update and the recorded estimates are
theirs).

:func:`compiled_servo_period` gives it to the loop's Python step
(:mod:`gjmctl.sim.compiled`) only where it reproduces the Python rounds:
cooperative converters on a cooperative velocity-servo plant, and no digital
effects (§digital-effects: the delay line and sensors sit between the converters
and the servos).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from gjmctl.control.two_rate import ReducedModel
from gjmctl.coop.plant import CoopVelocityServoPlant
from gjmctl.coop.two_rate import CoopTwoRateConverter
from gjmctl.native import compiled, model_arrays, redefined, step_control
from gjmctl.plant import PlantState
from gjmctl.sim.compiled.route import Declined


class CompiledServoPeriod:
    """Every robot's T1 rounds of one period T and the plant's T1 steps, compiled (module doc).

    Args:
        converters: Robot h's :class:`CoopTwoRateConverter` at index h.
        plant: The cooperative velocity-servo plant.
        rate_period: T1 [s].
    """

    def __init__(
        self,
        converters: Sequence[CoopTwoRateConverter],
        plant: CoopVelocityServoPlant,
        rate_period: float,
    ) -> None:
        self.converters = list(converters)
        self.plant = plant
        laws = [c.law for c in self.converters]
        system = laws[0].system  # the controllers' model; the plant's tree may differ (§dispersion)
        first = self.converters[0]
        self.kernel = compiled.CoopServoPeriod(
            tree=model_arrays(plant.system.model),
            branches=[model_arrays(system.branch_models[law.index]) for law in laws],
            shares=[np.diag(law.share) for law in laws],
            v_indices=[list(law.branch.v_indices) for law in laws],
            nominal_inertias=[c.nominal_inertia for c in self.converters],
            object_mass=system.obj.mass,
            object_inertia=system.obj.inertia_tensor,
            poi=system.poi.p,
            rows=list(system.rows),
            decay=first.observer.decay,
            fast_period=first.fast_period,
            substeps=first.substeps,
            control=step_control(plant),  # as plant.advance over each T1
        )
        """The compiled ``gjmctl._native.CoopServoPeriod``."""

    @property
    def plant_steps(self) -> tuple[int, int, int]:
        """The plant's RK4 steps so far: (accepted, rejected, intervals given up)."""
        return self.kernel.plant_steps

    @property
    def observers(self) -> list[Any]:
        """Each converter's :class:`~gjmctl.coop.two_rate.ShareObserver`, robot h at index h."""
        return [c.estimator for c in self.converters]

    def observer_states(self) -> list[tuple[np.ndarray, tuple | None]]:
        """Each observer as the compiled period takes it: (f̂ʰ, ``None`` or (Hʰ, cʰ, ζʰ))."""
        return [(o.estimate, None if o.last is None else tuple(o.last)) for o in self.observers]

    def __call__(
        self, state: PlantState, measured: Any = None
    ) -> tuple[PlantState, np.ndarray, np.ndarray]:
        """The period from the state at kT (each converter's ``command`` already run at kT).

        ``measured`` (the loop's measured state) is not needed: the converters hold their
        share models.

        Returns:
            The state at (k+1)T, the first T1 rate commands (robot by robot, each
            in its θ order) and the observers' estimates f̂ʰ right after their
            update at kT, shape (m, 6) — what ``_servo_period`` returns.
        """
        torques = [c.torque for c in self.converters]
        q, v, first, estimates, after = self.kernel.run(
            state.q, state.v, torques, self.observer_states(), self.plant.object_wrench
        )
        for observer, (estimate, last) in zip(self.observers, after, strict=True):
            observer.observer.estimate = estimate
            observer.last = ReducedModel(*last)
        return PlantState(q, v), first, estimates


def converter_refusal(controllers: Sequence[Any]) -> str | None:
    """Why the controllers are not the cooperative converters (47)–(50) this period runs."""
    for h, converter in enumerate(controllers):
        base, changed = redefined(converter, (CoopTwoRateConverter,))
        if base is None or changed:
            return (
                f"robot {h}'s controller {type(converter).__name__} is not the "
                "CoopTwoRateConverter (47)-(50)"
            )
    return None


def compiled_servo_period(setup: Any) -> CompiledServoPeriod | Declined:
    """The Python step's cooperative servo periods compiled, or why not (module doc).

    Cooperative converters on the :class:`CoopVelocityServoPlant`, no digital effect
    (§digital-effects: the delay line and sensors sit between the converters and the servos).
    """
    plant = setup.plant
    base, changed = redefined(plant, (CoopVelocityServoPlant,))
    if base is None or changed:
        return Declined(f"the plant {type(plant).__name__} is not the CoopVelocityServoPlant")
    if not setup.digital.ideal:
        return Declined("digital effects ([digital]) stand between the converters and the servos")
    declined = converter_refusal(setup.controllers)
    if declined is not None:
        return Declined(declined)
    return CompiledServoPeriod(setup.controllers, plant, setup.rate_period)
