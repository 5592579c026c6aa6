"""The velocity-servo plant: joints that follow commanded rates, a base that keeps the momentum.

:class:`VelocityServoPlant` — one of the plants of :mod:`gjmctl.plant`, with its
interface (``advance``) and step rule (:class:`~gjmctl.plant.SteppedPlant`): θ̇
follows the commanded rate held over T1 (ideal servos, or first order with a time
constant), the base responds through momentum conservation, q̇ = q·[−M_bb⁻¹M_bj θ̇; θ̇]
(§velocity-servo-plant), integrated by the Lie-group RK4 of :mod:`gjmctl.integrator`,
compiled where ``gjmctl._native`` is built (``ServoRK4``), else in Python
(:class:`PythonServoRK4`, the reference the compiled loop is tested against).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from gjmctl.integrator import (
    DEFAULT_TOLERANCE,
    StepControl,
    equal_steps,
    integrate_interval,
    lie_rk4_step,
)
from gjmctl.native import compiled, model_arrays, warn_missing
from gjmctl.plant import PlantState, SteppedPlant
from gjmctl.robot import Robot


class PythonServoRK4:
    """The velocity-servo RK4 loop in Python: :func:`~gjmctl.integrator.lie_rk4_step`.

    What :class:`VelocityServoPlant` uses when ``gjmctl._native`` is not built:
    the methods of its ``ServoRK4``, the same stages in the same order.

    Args:
        model: The Pinocchio model (first joint a free flyer).
    """

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self._data = model.createData()

    def velocity(self, q: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
        """The zero-momentum velocity [−M_bb⁻¹ M_bj θ̇; θ̇] at ``q`` (eq. (2))."""
        mass = pin.crba(self.model, self._data, q, pin.Convention.WORLD)
        return np.concatenate((-np.linalg.solve(mass[:6, :6], mass[:6, 6:] @ theta_dot), theta_dot))

    def advance(
        self,
        q: np.ndarray,
        theta_dot: np.ndarray,
        command: np.ndarray,
        time_constant: float,
        step: float,
        steps: int,
    ) -> PlantState:
        """``steps`` RKMK4 steps of ``step`` [s] under the held rate ``command`` [rad/s].

        θ̇(t) = c + (θ̇(0) − c) e^(−t/τ) for τ = ``time_constant`` > 0, c for
        τ = 0, evaluated at each stage's time; returns q and v at the end.
        """
        command = np.asarray(command, dtype=float)
        elapsed, clock = np.zeros(1), np.ones(1)  # time since the step began, and its rate

        def servo(start: np.ndarray, time: float) -> np.ndarray:
            if time_constant == 0.0:
                return command
            return command + (start - command) * math.exp(-time / time_constant)

        for _ in range(steps):

            def field(q: np.ndarray, time: np.ndarray, start=theta_dot) -> tuple:
                """q̇ = q·v(q, θ̇(t)), with the servo's θ̇ at the stage's time."""
                return self.velocity(q, servo(start, float(time[0]))), clock

            q, _ = lie_rk4_step(self.model, q, elapsed, step, field)
            theta_dot = servo(theta_dot, step)
        return PlantState(q, self.velocity(q, theta_dot))

    def interval(
        self,
        q: np.ndarray,
        theta_dot: np.ndarray,
        command: np.ndarray,
        time_constant: float,
        duration: float,
        max_step: float,
        tolerance: float,
        adaptive: bool,
        proposal: float,
    ) -> tuple[np.ndarray, np.ndarray, float, int, int, int]:
        """One hold interval of ``duration`` [s] under the held ``command``, by the step rule.

        Fixed: :meth:`advance`'s equal steps no longer than ``max_step`` [s]. Adaptive:
        :func:`~gjmctl.integrator.integrate_interval` on q and the clock t from the
        interval's start, θ̇(t) = c + (θ̇(0) − c) e^(−t/τ) (c for τ = 0).

        Returns:
            q, v at the end, the next proposal [s], the steps accepted and rejected and the
            intervals given up (:class:`~gjmctl.integrator.StepCount`).
        """
        if not adaptive:
            steps = equal_steps(duration, max_step)
            q, v = self.advance(q, theta_dot, command, time_constant, duration / steps, steps)
            return q, v, proposal, steps, 0, 0
        command = np.asarray(command, dtype=float)
        start, clock = np.asarray(theta_dot, dtype=float), np.ones(1)

        def rates(time: float) -> np.ndarray:
            if time_constant == 0.0:
                return command
            return command + (start - command) * math.exp(-time / time_constant)

        def field(q: np.ndarray, time: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            """q̇ = q·v(q, θ̇(t)), ṫ = 1."""
            return self.velocity(q, rates(float(time[0]))), clock

        control = StepControl(max_step, tolerance, adaptive)
        q, time, count = integrate_interval(
            self.model, q, np.zeros(1), duration, field, control, proposal
        )
        return q, self.velocity(q, rates(float(time[0]))), *count


def servo_loop(model: pin.Model) -> Any:
    """The velocity-servo RK4 loop of a model: compiled (``ServoRK4``) if built, else Python."""
    if compiled is None:
        warn_missing()
        return PythonServoRK4(model)
    return compiled.ServoRK4(model_arrays(model))


class VelocityServoPlant(SteppedPlant):
    """Joints following commanded rates; the base moves so that momentum stays zero.

    The joint rates follow the command held over each interval (ideal servos,
    or first order with a time constant); q follows q̇ = q·[−X θ̇; θ̇] by the
    Lie-group RK4 (:mod:`gjmctl.integrator`), its steps chosen by the step rule
    (:class:`SteppedPlant`), compiled where ``gjmctl._native`` is built
    (:func:`servo_loop`).

    Args:
        robot: The robot.
        time_constant: Servo time constant [s]; 0 means an ideal servo
            (θ̇ = command at once).
        max_step: Largest RK4 step [s] of the base/joint kinematics.
        tolerance: Bound on each coordinate's local error estimate per step [m, rad]
            (``adaptive``).
        adaptive: Error-controlled steps; ``False``: each hold interval split into
            equal steps no longer than ``max_step``.
    """

    implicit = False

    def __init__(
        self,
        robot: Robot,
        time_constant: float = 0.0,
        max_step: float = 0.001,
        tolerance: float = DEFAULT_TOLERANCE,
        adaptive: bool = True,
    ) -> None:
        self.robot = robot
        self.time_constant = time_constant
        self.max_step, self.tolerance, self.adaptive = max_step, tolerance, adaptive
        self.loop = servo_loop(robot.model)
        self.begin()

    def __reduce__(self) -> tuple[type, tuple[Robot, float, float, float, bool]]:
        """Pickled as its arguments: the compiled loop is rebuilt where it is unpickled."""
        arguments = (self.robot, self.time_constant, self.max_step, self.tolerance, self.adaptive)
        return type(self), arguments

    def advance(self, state: PlantState, rate: np.ndarray, duration: float) -> PlantState:
        """Integrate over ``duration`` [s] with the rate command ``rate`` [rad/s] held."""
        q, v, *count = self.loop.interval(
            state.q,
            state.v[6:],
            rate,
            self.time_constant,
            duration,
            *self.control,
            self.count.proposal,
        )
        self.counted(*count)
        return PlantState(q, v)
