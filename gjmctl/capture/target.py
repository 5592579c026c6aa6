"""A free-floating rigid target: a box or a cylinder tumbling torque-free.

The target of a capture (docs/theory.md#free-target) is one rigid body in free flight. Its
Pinocchio model is a free-flyer joint with the body frame at the centre of mass, so its
velocity ``v = [v_c; ω]`` is the centre of mass's velocity and the angular velocity, both in
the body frame. Nothing acts on it: the linear momentum ``m R v_c`` and the angular momentum
about the centre of mass ``R I ω`` are constant in the inertial frame, and the body rotates
by Euler's equations ``I ω̇ = −ω × I ω``. :meth:`FreeTarget.fly` integrates that with the
plants' error-controlled Lie-group RK4 (the same loop as the held-torque plant, with no
joint to hold a torque on); :func:`axisymmetric_attitude` is the closed form it is checked
against.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

import coal
import numpy as np
import pinocchio as pin

from gjmctl.dynamics import uniform_inertia
from gjmctl.exceptions import ModelError, StateError
from gjmctl.integrator import DEFAULT_TOLERANCE
from gjmctl.plant import HeldTorqueRK4, PlantState, PythonHeldTorqueRK4, held_torque_loop
from gjmctl.pose import Pose

#: The shapes a target can have, and the numbers that size each [m].
SHAPES = {"box": ("x", "y", "z"), "cylinder": ("radius", "length")}


class Momentum(NamedTuple):
    """A target's momentum in the inertial frame."""

    linear: np.ndarray
    """m ċ, shape (3,) [kg·m/s]."""
    angular: np.ndarray
    """About the centre of mass, R I ω, shape (3,) [kg·m²/s]."""


@dataclass(frozen=True)
class FreeTarget:
    """A uniform rigid box or cylinder in free flight (module doc).

    Attributes:
        shape: ``"box"`` (edges along the body axes) or ``"cylinder"`` (axis along body z).
        size: The box's edges (x, y, z), or the cylinder's (radius, length) [m].
        mass: Mass [kg].
        moments: The inertia about the centre of mass in the body frame, a 3 × 3 tensor
            [kg·m²], where the body is not uniform (a target from a URDF,
            :func:`gjmctl.capture.urdf_target.urdf_target`); ``None``: the uniform body's.
    """

    shape: str
    size: tuple[float, ...]
    mass: float
    moments: tuple[tuple[float, ...], ...] | None = None

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ModelError(
                f"target shape {self.shape!r} is not one of {', '.join(map(repr, SHAPES))}"
            )
        names = SHAPES[self.shape]
        size = tuple(float(s) for s in np.ravel(np.asarray(self.size, dtype=float)))
        if len(size) != len(names) or not all(np.isfinite(s) and s > 0.0 for s in size):
            raise ModelError(
                f"a {self.shape} target's size is {len(names)} positive lengths "
                f"({', '.join(names)}) [m], got {self.size!r:.80}"
            )
        if not (np.isfinite(self.mass) and self.mass > 0.0):
            raise ModelError(f"a target's mass is positive and finite [kg], got {self.mass!r}")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "mass", float(self.mass))
        if self.moments is not None:
            tensor = np.asarray(self.moments, dtype=float)
            if tensor.shape != (3, 3) or not (
                np.isfinite(tensor).all()
                and np.allclose(tensor, tensor.T, rtol=0.0, atol=1e-12 * np.abs(tensor).max())
                and np.linalg.eigvalsh(tensor).min() > 0.0
            ):
                raise ModelError(
                    f"a target's inertia is a symmetric positive definite 3 x 3 tensor "
                    f"[kg·m²], got {self.moments!r:.120}"
                )
            object.__setattr__(self, "moments", tuple(map(tuple, tensor.tolist())))

    @property
    def inertia(self) -> np.ndarray:
        """The inertia about the centre of mass in the body frame, shape (3, 3) [kg·m²].

        The uniform body's (:func:`gjmctl.dynamics.uniform_inertia`), else :attr:`moments`.
        """
        if self.moments is not None:
            return np.array(self.moments)
        return np.diag(uniform_inertia(self.shape, self.size, self.mass))

    def collision_shape(self) -> coal.CollisionGeometry:
        """Its shape for coal (Pinocchio's collision library), centred on its centre of mass."""
        return coal.Box(*self.size) if self.shape == "box" else coal.Cylinder(*self.size)

    def model(self) -> pin.Model:
        """The target alone: a free flyer carrying the body, its frame at the centre of mass."""
        model = pin.Model()
        model.name = f"{self.shape} target"
        model.gravity = pin.Motion.Zero()  # in orbit, relative to the orbiting frame
        joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "target")
        model.appendBodyToJoint(
            joint, pin.Inertia(self.mass, np.zeros(3), self.inertia), pin.SE3.Identity()
        )
        model.addBodyFrame("target", joint, pin.SE3.Identity(), 0)
        return model

    def state(
        self, pose: Pose, velocity: np.ndarray = (0.0, 0.0, 0.0), spin: np.ndarray = (0, 0, 0)
    ) -> PlantState:
        """The configuration and velocity of the target at ``pose``.

        Args:
            pose: The body frame's placement: R the body axes in the inertial frame, p the
                centre of mass [m].
            velocity: The centre of mass's velocity in the inertial frame, shape (3,) [m/s].
            spin: The angular velocity in the inertial frame, shape (3,) [rad/s].

        Raises:
            StateError: ``velocity`` or ``spin`` is not three finite numbers.
        """
        rates = []
        for name, value in (("velocity", velocity), ("spin", spin)):
            array = np.asarray(value, dtype=float)
            if array.shape != (3,) or not np.isfinite(array).all():
                raise StateError(f"target {name} must be 3 finite numbers, got {value!r:.80}")
            rates.append(pose.R.T @ array)  # into the body frame
        return PlantState(pin.SE3ToXYZQUAT(pose.to_se3()), np.concatenate(rates))

    def momentum(self, state: PlantState) -> Momentum:
        """Linear momentum and angular momentum about the centre of mass, inertial frame."""
        rotation = pin.Quaternion(state.q[6], *state.q[3:6]).toRotationMatrix()
        linear = self.mass * (rotation @ state.v[:3])
        return Momentum(linear, rotation @ (self.inertia @ state.v[3:]))

    def kinetic_energy(self, state: PlantState) -> float:
        """½ m |ċ|² + ½ ωᵀ I ω [J]."""
        v, omega = state.v[:3], state.v[3:]
        return 0.5 * self.mass * float(v @ v) + 0.5 * float(omega @ self.inertia @ omega)

    def fly(
        self,
        state: PlantState,
        duration: float,
        max_step: float = 0.01,
        tolerance: float = DEFAULT_TOLERANCE,
        adaptive: bool = True,
    ) -> PlantState:
        """The state after ``duration`` [s] of torque-free flight.

        Args:
            state: The start (:meth:`state`).
            duration: How long [s].
            max_step: The longest RK4 step [s].
            tolerance: Bound on each coordinate's local error estimate per step
                (:class:`~gjmctl.integrator.StepControl`).
            adaptive: Error-controlled steps; else equal steps no longer than ``max_step``.
        """
        q, v, *_ = _flight_loop(self).interval(
            state.q, state.v, np.zeros(0), duration, max_step, tolerance, adaptive, max_step
        )
        return PlantState(np.asarray(q), np.asarray(v))


@functools.lru_cache(maxsize=16)
def _flight_loop(target: FreeTarget) -> HeldTorqueRK4 | PythonHeldTorqueRK4:
    """The target's RK4 loop, made once: an approach predicts 6000 intervals of its flight."""
    return held_torque_loop(target.model(), f"the {target.shape} target")


def axisymmetric_attitude(
    inertia: np.ndarray, start: np.ndarray, spin: np.ndarray, time: float
) -> tuple[np.ndarray, np.ndarray]:
    """The exact torque-free rotation of a body whose inertia is diag(I₁, I₁, I₃).

    The angular momentum L = R₀ I ω₀ is fixed in space, and ω = I⁻¹ Rᵀ L gives
    Ṙ = [L/I₁]ₓ R + R [c e₃]ₓ with c = (1/I₃ − 1/I₁) L₃ and L₃ = I₃ ω₀,₃ constant, so

        R(t) = exp(t [L]ₓ / I₁) R₀ exp(t c [e₃]ₓ),   ω(t) = exp(−t c [e₃]ₓ) ω₀:

    the body axis cones about L at |L|/I₁ while the body turns about its own axis.

    Args:
        inertia: diag(I₁, I₁, I₃) [kg·m²] (its diagonal is used).
        start: R₀, the body axes in the inertial frame.
        spin: ω₀ in the body frame [rad/s].
        time: t [s].

    Returns:
        R(t) and ω(t) in the body frame [rad/s].

    Raises:
        ModelError: The inertia is not axisymmetric about body z.
    """
    i1, i2, i3 = np.diag(inertia)
    if not np.isclose(i1, i2, rtol=1e-12, atol=0.0):
        raise ModelError(f"the closed form needs I_xx = I_yy, got {i1!r} and {i2!r}")
    momentum = start @ (np.diag([i1, i1, i3]) @ spin)
    body_turn = time * (1.0 / i3 - 1.0 / i1) * i3 * spin[2]
    axis_turn = pin.exp3(np.array([0.0, 0.0, body_turn]))  # about the body's own axis
    rotation = pin.exp3(time * momentum / i1) @ start @ axis_turn
    return rotation, axis_turn.T @ np.asarray(spin, dtype=float)
