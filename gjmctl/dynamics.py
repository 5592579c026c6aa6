"""Dynamics quantities of a free-floating robot at one state (docs/theory.md#pinocchio-route).

A :class:`State` is one configuration ``q`` and velocity ``v`` of the Pinocchio
model (free-flyer base first, then the arm joints). It computes each quantity
at most once, from a single kinematics update:

* ``pin.crba`` in the WORLD convention gives the mass matrix ``M`` and, in the
  same pass, the joint placements and world Jacobians;
* one 6×6 solve gives the base/arm coupling ``X = M_bb⁻¹ M_bj``, from which the
  zero-momentum base twist, the GJM, the reduced inertia and the reduced bias
  all follow.

Everything but ``M``, the frame pose, the frame Jacobian and ``X`` is
computed on first use (``functools.cached_property``). That is the Python
reference. A :class:`~gjmctl.dynamics_pass.DynamicsPass` makes states with
every quantity already in place, from one call of the compiled
``gjmctl._native.PeriodDynamics`` (the same algorithms and products, in C++),
where the module is built: the simulation loop's per-period states, and those
of :class:`~gjmctl.Robot`, come from there.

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
from functools import cached_property
from typing import NamedTuple

import numpy as np
import pinocchio as pin

#: Rows of a LOCAL_WORLD_ALIGNED frame twist kept by a planar task: v_x, v_y, ω_z.
PLANAR_ROWS = (0, 1, 5)
#: Rows kept by a spatial task: all six.
SPATIAL_ROWS = (0, 1, 2, 3, 4, 5)

_IDENTITY = np.eye(3)
_IDENTITY.setflags(write=False)


class Momentum(NamedTuple):
    """Total momentum of the system about the inertial origin (eq. (2))."""

    linear: np.ndarray
    """P = Σ m_i ṙ_i, shape (3,) [kg·m/s]."""
    angular: np.ndarray
    """L = Σ (I_i ω_i + m_i r_i × ṙ_i) about the inertial origin, shape (3,) [kg·m²/s]."""


class SingularityMeasures(NamedTuple):
    """How close the GJM is to losing rank (§singularity-measures)."""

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

    Threads: a State writes into its robot's one ``pin.Data``, when it is made
    and whenever it computes a quantity on first use, so two threads must not
    use states of one :class:`~gjmctl.Robot` at the same time. Give each thread
    its own robot (:meth:`gjmctl.Robot.copy`). A State's cached values, once
    computed, are its own arrays.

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
        # One pass: mass matrix, joint placements and world joint Jacobians. The binding
        # returns a new array holding the full symmetric M (it fills in the lower triangle
        # that the C++ algorithm leaves out), and copies of the frame placement and Jacobian.
        self.mass_matrix = mass = pin.crba(model, data, q, pin.Convention.WORLD)
        """Joint-space mass matrix M(q), shape (nv, nv) [kg, kg·m, kg·m²]."""
        mass.setflags(write=False)
        placement = pin.updateFramePlacement(model, data, frame_id)
        self.frame_pose = FramePose(placement.rotation, placement.translation)
        """Pose (A_E, p_E) of the controlled frame in I."""
        self._frame_jacobian = pin.getFrameJacobian(model, data, frame_id, pin.LOCAL_WORLD_ALIGNED)
        # M_bb is a spatial inertia, symmetric positive definite (Robot checks the base).
        self.coupling = np.linalg.solve(mass[:6, :6], mass[:6, 6:])
        """X = M_bb⁻¹ M_bj = A_b⁻¹ A_m, shape (6, n): base twist per unit joint rate."""
        if v is not None:
            self.v = np.array(v, dtype=float)
            self.v.setflags(write=False)
        elif theta_dot is not None:
            self._rates = np.array(theta_dot, dtype=float)  # a copy: v is built later
        else:
            self._rates = np.zeros(model.nv - 6)

    @cached_property
    def v(self) -> np.ndarray:
        """Velocity ``[v_B; ω_B; θ̇]``, shape (nv,); built with zero momentum if not given.

        The zero-momentum base twist is ``v_B = −X θ̇`` (eq. (2)).
        """
        rates = self._rates
        velocity = np.concatenate((-self.coupling @ rates, rates))
        velocity.setflags(write=False)
        return velocity

    @property
    def theta(self) -> np.ndarray:
        """Joint angles θ, shape (n,) [rad]."""
        return self.q[7:]

    @property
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

    @cached_property
    def gjm(self) -> np.ndarray:
        """Generalized Jacobian Matrix J* = J_j − J_b M_bb⁻¹ M_bj (eq. (4)).

        Maps joint rates to the controlled-frame twist at zero momentum,
        ``ξ_E = J* θ̇``. Shape (6, n) for a spatial task, (3, n) for a planar one.
        """
        jac = self._frame_jacobian
        full = jac[:, 6:] - jac[:, :6] @ self.coupling
        return full if len(self._rows) == 6 else full[list(self._rows), :]

    @cached_property
    def reduced_inertia(self) -> np.ndarray:
        """Reduced inertia H* = M_jj − M_jb M_bb⁻¹ M_bj (eq. (3)), shape (n, n).

        The Schur complement of the base block: symmetric positive definite
        [kg·m²].
        """
        mass = self.mass_matrix
        reduced = mass[6:, 6:] - mass[6:, :6] @ self.coupling
        # Symmetric in exact arithmetic; rounding in X leaves ~1e-16 of asymmetry.
        return 0.5 * (reduced + reduced.T)

    @cached_property
    def nonlinear_effects(self) -> np.ndarray:
        """Full Coriolis/centrifugal vector c(q, v) (zero gravity), shape (nv,) [N, N·m]."""
        return pin.nonLinearEffects(self._model, self._data, self.q, self.v)

    @cached_property
    def reduced_bias(self) -> np.ndarray:
        """Reduced bias c* = C* θ̇ = c_j − M_jb M_bb⁻¹ c_b (eq. (3)), shape (n,) [N·m].

        With the base force-free, ``H* θ̈ + c* = τ`` holds exactly.
        """
        bias = self.nonlinear_effects
        return bias[6:] - self.coupling.T @ bias[:6]

    @cached_property
    def frame_twist(self) -> np.ndarray:
        """Controlled-frame twist [v_E; ω_E] (world axes at the frame), shape (6,) [m/s, rad/s]."""
        return self._frame_jacobian @ self.v

    @property
    def center_of_mass(self) -> np.ndarray:
        """System centre of mass in I, shape (3,) [m]."""
        return self._centroidal.center_of_mass

    @property
    def momentum(self) -> Momentum:
        """Total linear and angular momentum about the inertial origin (eq. (2))."""
        return self._centroidal.momentum

    @cached_property
    def _centroidal(self) -> _Centroidal:
        """CoM and momentum from one kinematics pass (``pin.computeCentroidalMomentum``).

        Pinocchio gives the momentum about the CoM c, which it computes on the
        way (``data.com[0]``, the value ``pin.centerOfMass`` returns). Acting
        with the placement (E, c) of the CoM moves it to the inertial origin:
        ``L_O = L_c + c × P``.
        """
        about_com = pin.computeCentroidalMomentum(self._model, self._data, self.q, self.v)
        center = self._data.com[0].copy()  # data.com is scratch
        about_origin = pin.SE3(_IDENTITY, center).act(about_com)
        return _Centroidal(center, Momentum(about_origin.linear, about_origin.angular))

    @cached_property
    def kinetic_energy(self) -> float:
        """Kinetic energy ½ vᵀ M v [J]."""
        return 0.5 * float(self.v @ self.mass_matrix @ self.v)

    @cached_property
    def singularity(self) -> SingularityMeasures:
        """Determinant, smallest singular value and manipulability of J* (§singularity-measures)."""
        gjm = self.gjm
        square = gjm.shape[0] == gjm.shape[1]
        determinant = np.linalg.det(gjm) if square else float("nan")
        return _measures(np.linalg.svd(gjm, compute_uv=False), determinant)


def _measures(singular_values: np.ndarray, determinant: float) -> SingularityMeasures:
    """The measures of §singularity-measures from J*'s singular values and determinant."""
    values = singular_values.tolist()
    return SingularityMeasures(
        determinant=float(determinant),
        smallest_singular_value=values[-1],
        manipulability=math.prod(values),
    )


def inverse_mass_matrix(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """M(q)⁻¹, whole and symmetric, shape (nv, nv).

    ``pin.computeMinverse`` fills the upper triangle only; the lower is its mirror.
    """
    inverse = pin.computeMinverse(model, data, q)
    return np.triu(inverse) + np.triu(inverse, 1).T


def uniform_inertia(shape: str, size: tuple[float, ...], mass: float) -> np.ndarray:
    """The principal moments of a uniform box or cylinder about its centre of mass [kg·m²].

    A box of edges (a, b, c) along its axes: m/12 (b² + c², a² + c², a² + b²); a cylinder of
    radius r and length l along its z axis: (m(3r² + l²)/12, the same, m r²/2).

    Args:
        shape: ``"box"`` or ``"cylinder"``.
        size: The box's edges, or the cylinder's (radius, length) [m].
        mass: m [kg].

    Returns:
        (Ixx, Iyy, Izz), shape (3,).
    """
    if shape == "box":
        a, b, c = size
        return np.array([b * b + c * c, a * a + c * c, a * a + b * b]) * (mass / 12.0)
    r, length = size
    side = mass * (3.0 * r * r + length * length) / 12.0
    return np.array([side, side, 0.5 * mass * r * r])
