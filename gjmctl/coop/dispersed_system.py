"""Robots holding an object whose plant is dispersed: the controllers keep the nominal tree.

As :mod:`gjmctl.sim.dispersed` for one robot (§dispersion): the controllers measure with the
nominal tree and the plant simulates the same robots on their dispersed models. The record
row is the nominal row with the plant tree's momentum, CoM and kinetic energy, the observed
wrench from the plant's branches, and μ of the same gains on the plant's tree
(``plant_damping_margin``; per robot ``robot_plant_damping_margin``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gjmctl.control.base import Target
from gjmctl.coop.faults import Fault
from gjmctl.coop.robots_system import CoopRobotsSystem
from gjmctl.coop.state import CoopState
from gjmctl.coop.system import CooperativeSystem
from gjmctl.record import peak
from gjmctl.sim.system import StepValues


class DispersedCoopSystem(CoopRobotsSystem):
    """Robots holding an object: the controllers' tree, the plant's tree (module doc).

    Args:
        tree: The assembled cooperative tree (the controllers' model).
        shares: A_h of each robot, 6×6 diagonal.
        faults: Validated breakdowns.
        plant_tree: The same tree of the dispersed robots (the plant's).
        plant_laws: Each robot's law on ``plant_tree`` (its μ is the plant's).
    """

    def __init__(
        self,
        tree: CooperativeSystem,
        shares: list[np.ndarray],
        faults: tuple[Fault, ...],
        plant_tree: CooperativeSystem,
        plant_laws: list[Any],
    ) -> None:
        super().__init__(tree, shares, faults)
        self.plant_tree = plant_tree
        self.plant_laws = plant_laws

    def on_plant(self, measured: CoopState, controllers: list) -> list[tuple[Any, Any]]:
        """Each robot's law on the plant's tree and its (model-free) measurement."""
        return list(zip(self.plant_laws, self.measurements(measured), strict=True))

    def row(self, t: float, measured: CoopState, target: Target, values: StepValues) -> dict:
        """The nominal row with the plant tree's momentum, CoM, energy and μ (module doc)."""
        row = super().row(t, measured, target, values)
        plant = self.plant_tree.state_from_qv(measured.q, measured.v).tree
        row.update(
            momentum_linear=plant.momentum.linear,
            momentum_angular=plant.momentum.angular,
            center_of_mass=plant.center_of_mass,
            kinetic_energy=plant.kinetic_energy,
            plant_damping_margin=peak(values.plant_margins),
            robot_plant_damping_margin=values.plant_margins,
        )
        return row
