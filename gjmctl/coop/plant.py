"""The cooperative plants: the whole tree under held joint torques or under velocity servos.

The tree of :class:`~gjmctl.coop.CooperativeSystem` (object root, robots as
reversed branches, bases as free leaves) integrated like the single-robot
:class:`~gjmctl.plant.TorquePlant`: no external wrench (A3), joint torques
held over each control period, the Lie-group RK4 of :mod:`gjmctl.integrator`
(:func:`gjmctl.integrator.lie_rk4_step`; the object is the free-flyer root),
accelerations from Pinocchio's ABA; with no robot locked, the same compiled
loop as the single-robot plant (:func:`gjmctl.plant.held_torque_loop`).

Locked robots (:mod:`gjmctl.coop.faults`, mode ``"lock"``) are rigid: their
joint accelerations and rates are zero, and the rest of the tree moves by
``M_ff v̇_f = τ_f − c_f`` (f: every other coordinate, root included); their
joints carry whatever torque that takes.

:class:`CoopVelocityServoPlant` is the velocity-servo counterpart of
:class:`gjmctl.servo_plant.VelocityServoPlant` for the tree: every joint follows
its commanded rate (ideal servos) and the object — the root — and with it
the bases move so that the total momentum is what the external wrench on the
object has made it (zero without one).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
import pinocchio as pin

from gjmctl.coop.system import CooperativeSystem
from gjmctl.exceptions import StateError
from gjmctl.integrator import (
    DEFAULT_TOLERANCE,
    Compensation,
    StepControl,
    equal_steps,
    integrate_interval,
    lie_rk4_step,
)
from gjmctl.native import compiled, model_arrays, warn_missing
from gjmctl.plant import PlantState, SteppedPlant, held_torque_loop


class CoopTorquePlant(SteppedPlant):
    """The cooperative tree under joint torques held over each period.

    Its steps follow the step rule of :class:`~gjmctl.plant.SteppedPlant`.

    Args:
        system: The cooperative system.
        max_step: Largest RK4 step [s].
        tolerance: Bound on each coordinate's local error estimate per step
            [m, rad, m/s, rad/s] (``adaptive``).
        adaptive: Error-controlled steps; ``False``: each hold interval split
            into equal steps no longer than ``max_step``.

    Raises:
        ModelError: The compiled loop disagrees with ``pin.aba`` on the tree.
    """

    implicit = False

    def __init__(
        self,
        system: CooperativeSystem,
        max_step: float = 0.01,
        tolerance: float = DEFAULT_TOLERANCE,
        adaptive: bool = True,
    ) -> None:
        self.system = system
        self.max_step, self.tolerance, self.adaptive = max_step, tolerance, adaptive
        self._data = system.model.createData()
        self._generalized = np.zeros(system.model.nv)
        self.loop = held_torque_loop(system.model, "the cooperative tree")
        self._compensation = Compensation(system.model)  # the locked robots' Python steps
        self.locked = np.zeros(0, dtype=int)
        """Indices into v of the joints held rigid (:meth:`lock`)."""
        self.begin()

    def __reduce__(self) -> tuple[type, tuple[CooperativeSystem, float, float, bool]]:
        """Pickled as its arguments: the compiled loop is rebuilt where it is unpickled."""
        return CoopTorquePlant, (self.system, self.max_step, self.tolerance, self.adaptive)

    @property
    def object_wrench(self) -> np.ndarray:
        """The external wrench [F; τ] on the object: none under held torques (A3) [N, N·m]."""
        return np.zeros(6)

    def locked_indices(self, robots: Iterable[int]) -> np.ndarray:
        """Indices in the tree's ``v`` of the joints of ``robots``."""
        indices = [i for h in robots for i in self.system.branch(h).v_indices]
        return np.array(sorted(indices), dtype=int)

    def acceleration(
        self, q: np.ndarray, v: np.ndarray, torque: np.ndarray, locked: np.ndarray
    ) -> np.ndarray:
        """v̇ with zero root wrench and joint torques ``torque`` (tree v order) [m/s², rad/s²].

        Joints in ``locked`` (indices into v) are held: their v̇ is zero.
        """
        if locked.size == 0:  # what advance integrates then: the compiled loop's ABA
            return self.loop.acceleration(q, v, torque)
        model, data = self.system.model, self._data
        self._generalized[6:] = torque
        free = np.setdiff1d(np.arange(model.nv), locked)
        mass = pin.crba(model, data, q)
        bias = pin.nonLinearEffects(model, data, q, v)
        out = np.zeros(model.nv)
        out[free] = np.linalg.solve(mass[np.ix_(free, free)], self._generalized[free] - bias[free])
        return out

    def lock(self, state: PlantState, robots: Iterable[int]) -> PlantState:
        """Stop the joints of ``robots`` at once by an internal impulse.

        The generalized momentum of every other coordinate is kept,
        ``M_ff v_f⁺ = M_ff v_f + M_fl v_l``, ``v_l⁺ = 0``: the impulse acts on
        the locked joints only, so the total momentum (the root's rows) is
        unchanged. From then on :meth:`advance` keeps them rigid.
        """
        locked = self.locked_indices(robots)
        self.locked = np.union1d(self.locked, locked).astype(int)
        if locked.size == 0:
            return state
        model = self.system.model
        free = np.setdiff1d(np.arange(model.nv), locked)
        mass = pin.crba(model, self._data, state.q)
        v = np.array(state.v, dtype=float)
        v[free] += np.linalg.solve(mass[np.ix_(free, free)], mass[np.ix_(free, locked)] @ v[locked])
        v[locked] = 0.0
        return PlantState(np.array(state.q, dtype=float), v)

    def release(self) -> None:
        """Unlock every joint (the start of a run)."""
        self.locked = np.zeros(0, dtype=int)

    def advance(self, state: PlantState, torque: np.ndarray, duration: float) -> PlantState:
        """Integrate over ``duration`` [s] with ``torque`` [N·m] (tree v order) held.

        Joints locked by :meth:`lock` stay rigid (their rates are zero).

        Args:
            state: Tree q, v at the start.
            torque: Joint torques, shape (Σ n_h,), tree order (use
                :meth:`CooperativeSystem.stack`).
            duration: Hold interval [s].
        """
        locked, control = self.locked, self.control
        if locked.size == 0:
            q, v, *count = self.loop.interval(
                state.q, state.v, torque, duration, *control, self.count.proposal
            )
            self.counted(*count)
            return PlantState(q, v)
        q, v = state
        model = self.system.model

        def field(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return v, self.acceleration(q, v, torque, locked)

        if control.adaptive:
            q, v, count = integrate_interval(
                model, q, v, duration, field, control, self.count.proposal,
                compensation=self._compensation,
            )  # fmt: skip
            self.counted(*count)
            return PlantState(q, v)
        steps = equal_steps(duration, self.max_step)
        for _ in range(steps):
            q, v = lie_rk4_step(model, q, v, duration / steps, field)
        self.counted(self.count.proposal, steps, 0)
        return PlantState(q, v)


class PythonCoopServoRK4:
    """The cooperative velocity-servo RK4 loop in Python: :func:`~gjmctl.integrator.lie_rk4_step`.

    What :class:`CoopVelocityServoPlant` uses when ``gjmctl._native`` is not
    built, and the reference its compiled ``CoopServoRK4`` is tested against:
    the same methods, the same stages in the same order.

    Args:
        model: The cooperative tree (root joint a free flyer: the object).
    """

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self._data = model.createData()

    def _root_rows(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """M_rr (symmetric) and M_rj: the root rows of the tree's mass matrix."""
        mass = pin.crba(self.model, self._data, q)
        return mass[:6, :6], mass[:6, 6:]

    def momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """[P; L] at (q, v): world axes, L about the inertial origin [kg·m/s, kg·m²/s].

        ``[P; L] = T h_loc``: ``P = R h_lin``, ``L = r_0 × P + R h_ang``.
        """
        rr, rj = self._root_rows(q)
        local = rr @ v[:6] + rj @ v[6:]
        rotation = pin.Quaternion(q[3:7]).matrix()
        linear = rotation @ local[:3]
        return np.concatenate([linear, _cross(q[:3], linear) + rotation @ local[3:]])

    def velocity(self, q: np.ndarray, rates: np.ndarray, momentum: np.ndarray) -> np.ndarray:
        """Tree ``v`` with joint rates ``rates`` (tree order) and momentum ``[P; L]``.

        ``h_loc = T⁻¹ [P; L] = [Rᵀ P; Rᵀ (L − r_0 × P)]``, then
        ``ν_r = M_rr⁻¹ (h_loc − M_rj θ̇)``.
        """
        rr, rj = self._root_rows(q)
        rotation_t = pin.Quaternion(q[3:7]).matrix().T
        linear = momentum[:3]
        local = np.concatenate(
            [rotation_t @ linear, rotation_t @ (momentum[3:] - _cross(q[:3], linear))]
        )
        return np.concatenate([np.linalg.solve(rr, local - rj @ rates), rates])

    def advance(
        self,
        q: np.ndarray,
        v: np.ndarray,
        rates: np.ndarray,
        wrench: np.ndarray,
        step: float,
        steps: int,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``steps`` RKMK4 steps of ``step`` [s] from (q, v) under the held ``rates``.

        The momentum [P; L] starts at (q, v)'s and changes at
        ``[F; τ + r_0 × F]`` for the object wrench ``wrench`` = [F; τ] (world
        axes, about the object CoM); returns (q, v) at the end.
        """
        q = np.asarray(q, dtype=float)
        momentum = self.momentum(q, np.asarray(v, dtype=float))
        field = self._field(rates, wrench)
        for _ in range(steps):
            q, momentum = lie_rk4_step(self.model, q, momentum, step, field)
        return q, self.velocity(q, rates, momentum)

    def interval(
        self,
        q: np.ndarray,
        v: np.ndarray,
        rates: np.ndarray,
        wrench: np.ndarray,
        duration: float,
        max_step: float,
        tolerance: float,
        adaptive: bool,
        proposal: float,
    ) -> tuple[np.ndarray, np.ndarray, float, int, int, int]:
        """One hold interval of ``duration`` [s] under the held ``rates``, by the step rule.

        Fixed: :meth:`advance`'s equal steps no longer than ``max_step`` [s]. Adaptive:
        :func:`~gjmctl.integrator.integrate_interval` on q and [P; L].

        Returns:
            q, v at the end, the next proposal [s], the steps accepted and rejected and the
            intervals given up (:class:`~gjmctl.integrator.StepCount`).
        """
        if not adaptive:
            steps = equal_steps(duration, max_step)
            q, v = self.advance(q, v, rates, wrench, duration / steps, steps)
            return q, v, proposal, steps, 0, 0
        q = np.asarray(q, dtype=float)
        momentum = self.momentum(q, np.asarray(v, dtype=float))
        control = StepControl(max_step, tolerance, adaptive)
        q, momentum, count = integrate_interval(
            self.model, q, momentum, duration, self._field(rates, wrench), control, proposal
        )
        return q, self.velocity(q, rates, momentum), *count

    def _field(self, rates: np.ndarray, wrench: np.ndarray) -> Any:
        """(q, [P; L]) -> (ν, d[P; L]/dt) under the held ``rates`` and object ``wrench``."""
        wrench_free = not np.any(wrench)
        no_change = np.zeros(6)
        force, torque = wrench[:3], wrench[3:]

        def field(q: np.ndarray, momentum: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            """(q̇'s velocity, the momentum's rate): constant momentum without a wrench."""
            rate = (
                no_change if wrench_free else np.concatenate([force, torque + _cross(q[:3], force)])
            )
            return self.velocity(q, rates, momentum), rate

        return field


def coop_servo_loop(model: pin.Model) -> Any:
    """The cooperative velocity-servo RK4 loop: ``CoopServoRK4`` where built, else Python."""
    if compiled is None:
        warn_missing()
        return PythonCoopServoRK4(model)
    return compiled.CoopServoRK4(model_arrays(model))


class CoopVelocityServoPlant(SteppedPlant):
    """The cooperative tree with ideal joint velocity servos (§velocity-servo-plant).

    Every robot's joints follow the rates commanded for the interval (held
    over it); the root (object) twist follows from the momentum balance of
    the whole tree. With ``h_loc`` the total spatial momentum expressed in
    the object frame at its CoM (the root rows of ``M v``, Pinocchio's
    coordinates) and ``[P; L] = T h_loc`` the paper's momentum (world axes,
    L about the inertial origin; ``T`` of :mod:`gjmctl.coop.distributed`),

        M_rr ν_r = h_loc − M_rj θ̇,     h_loc = T⁻¹ [P; L],
        d/dt [P; L] = [F; τ + r_0 × F],

    where ``[F; τ]`` is the external wrench on the object (world axes, about
    its CoM, constant; default none, so ``[P; L]`` keeps its initial value —
    zero for a run that starts at rest, and then ``ν_r = −M_rr⁻¹ M_rj θ̇`` as
    :class:`~gjmctl.servo_plant.VelocityServoPlant` does for one robot). The
    configuration and ``[P; L]`` are integrated together by the Lie-group
    RK4 of :func:`gjmctl.integrator.lie_rk4_step` with the rates held,
    compiled where ``gjmctl._native`` is built (:func:`coop_servo_loop`).

    Its steps follow the step rule of :class:`~gjmctl.plant.SteppedPlant`; the error
    estimate covers q's algebra coordinates [m, rad] and [P; L] [kg·m/s, kg·m²/s].

    Args:
        system: The cooperative system.
        max_step: Largest RK4 step [s].
        object_wrench: External wrench ``[F; τ]`` on the object, world axes,
            about its CoM, shape (6,) [N, N·m]; ``None`` for none (A3).
        tolerance: Bound on each coordinate's local error estimate per step (``adaptive``).
        adaptive: Error-controlled steps; ``False``: each hold interval split into
            equal steps no longer than ``max_step``.
    """

    implicit = False

    def __init__(
        self,
        system: CooperativeSystem,
        max_step: float = 0.001,
        object_wrench: np.ndarray | None = None,
        tolerance: float = DEFAULT_TOLERANCE,
        adaptive: bool = True,
    ) -> None:
        self.system = system
        self.max_step, self.tolerance, self.adaptive = max_step, tolerance, adaptive
        wrench = np.zeros(6) if object_wrench is None else np.asarray(object_wrench, dtype=float)
        if wrench.shape != (6,) or not np.all(np.isfinite(wrench)):
            raise StateError(
                f"object_wrench must be 6 finite numbers [F; τ] (N, N·m), got {object_wrench!r}"
            )
        self.object_wrench = wrench
        """[F; τ] on the object, world axes, about its CoM [N, N·m]."""
        self.loop = coop_servo_loop(system.model)
        self.begin()

    def __reduce__(self) -> tuple[type, tuple[Any, ...]]:
        """Pickled as its arguments: the compiled loop is rebuilt where it is unpickled."""
        wrench = self.object_wrench
        arguments = (self.system, self.max_step, wrench, self.tolerance, self.adaptive)
        return CoopVelocityServoPlant, arguments

    def momentum(self, state: PlantState) -> np.ndarray:
        """[P; L] of a tree state: world axes, L about the inertial origin [kg·m/s, kg·m²/s]."""
        return np.asarray(self.loop.momentum(state.q, state.v))

    def velocity(self, q: np.ndarray, rates: np.ndarray, momentum: np.ndarray) -> np.ndarray:
        """Tree ``v`` with joint rates ``rates`` (tree order) and momentum ``[P; L]``."""
        return np.asarray(self.loop.velocity(q, rates, momentum))

    def advance(self, state: PlantState, rates: np.ndarray, duration: float) -> PlantState:
        """Integrate over ``duration`` [s] with the joint rates ``rates`` [rad/s] held.

        Args:
            state: Tree q, v at the start (its momentum is the starting [P; L]).
            rates: Commanded joint rates, tree order (use
                :meth:`CooperativeSystem.stack`), shape (Σ n_h,).
            duration: Hold interval [s].
        """
        q, v, *count = self.loop.interval(
            state.q,
            state.v,
            np.asarray(rates, dtype=float),
            self.object_wrench,
            duration,
            *self.control,
            self.count.proposal,
        )
        self.counted(*count)
        return PlantState(q, v)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product a × b of 3-vectors (cheaper than ``np.cross`` for one pair)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )
