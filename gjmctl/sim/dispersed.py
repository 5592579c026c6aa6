"""A single robot whose plant is dispersed: the controller keeps the nominal model (§dispersion).

The controllers measure with the nominal robot (or tree) and the plant
simulates the same robot on its dispersed model (:mod:`gjmctl.dispersion`).
A record row is then the nominal system's row with what only the plant's
model knows in place of the nominal estimates:

* ``momentum_linear``, ``momentum_angular``, ``center_of_mass`` and
  ``kinetic_energy`` are the plant's: the conserved ones (zero, still); the
  nominal inertias at the same q, v would show a momentum that is not zero;
* :data:`~gjmctl.record_schema.DISPERSION_CHANNELS`: μ of the same gains on the
  plant's model (``plant_damping_margin``).

The cooperative counterpart is :class:`gjmctl.coop.dispersed_system.DispersedCoopSystem`.
"""

from __future__ import annotations

from typing import Any

from gjmctl.control.base import Target
from gjmctl.dynamics import State
from gjmctl.robot import Robot
from gjmctl.sim.system import RobotSystem, StepValues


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
        """The nominal row with the plant's momentum, CoM, energy and μ (module doc)."""
        row = super().row(t, measured, target, values)
        plant = self._plant_state(measured)
        momentum = plant.momentum
        row.update(
            momentum_linear=momentum.linear,
            momentum_angular=momentum.angular,
            center_of_mass=plant.center_of_mass,
            kinetic_energy=plant.kinetic_energy,
            plant_damping_margin=values.plant_margins[0],
        )
        return row

    def _plant_state(self, measured: State) -> State:
        """The plant model's state at the measured q, v, made once per step for μ and the row."""
        # Kept speed trick: one dynamics pass less a step, 9 % of sixdof_dispersed's run time.
        if self._last is None or self._last[0] is not measured:
            self._last = (measured, self.plant_robot.dynamics.state(measured.q, measured.v))
        return self._last[1]
