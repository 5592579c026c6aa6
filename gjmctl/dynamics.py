"""Dynamics quantities of a free-floating robot at one state (method.md §2).

A :class:`State` is one configuration ``q`` and velocity ``v`` of the Pinocchio
model (free-flyer base first, then the arm joints). It computes each quantity
at most once, from a single kinematics update:

* ``pin.crba`` in the WORLD convention gives the mass matrix ``M`` and, in the
  same pass, the joint placements and world Jacobians;
* one 6×6 solve gives the base/arm coupling ``X = M_bb⁻¹ M_bj``, from which the
  zero-momentum base twist, the GJM, the reduced inertia and the reduced bias
  all follow.

Speed (docs/performance.md): everything but ``M``, the frame placement, the
frame Jacobian and ``X`` is computed on first use and cached by a lock-free
descriptor (:class:`_cached`; ``functools.cached_property`` takes a lock on
Python 3.11). ``M_bb`` is a spatial inertia (symmetric positive definite: the
base has positive mass and inertia, ``Robot`` checks it), so ``X`` comes from
Eigen's Cholesky factorization through eigenpy, which Pinocchio's Python
bindings are built on: the same exact solve as ``np.linalg.solve`` without its
~10 µs of Python-side checks.

Conventions: ``q = [p_B, quat_B (x, y, z, w), θ]``; ``v = [v_B, ω_B, θ̇]`` with
the base twist in the base's LOCAL frame (Pinocchio's free flyer). Controlled
frame twists are ``[v_E; ω_E]`` with world axes at the frame origin
(``LOCAL_WORLD_ALIGNED``), the paper's convention.

Why ``M_bb⁻¹ M_bj`` and not the centroidal map: the first six rows of ``M v``
are the system's spatial momentum seen from the base frame, a fixed invertible
transform of the centroidal momentum ``A_g v``. Hence both vanish together and
``A_b⁻¹ A_m = M_bb⁻¹ M_bj`` (tested in ``tests/test_dynamics.py``).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from typing import Any, Generic, NamedTuple, TypeVar

import eigenpy
import numpy as np
import pinocchio as pin

#: Rows of a LOCAL_WORLD_ALIGNED frame twist kept by a planar task: v_x, v_y, ω_z.
PLANAR_ROWS = (0, 1, 5)
#: Rows kept by a spatial task: all six.
SPATIAL_ROWS = (0, 1, 2, 3, 4, 5)

# Looked up once: each attribute access on a Pinocchio enum costs a Python call.
_WORLD = pin.Convention.WORLD
_LOCAL_WORLD_ALIGNED = pin.LOCAL_WORLD_ALIGNED


_T = TypeVar("_T")


class _Solvers(threading.local):
    """Eigen factorizations (through eigenpy) that every :class:`State` reuses as scratch.

    Refactorizing one object costs less than making a new one (~2 µs each);
    one set per thread keeps a factorize-then-read pair from being interleaved
    with another State's.
    """

    def __init__(self) -> None:
        self.base = eigenpy.LLT(6)
        """Cholesky factorization of M_bb."""
        self.svd = eigenpy.BDCSVD(6, 6, 0)
        """Singular values only of J* (Eigen resizes it to J*'s shape)."""
        self.lu = eigenpy.PartialPivLU(6)
        """Partial-pivoting LU of a square J*."""


_SOLVERS = _Solvers()


class _cached(Generic[_T]):  # noqa: N801 (used like the decorator it replaces)
    """A ``functools.cached_property`` without the lock (which Python 3.11 takes on every miss).

    A non-data descriptor: the first access calls the method and stores the
    result in the instance ``__dict__`` under the same name, so every later
    access is a plain attribute lookup. Assigning the attribute (as
    :class:`State` does for a given ``v``) pre-empts the method.
    """

    def __init__(self, method: Callable[[Any], _T]) -> None:
        self._method = method
        self._name = method.__name__
        self.__doc__ = method.__doc__

    def __set_name__(self, owner: type, name: str) -> None:
        self._name = name

    def __get__(self, instance: object, owner: type | None = None) -> Any:
        if instance is None:
            return self
        value = instance.__dict__[self._name] = self._method(instance)
        return value


class Momentum(NamedTuple):
    """Total momentum of the system about the inertial origin (method.md eq. (2))."""

    linear: np.ndarray
    """P = Σ m_i ṙ_i, shape (3,) [kg·m/s]."""
    angular: np.ndarray
    """L = Σ (I_i ω_i + m_i r_i × ṙ_i) about the inertial origin, shape (3,) [kg·m²/s]."""


class SingularityMeasures(NamedTuple):
    """How close the GJM is to losing rank (method.md §9)."""

    determinant: float
    """det J* for a square GJM, NaN otherwise [task units]."""
    smallest_singular_value: float
    """σ_min(J*) [task units]."""
    manipulability: float
    """Yoshikawa's √det(J* J*ᵀ) (the product of the singular values; √det(J*ᵀJ*) when
    J* has more rows than columns) [task units]."""


class _Centroidal(NamedTuple):
    """What one centroidal-momentum pass gives: the CoM and the momentum about the origin."""

    center_of_mass: np.ndarray
    momentum: Momentum


class FramePose(NamedTuple):
    """Placement of the controlled frame in the inertial frame."""

    rotation: np.ndarray
    """A_E = [n_E s_E a_E], shape (3, 3): columns are the frame's unit axes in I."""
    position: np.ndarray
    """p_E, shape (3,) [m]."""


class State:
    """One state of a free-floating robot, with its dynamics quantities.

    Build it with :meth:`gjmctl.Robot.state` (zero momentum by construction) or
    :meth:`gjmctl.Robot.state_from_qv` (any ``q, v``). The arrays it returns
    are computed on first use and cached; do not modify them.

    Args:
        model: Pinocchio model with a free-flyer root joint.
        data: Pinocchio data of ``model``; this state uses it as scratch space.
        frame_id: Index of the controlled frame in ``model.frames``.
        rows: Rows of the frame twist that make up the task space.
        q: Configuration, shape (nq,).
        v: Velocity, shape (nv,); ``None`` means "zero momentum", computed
            from ``theta_dot``.
        theta_dot: Joint rates [rad/s], used when ``v`` is ``None``.
    """

    def __init__(
        self,
        model: pin.Model,
        data: pin.Data,
        frame_id: int,
        rows: tuple[int, ...],
        q: np.ndarray,
        v: np.ndarray | None = None,
        theta_dot: np.ndarray | None = None,
    ) -> None:
        self._model = model
        self._data = data
        self._rows = rows
        self.q = q = np.array(q, dtype=float)
        q.setflags(write=False)
        # One pass: mass matrix, joint placements and world joint Jacobians.
        # (The binding returns M with its lower triangle filled in.)
        self.mass_matrix = mass = pin.crba(model, data, q, _WORLD).copy()
        """Joint-space mass matrix M(q), shape (nv, nv) [kg, kg·m, kg·m²]."""
        mass.setflags(write=False)
        # The binding returns a copy of data.oMf[frame_id], not a reference into data.
        self._placement = pin.updateFramePlacement(model, data, frame_id)
        self._frame_jacobian = pin.getFrameJacobian(model, data, frame_id, _LOCAL_WORLD_ALIGNED)
        # M_bb is symmetric positive definite. (eigenpy returns a (6, 1) solution as shape (6,).)
        coupling = _SOLVERS.base.compute(mass[:6, :6]).solve(mass[:6, 6:])
        self.coupling = coupling if coupling.ndim == 2 else coupling.reshape(6, 1)
        """X = M_bb⁻¹ M_bj = A_b⁻¹ A_m, shape (6, n): base twist per unit joint rate."""
        if v is not None:
            self.v = np.array(v, dtype=float)
            self.v.setflags(write=False)
        elif theta_dot is not None:
            self._rates = np.array(theta_dot, dtype=float)  # a copy: v is built later
        else:
            self._rates = np.zeros(model.nv - 6)

    @_cached
    def v(self) -> np.ndarray:
        """Velocity ``[v_B; ω_B; θ̇]``, shape (nv,); built with zero momentum if not given.

        The zero-momentum base twist is ``v_B = −X θ̇`` (method.md eq. (2)).
        """
        rates = self._rates
        velocity = np.concatenate((self.coupling @ -rates, rates))
        velocity.setflags(write=False)
        return velocity

    @_cached
    def frame_pose(self) -> FramePose:
        """Pose (A_E, p_E) of the controlled frame in I."""
        return FramePose(self._placement.rotation, self._placement.translation)

    @property
    def theta(self) -> np.ndarray:
        """Joint angles θ, shape (n,) [rad]."""
        return self.q[7:]

    @_cached
    def theta_dot(self) -> np.ndarray:
        """Joint rates θ̇, shape (n,) [rad/s]."""
        return self.v[6:]

    @property
    def base_twist(self) -> np.ndarray:
        """Base twist [v_B; ω_B] in the base's LOCAL frame, shape (6,) [m/s, rad/s]."""
        return self.v[:6]

    @property
    def base_pose(self) -> pin.SE3:
        """Placement of the base frame in I."""
        return pin.XYZQUATToSE3(self.q[:7])

    @_cached
    def gjm(self) -> np.ndarray:
        """Generalized Jacobian Matrix J* = J_j − J_b M_bb⁻¹ M_bj (method.md eq. (4)).

        Maps joint rates to the controlled-frame twist at zero momentum,
        ``ξ_E = J* θ̇``. Shape (6, n) for a spatial task, (3, n) for a planar one.
        """
        jac = self._frame_jacobian
        full = jac[:, 6:] - jac[:, :6].dot(self.coupling)
        return full if len(self._rows) == 6 else full[list(self._rows), :]

    @_cached
    def reduced_inertia(self) -> np.ndarray:
        """Reduced inertia H* = M_jj − M_jb M_bb⁻¹ M_bj (method.md eq. (3)), shape (n, n).

        The Schur complement of the base block: symmetric positive definite
        [kg·m²].
        """
        mass = self.mass_matrix
        reduced = mass[6:, 6:] - mass[6:, :6].dot(self.coupling)
        return 0.5 * (reduced + reduced.T)

    @_cached
    def nonlinear_effects(self) -> np.ndarray:
        """Full Coriolis/centrifugal vector c(q, v) (zero gravity), shape (nv,) [N, N·m]."""
        return pin.nonLinearEffects(self._model, self._data, self.q, self.v).copy()

    @_cached
    def reduced_bias(self) -> np.ndarray:
        """Reduced bias c* = C* θ̇ = c_j − M_jb M_bb⁻¹ c_b (method.md eq. (3)), shape (n,) [N·m].

        With the base force-free, ``H* θ̈ + c* = τ`` holds exactly.
        """
        bias = self.nonlinear_effects
        return bias[6:] - self.coupling.T @ bias[:6]

    @_cached
    def frame_twist(self) -> np.ndarray:
        """Controlled-frame twist [v_E; ω_E] (world axes at the frame), shape (6,) [m/s, rad/s]."""
        return self._frame_jacobian.dot(self.v)

    @_cached
    def center_of_mass(self) -> np.ndarray:
        """System centre of mass in I, shape (3,) [m]."""
        return self._centroidal.center_of_mass

    @_cached
    def momentum(self) -> Momentum:
        """Total linear and angular momentum about the inertial origin (method.md eq. (2))."""
        return self._centroidal.momentum

    @_cached
    def _centroidal(self) -> _Centroidal:
        """CoM and momentum from one kinematics pass (``pin.computeCentroidalMomentum``).

        Pinocchio gives the momentum about the CoM, which it computes on the
        way (``data.com[0]``, the value ``pin.centerOfMass`` returns); the
        moment c × P moves it to the inertial origin.
        """
        centroidal = pin.computeCentroidalMomentum(self._model, self._data, self.q, self.v)
        # As Python floats at once: both arrays are views, of the returned Force and of data.
        px, py, pz, lx, ly, lz = centroidal.vector.tolist()
        x, y, z = self._data.com[0].tolist()
        angular = [lx + (y * pz - z * py), ly + (z * px - x * pz), lz + (x * py - y * px)]
        return _Centroidal(np.array([x, y, z]), Momentum(np.array([px, py, pz]), np.array(angular)))

    @_cached
    def kinetic_energy(self) -> float:
        """Kinetic energy ½ vᵀ M v [J]."""
        return 0.5 * float(self.v @ self.mass_matrix @ self.v)

    @_cached
    def singularity(self) -> SingularityMeasures:
        """Determinant, smallest singular value and manipulability of J* (method.md §9).

        The singular values come from Eigen's SVD and the determinant from its
        partial-pivoting LU (through eigenpy): the same factorizations as
        ``np.linalg.svd`` and ``np.linalg.det``, without their Python-side
        checks (agreement to rounding, ~1e-15 relative).
        """
        gjm = self.gjm
        singular_values = _SOLVERS.svd.compute(gjm).singularValues().tolist()
        square = gjm.shape[0] == gjm.shape[1]
        return SingularityMeasures(
            determinant=_SOLVERS.lu.compute(gjm).determinant() if square else float("nan"),
            smallest_singular_value=singular_values[-1],
            manipulability=math.prod(singular_values),
        )
