"""Systems whose plant is dispersed: the controllers keep the nominal model (§dispersion).

The controllers measure with the nominal robot (or tree) and the plant
simulates the same robot on its dispersed model (:mod:`gjmctl.dispersion`).
A record row is then the nominal system's row with what only the plant's
model knows in place of the nominal estimates:

* ``momentum_linear``, ``momentum_angular`` and ``center_of_mass`` are the
  plant's: the conserved ones (zero, still); the nominal inertias at the
  same q, v would show a momentum that is not zero;
* the observed wrench of a cooperative run comes from the plant's branches;
* :data:`~gjmctl.dispersion.DISPERSION_CHANNELS`: μ of the same gains on the
  plant's model (``plant_damping_margin``; per robot ``robot_plant_damping_margin``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gjmctl.control.base import Target
from gjmctl.coop import CooperativeSystem, CoopState
from gjmctl.coop.faults import Fault
from gjmctl.dynamics import State
from gjmctl.record import peak
from gjmctl.robot import Robot
from gjmctl.sim.system import CoopRobotsSystem, RobotSystem, StepValues


class DispersedRobotSystem(RobotSystem):
    """One robot: the controller's ``robot``, the plant's ``plant_robot`` (module doc).

    Args:
        robot: The robot (the controller's model).
        plant_robot: The same robot on the plant's dispersed model.
    """

    def __init__(self, robot: Robot, plant_robot: Robot) -> None:
        super().__init__(robot)
        self.plant_robot = plant_robot
        self._last: tuple[State, State] | None = None

    def on_plant(self, measured: State, controllers: list) -> list[tuple[Any, State]]:
        """The controller and the state on the plant's model at the same q, v."""
        return [(controllers[0], self._plant_state(measured))]

    def row(self, t: float, measured: State, target: Target, values: StepValues) -> dict:
        """The nominal row with the plant's momentum, CoM and μ (module doc)."""
        row = super().row(t, measured, target, values)
        plant = self._plant_state(measured)
        momentum = plant.momentum
        row.update(
            momentum_linear=momentum.linear,
            momentum_angular=momentum.angular,
            center_of_mass=plant.center_of_mass,
            plant_damping_margin=values.plant_margins[0],
        )
        return row

    def _plant_state(self, measured: State) -> State:
        """The plant model's state at the measured q, v, made once per step for μ and the row."""
        # Kept speed trick: one dynamics pass less a step, 9 % of sixdof_dispersed's run time.
        if self._last is None or self._last[0] is not measured:
            self._last = (measured, self.plant_robot.dynamics.state(measured.q, measured.v))
        return self._last[1]


class DispersedCoopSystem(CoopRobotsSystem):
    """Robots holding an object: the controllers' tree, the plant's tree (module doc).

    Args:
        system: The assembled cooperative tree (the controllers' model).
        shares: A_h of each robot, 6×6 diagonal.
        faults: Validated breakdowns.
        plant_system: The same tree of the dispersed robots (the plant's).
        plant_laws: Each robot's law on ``plant_system`` (its μ is the plant's).
    """

    def __init__(
        self,
        system: CooperativeSystem,
        shares: list[np.ndarray],
        faults: tuple[Fault, ...],
        plant_system: CooperativeSystem,
        plant_laws: list[Any],
    ) -> None:
        super().__init__(system, shares, faults)
        self.physical = plant_system
        self.plant_laws = plant_laws

    def on_plant(self, measured: CoopState, controllers: list) -> list[tuple[Any, Any]]:
        """Each robot's law on the plant's tree and its (model-free) measurement."""
        return list(zip(self.plant_laws, self.measurements(measured), strict=True))

    def row(self, t: float, measured: CoopState, target: Target, values: StepValues) -> dict:
        """The nominal row with the plant tree's momentum, CoM and μ (module doc)."""
        row = super().row(t, measured, target, values)
        plant = self.physical.state_from_qv(measured.q, measured.v).tree
        row.update(
            momentum_linear=plant.momentum.linear,
            momentum_angular=plant.momentum.angular,
            center_of_mass=plant.center_of_mass,
            plant_damping_margin=peak(values.plant_margins),
            robot_plant_damping_margin=values.plant_margins,
        )
        return row
