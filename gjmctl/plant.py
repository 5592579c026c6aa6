"""Simulated plants: what the controller's commands act on.

Three plants, one interface (``advance``), all on the Pinocchio model of a
:class:`~gjmctl.Robot`:

* :class:`TorquePlant` — the plant of record. The full floating-base dynamics
  on all 6 + n degrees of freedom (Pinocchio's ABA, the base force-free),
  torques held over each control period (zero-order hold), integrated with
  the Lie-group RK4 of :mod:`gjmctl.integrator` (fourth order in the base pose
  and the joints), its steps error-controlled within each hold interval (or
  fixed, ``adaptive=False``) and their sums compensated.
* :class:`~gjmctl.servo_plant.VelocityServoPlant` (:mod:`gjmctl.servo_plant`) —
  joints with ideal velocity servos: θ̇ follows the commanded rate held over T1,
  the base responds through momentum conservation (q̇ = [−M_bb⁻¹M_bj θ̇; θ̇]);
  optionally a first-order servo of bandwidth ``1/time_constant``.
* :class:`DiscreteModelPlant` — the paper's analysis model (7): backward Euler
  on the reduced dynamics, with the torque of step k depending on θ̇(k). It is
  stable for any positive gains, unlike the held-torque plant (§damping-margin).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple, Protocol

import numpy as np
import pinocchio as pin

from gjmctl.dynamics import State
from gjmctl.exceptions import ModelError
from gjmctl.integrator import (
    DEFAULT_TOLERANCE,
    Compensation,
    StepControl,
    StepCount,
    equal_steps,
    integrate_interval,
    lie_rk4_step,
)
from gjmctl.native import compiled, model_arrays, warn_missing
from gjmctl.robot import Robot

#: The compiled RK4 loop (gjmctl._native), or ``None`` when it is not built.
HeldTorqueRK4 = None if compiled is None else compiled.HeldTorqueRK4


class Plant(Protocol):
    """What every plant offers the simulation loop.

    ``advance(state, command, duration)`` integrates from ``state`` over
    ``duration`` [s] with ``command`` held: joint torques [N·m] for torque
    plants, joint-rate commands [rad/s] for velocity-servo plants. A plant
    with ``implicit = True`` (the discrete model (7), whose torque at k
    depends on the rates at k) takes instead a function from the measured
    state to the torque, and reports the torque it used as ``last_torque``.
    """

    implicit: bool

    def advance(self, state: PlantState, command: Any, duration: float) -> PlantState:
        """The state after ``duration`` [s] with ``command`` held."""


class PlantState(NamedTuple):
    """Configuration and velocity of the whole system."""

    q: np.ndarray
    """Pinocchio configuration, shape (nq,)."""
    v: np.ndarray
    """Pinocchio velocity, shape (nv,) (base twist in the LOCAL frame)."""


def rk4_step(
    model: pin.Model, q: np.ndarray, v: np.ndarray, step: float, acceleration: Callable
) -> PlantState:
    """One RKMK4 step of q̇ = q·v, v̇ = a(q, v) (:func:`gjmctl.integrator.lie_rk4_step`).

    Fourth order in the base pose as in the joint angles; stage
    configurations are reached with ``pin.integrate`` from q, so the base
    quaternion stays unit-norm.
    """
    return PlantState(*lie_rk4_step(model, q, v, step, lambda q, v: (v, acceleration(q, v))))


class PythonHeldTorqueRK4:
    """The held-torque RK4 loop in Python: :func:`rk4_step` on ``pin.aba``.

    What the torque plants use when ``gjmctl._native`` is not built: the methods
    of its ``HeldTorqueRK4``, the same stages in the same order, the same ABA
    (WORLD convention), the joint torques held and the root force-free.

    Args:
        model: The Pinocchio model (first joint a free flyer).
    """

    def __init__(self, model: pin.Model) -> None:
        self.model, self._data = model, model.createData()
        self._force = np.zeros(model.nv)
        self._compensation = Compensation(model)

    def acceleration(self, q: np.ndarray, v: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """v̇ = ABA(q, v, [0; torque]) [m/s², rad/s²]."""
        self._force[6:] = torque
        return pin.aba(self.model, self._data, q, v, self._force, pin.Convention.WORLD)

    def advance(
        self, q: np.ndarray, v: np.ndarray, torque: np.ndarray, step: float, steps: int
    ) -> PlantState:
        """``steps`` RK4 steps of ``step`` [s] with ``torque`` [N·m] held."""
        field, state = self._field(torque), PlantState(q, v)
        for _ in range(steps):
            state = PlantState(*lie_rk4_step(self.model, *state, step, field))
        return state

    def interval(
        self,
        q: np.ndarray,
        v: np.ndarray,
        torque: np.ndarray,
        duration: float,
        max_step: float,
        tolerance: float,
        adaptive: bool,
        proposal: float,
    ) -> tuple[np.ndarray, np.ndarray, float, int, int, int]:
        """One hold interval of ``duration`` [s] with ``torque`` [N·m] held, by the step rule.

        Returns:
            q, v at the end, then the next proposal [s] and the steps accepted, rejected and
            given up (:class:`~gjmctl.integrator.StepCount`).
        """
        control = StepControl(max_step, tolerance, adaptive)
        return self._interval(q, v, torque, duration, control, proposal, None)

    def interval_ends(
        self, q: np.ndarray, v: np.ndarray, torque: np.ndarray, *rule: Any
    ) -> tuple[list[float], list[np.ndarray], list[np.ndarray], float, int, int, int]:
        """:meth:`interval` (its arguments after ``torque``), with each accepted step's end.

        Returns:
            The steps' end times from the interval's start [s], their q and v, then the
            count as :meth:`interval` gives it.
        """
        duration, *control, proposal = rule
        ends: list[tuple[float, np.ndarray, np.ndarray]] = []
        count = self._interval(q, v, torque, duration, StepControl(*control), proposal, ends)[2:]
        times, qs, vs = (list(column) for column in zip(*ends, strict=True))
        return times, qs, vs, *count

    def _interval(
        self,
        q: np.ndarray,
        v: np.ndarray,
        torque: np.ndarray,
        duration: float,
        control: StepControl,
        proposal: float,
        ends: list | None,
    ) -> tuple[np.ndarray, np.ndarray, float, int, int, int]:
        """:meth:`interval`; with ``ends``, each accepted step's (time, q, v) appended to it."""
        if control.adaptive:
            field, kept = self._field(torque), self._compensation
            q, v, count = integrate_interval(self.model, q, v, duration, field, control,
                                             proposal, ends, compensation=kept)  # fmt: skip
            return q, v, *count
        steps = equal_steps(duration, control.max_step)
        if ends is None:
            return *self.advance(q, v, torque, duration / steps, steps), proposal, steps, 0, 0
        for i in range(1, steps + 1):  # the same steps, one at a time
            q, v = self.advance(q, v, torque, duration / steps, 1)
            ends.append((i * (duration / steps), q, v))
        return q, v, proposal, steps, 0, 0

    def _field(self, torque: np.ndarray) -> Callable:
        """(q, v) -> (v, ABA(q, v, [0; torque])), the torque held."""
        self._force[6:] = torque
        model, data, force, world = self.model, self._data, self._force, pin.Convention.WORLD
        return lambda q, v: (v, pin.aba(model, data, q, v, force, world))


def held_torque_loop(model: pin.Model, name: str) -> HeldTorqueRK4 | PythonHeldTorqueRK4:
    """The held-torque RK4 loop of a free-flyer-rooted model: compiled if built, else Python.

    Both run the steps of :func:`rk4_step` with Pinocchio's ABA, the joint
    torques held and the root force-free; the compiled one (``gjmctl._native``)
    calls Pinocchio's own ``aba`` and ``integrate`` from C++, no NumPy between
    the stages. Without it, :class:`PythonHeldTorqueRK4` (one
    :class:`~gjmctl.native.CompiledModuleWarning` per process). The compiled loop's acceleration
    is checked here against ``pin.aba`` at a random state, so a Pinocchio
    built differently from the one gjmctl was compiled against is caught at
    once, not in the results.

    Args:
        model: The Pinocchio model (first joint a free flyer).
        name: What the model is, for the error message.

    Raises:
        ModelError: ``pin.aba`` gives non-finite accelerations on this model,
            or the compiled loop disagrees with it.
    """
    rng = np.random.default_rng(0)
    q = pin.integrate(model, pin.neutral(model), rng.uniform(-1.0, 1.0, model.nv))
    v, force = rng.uniform(-1.0, 1.0, (2, model.nv))
    force[:6] = 0.0
    theirs = pin.aba(model, model.createData(), q, v, force)
    if not np.isfinite(theirs).all():
        raise ModelError(
            f"pin.aba gives non-finite accelerations on {name} at a random state: "
            "check its masses and inertias (every body needs a positive mass and a "
            "positive-definite inertia)"
        )
    if HeldTorqueRK4 is None:
        warn_missing()
        return PythonHeldTorqueRK4(model)
    try:
        loop = HeldTorqueRK4(model_arrays(model))
    except ValueError as error:
        raise ModelError(f"the compiled plant cannot hold {name}: {error}") from error
    ours = loop.acceleration(q, v, force[6:])
    if not np.allclose(ours, theirs, rtol=1e-9, atol=1e-9 * np.abs(theirs).max()):
        raise ModelError(
            f"the compiled plant (built against Pinocchio {compiled.PINOCCHIO_VERSION}) disagrees "
            f"with pin.aba (Pinocchio {pin.__version__}) on {name} by "
            f"{np.abs(ours - theirs).max():.3g}; reinstall gjmctl against this Pinocchio "
            "(pip install --force-reinstall --no-deps gjmctl)"
        )
    return loop


class SteppedPlant:
    """What the plants share: the step rule over each hold interval, and its counts.

    The step proposal carries from one hold interval to the next (the held command
    changes, the motion does not); :meth:`begin`, which every run calls first,
    forgets it and the counts.

    Attributes:
        max_step: Largest RK4 step [s]; tolerance: bound on each coordinate's local error
            estimate per step; adaptive: error-controlled steps, else equal steps no longer
            than ``max_step`` (:class:`~gjmctl.integrator.StepControl`).
    """

    max_step: float
    tolerance: float
    adaptive: bool

    def begin(self) -> None:
        """Start a run: the first step is tried at ``max_step``, no step counted."""
        self.count = StepCount(self.max_step, 0, 0)
        """The proposal for the next interval and the steps accepted and rejected so far."""

    @property
    def control(self) -> StepControl:
        """The step rule (:class:`~gjmctl.integrator.StepControl`)."""
        return StepControl(self.max_step, self.tolerance, self.adaptive)

    def counted(self, proposal: float, *steps: int) -> None:
        """Keep an interval's proposal [s]; add its steps (accepted, rejected, given up)."""
        self.count = StepCount(
            proposal, *(a + b for a, b in zip(self.count[1:], steps, strict=True))
        )


class TorquePlant(SteppedPlant):
    """Floating-base dynamics under joint torques held over each period (zero-order hold).

    The RK4 steps are those of :func:`rk4_step` with Pinocchio's ABA, run by
    the loop of :func:`held_torque_loop` (compiled if built), chosen by the step
    rule of :mod:`gjmctl.integrator` (:class:`SteppedPlant`).

    Args:
        robot: The robot.
        max_step: Largest RK4 step [s].
        tolerance: Bound on each coordinate's local error estimate per step
            [m, rad, m/s, rad/s] (``adaptive``).
        adaptive: Error-controlled steps; ``False``: each hold interval split
            into equal steps no longer than ``max_step``.

    Raises:
        ModelError: ``pin.aba`` is not finite on this model, or the compiled
            loop disagrees with it.
    """

    implicit = False

    def __init__(
        self,
        robot: Robot,
        max_step: float = 0.01,
        tolerance: float = DEFAULT_TOLERANCE,
        adaptive: bool = True,
    ) -> None:
        self.robot = robot
        self.max_step, self.tolerance, self.adaptive = max_step, tolerance, adaptive
        self.loop = held_torque_loop(robot.model, f"robot {robot.name!r}")
        """The RK4 loop on ABA: the compiled ``HeldTorqueRK4``, or :class:`PythonHeldTorqueRK4`."""
        self.begin()

    def __reduce__(self) -> tuple[type, tuple[Robot, float, float, bool]]:
        """Pickled as its arguments: the compiled loop is rebuilt where it is unpickled."""
        return TorquePlant, (self.robot, self.max_step, self.tolerance, self.adaptive)

    def acceleration(self, q: np.ndarray, v: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """v̇ from ABA with zero base wrench and joint torques ``torque`` [m/s², rad/s²]."""
        return self.loop.acceleration(q, v, torque)

    def advance(self, state: PlantState, torque: np.ndarray, duration: float) -> PlantState:
        """Integrate over ``duration`` [s] with ``torque`` [N·m] held constant."""
        q, v, *count = self.loop.interval(
            state.q, state.v, torque, duration, *self.control, self.count.proposal
        )
        self.counted(*count)
        return PlantState(q, v)

    def advance_steps(
        self, state: PlantState, torque: np.ndarray, duration: float
    ) -> tuple[np.ndarray, list[PlantState]]:
        """:meth:`advance`, with every step's end: the same steps, the same last state.

        Returns:
            The times from the interval's start [s], 0 first, and the states there.
        """
        times, qs, vs, *count = self.loop.interval_ends(
            state.q, state.v, torque, duration, *self.control, self.count.proposal
        )
        self.counted(*count)
        ends = [PlantState(q, v) for q, v in zip(qs, vs, strict=True)]
        return np.array([0.0, *times]), [state, *ends]


class DiscreteModelPlant:
    """The paper's discrete analysis model (7), closed around the controller.

    One step from k−1 to k solves, for the unknown θ̇(k),

    ``H*(k−1) {θ̇(k) − θ̇(k−1)} = −T {c*(θ(k−1), θ̇(k)) − τ(k)}``, with
    ``q(k) = q(k−1) ⊕ T v(θ̇(k))`` (zero-momentum base twist) and
    ``τ(k) = controller(state(q(k), θ̇(k)))``,

    i.e. backward Euler: the damping of step k acts on θ̇(k), as Theorem 1
    assumes. The paper's error updates (9)(15) are the first-order expansion
    of the forward kinematics used here. The equation is solved by Newton's
    method with a forward-difference Jacobian (τ is affine in θ̇ at fixed q,
    so a few iterations reach rounding).

    Args:
        robot: The robot.
        tolerance: Newton stops when the residual is below this [N·m·s].
        max_iterations: Newton iteration limit.
    """

    def __init__(self, robot: Robot, tolerance: float = 1e-10, max_iterations: int = 20) -> None:
        self.robot = robot
        self.tolerance = tolerance
        self.max_iterations = max_iterations

    #: The loop passes this plant the law itself (τ(k) depends on θ̇(k)), not a torque.
    implicit = True

    def advance(
        self, state: PlantState, torque_of: Callable[[State], np.ndarray], period: float
    ) -> PlantState:
        """One step of (7); ``torque_of`` maps the measured state at k to τ(k) [N·m].

        Returns:
            The zero-momentum state at k; the torque τ(k) it was reached with is
            :attr:`last_torque` afterwards.
        """
        robot = self.robot
        states = robot.dynamics.state  # the plant's own states: unchecked, like the loop's
        start = states(state.q, state.v)
        inertia = start.reduced_inertia
        previous = state.v[6:]

        def residual(theta_dot: np.ndarray) -> tuple[np.ndarray, State, np.ndarray]:
            base_twist = -start.coupling @ theta_dot
            q = pin.integrate(
                robot.model, state.q, period * np.concatenate([base_twist, theta_dot])
            )
            new = states(q, theta_dot=theta_dot)
            torque = torque_of(new)
            bias = states(state.q, theta_dot=theta_dot).reduced_bias
            return inertia @ (theta_dot - previous) + period * (bias - torque), new, torque

        theta_dot = previous.copy()
        value, new, torque = residual(theta_dot)
        for _ in range(self.max_iterations):
            if np.abs(value).max() <= self.tolerance:
                break
            scale = 1e-7 * (1.0 + np.abs(theta_dot).max())
            jacobian = np.empty((robot.n, robot.n))
            for column in range(robot.n):
                probe = theta_dot.copy()
                probe[column] += scale
                jacobian[:, column] = (residual(probe)[0] - value) / scale
            theta_dot = theta_dot - np.linalg.solve(jacobian, value)
            value, new, torque = residual(theta_dot)
        self.last_torque = torque
        """τ(k) of the last :meth:`advance` [N·m]."""
        return PlantState(new.q, new.v)
