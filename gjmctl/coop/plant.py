"""The cooperative plant: the whole tree under held joint torques (zero-order hold).

The tree of :class:`~gjmctl.coop.CooperativeSystem` (object root, robots as
reversed branches, bases as free leaves) integrated like the single-robot
:class:`~gjmctl.plant.TorquePlant`: no external wrench (A3), joint torques
held over each control period, classical RK4 on the configuration manifold
(:func:`gjmctl.plant.rk4_step`), accelerations from Pinocchio's ABA.

Locked robots (:mod:`gjmctl.coop.faults`, mode ``"lock"``) are rigid: their
joint accelerations and rates are zero, and the rest of the tree moves by
``M_ff v̇_f = τ_f − c_f`` (f: every other coordinate, root included); their
joints carry whatever torque that takes.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pinocchio as pin

from gjmctl.coop.assembly import CooperativeSystem
from gjmctl.plant import PlantState, rk4_step


class CoopTorquePlant:
    """The cooperative tree under joint torques held over each period.

    Args:
        system: The cooperative system.
        max_step: Largest RK4 step [s]; each hold interval is split into equal
            steps no longer than this.
    """

    def __init__(self, system: CooperativeSystem, max_step: float = 0.01) -> None:
        self.system = system
        self.max_step = max_step
        self._data = system.model.createData()
        self._generalized = np.zeros(system.model.nv)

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
        model, data = self.system.model, self._data
        self._generalized[6:] = torque
        if locked.size == 0:
            return pin.aba(model, data, q, v, self._generalized).copy()
        free = np.setdiff1d(np.arange(model.nv), locked)
        mass = pin.crba(model, data, q)
        upper = np.triu(mass)
        mass = upper + np.triu(upper, 1).T
        bias = pin.nonLinearEffects(model, data, q, v)
        out = np.zeros(model.nv)
        out[free] = np.linalg.solve(mass[np.ix_(free, free)], self._generalized[free] - bias[free])
        return out

    def lock(self, state: PlantState, robots: Iterable[int]) -> PlantState:
        """Stop the joints of ``robots`` at once by an internal impulse.

        The generalized momentum of every other coordinate is kept,
        ``M_ff v_f⁺ = M_ff v_f + M_fl v_l``, ``v_l⁺ = 0``: the impulse acts on
        the locked joints only, so the total momentum (the root's rows) is
        unchanged.
        """
        locked = self.locked_indices(robots)
        if locked.size == 0:
            return state
        model = self.system.model
        free = np.setdiff1d(np.arange(model.nv), locked)
        mass = pin.crba(model, self._data, state.q)
        upper = np.triu(mass)
        mass = upper + np.triu(upper, 1).T
        v = np.array(state.v, dtype=float)
        v[free] += np.linalg.solve(mass[np.ix_(free, free)], mass[np.ix_(free, locked)] @ v[locked])
        v[locked] = 0.0
        return PlantState(np.array(state.q, dtype=float), v)

    def advance(
        self,
        state: PlantState,
        torque: np.ndarray,
        duration: float,
        locked: np.ndarray | None = None,
    ) -> PlantState:
        """Integrate over ``duration`` [s] with ``torque`` [N·m] (tree v order) held.

        Args:
            state: Tree q, v at the start.
            torque: Joint torques, shape (Σ n_h,), tree order (use
                :meth:`CooperativeSystem.stack`).
            duration: Hold interval [s].
            locked: Indices into v of locked joints (:meth:`locked_indices`);
                their rates must already be zero (:meth:`lock`).
        """
        locked = np.zeros(0, dtype=int) if locked is None else np.asarray(locked, dtype=int)
        steps = max(1, int(np.ceil(duration / self.max_step - 1e-9)))
        step = duration / steps
        q, v = state
        model = self.system.model
        for _ in range(steps):
            q, v = rk4_step(model, q, v, step, lambda q, v: self.acceleration(q, v, torque, locked))
        return PlantState(q, v)
