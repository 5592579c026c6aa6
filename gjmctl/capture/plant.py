"""Robot and target through compliant contact: the plant a capture's strike runs on.

The scene's full dynamics (Pinocchio's ABA on robot and target together), the robot's joint
torques held over each interval, the contact's joint force ``Jᵀ F``
(:class:`~gjmctl.capture.contact.CompliantContact`) evaluated at every stage, integrated by
the error-controlled Lie-group RK4 with both free flyers' brackets
(:func:`gjmctl.integrator.algebra_rate`). Beside v the integrator carries the impulse
``∫ F dt`` the hand has taken, so the impulse is integrated to the same order as the motion.

Where ``gjmctl._native`` is built and the shapes are boxes, spheres and cylinders, each
interval runs in its compiled ``ContactRK4`` (native/contact_rk4.cpp: the same stages, the
same contact, in one C++ call; ``dual_cage`` 6× faster), else in Python.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import coal
import numpy as np
import pinocchio as pin

from gjmctl.capture.contact import CompliantContact
from gjmctl.integrator import DEFAULT_TOLERANCE, StepControl, free_flyers, integrate_interval
from gjmctl.native import compiled, model_arrays, warn_missing
from gjmctl.plant import PlantState


class Strike(NamedTuple):
    """One interval on the compliant plant."""

    state: PlantState
    """The scene's state at the interval's end."""
    impulse: np.ndarray
    """∫ F dt over the interval, the impulse on the hand, inertial frame [N·s]."""
    peak_force: float
    """The largest |F| at the interval's accepted step ends [N]."""
    steps: int
    """Steps accepted (rejected ones not counted)."""


class CompliantScenePlant:
    """The scene through compliant contact (module doc).

    Args:
        contact: The hand's and the target's shapes and the contact law.
        max_step: The longest RK4 step [s].
        tolerance: Bound on each coordinate's local error estimate per step
            (:class:`~gjmctl.integrator.StepControl`).
        native: Run each interval in the compiled loop where it is built and knows the
            shapes (module doc); ``False``: in Python (the reference it is tested against).
    """

    implicit = False

    def __init__(
        self,
        contact: CompliantContact,
        max_step: float = 1e-3,
        tolerance: float = DEFAULT_TOLERANCE,
        native: bool = True,
    ) -> None:
        self.contact = contact
        self.model = contact.scene.model
        self._data = self.model.createData()
        self._flyers = free_flyers(self.model)
        self._joints = slice(6, contact.scene.robot.model.nv)
        self.control = StepControl(max_step, tolerance, True)
        self.compiled = compiled_contact(contact) if native else None
        if self.compiled is not None:
            self._compiled_control = compiled.StepControl(max_step, tolerance, True)

    def advance(self, state: PlantState, torque: np.ndarray, duration: float) -> PlantState:
        """The state after ``duration`` [s] with the joint ``torque`` [N·m] held."""
        return self.strike(state, torque, duration).state

    def strike(self, state: PlantState, torque: np.ndarray, duration: float) -> Strike:
        """:meth:`advance`, with the impulse and the peak force of the interval."""
        if self.compiled is not None:
            q, v, impulse, peak, accepted, _ = self.compiled.interval(
                state.q, state.v, torque, duration, self._compiled_control
            )
            return Strike(PlantState(q, v), impulse, peak, accepted)
        nv = self.model.nv
        force = np.zeros(nv)
        force[self._joints] = torque

        def field(q: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            v = x[:nv]
            pushed, on_hand = self.contact.joint_force(q, v)
            acceleration = pin.aba(self.model, self._data, q, v, force + pushed)
            return v, np.concatenate([acceleration, on_hand])

        ends: list[tuple[float, np.ndarray, np.ndarray]] = []
        start = np.concatenate([state.v, np.zeros(3)])
        q, x, count = integrate_interval(
            self.model,
            state.q,
            start,
            duration,
            field,
            self.control,
            self.control.max_step,
            ends,
            self._flyers,
        )
        peak = max(
            (
                float(np.linalg.norm(self.contact.joint_force(q_end, x_end[:nv])[1]))
                for _, q_end, x_end in ends
            ),
            default=0.0,
        )
        return Strike(PlantState(q, x[:nv]), x[nv:], peak, count.accepted)


def compiled_contact(contact: CompliantContact) -> Any | None:
    """The compiled ``ContactRK4`` of ``contact``, or ``None``.

    ``None`` where a shape is not a box, a sphere or a cylinder, or where the module is not
    built (then warned once per process).
    """
    if compiled is None:
        warn_missing()
        return None
    scene = contact.scene
    carrier = scene.model.frames[scene.target_frame].parentJoint
    specs = [_shape_spec(s.shape, s.joint, s.placement) for s in contact.hand_shapes]
    target = _shape_spec(contact.target_shape, carrier, pin.SE3.Identity())
    if target is None or any(spec is None for spec in specs):
        return None
    law = contact.law
    return compiled.ContactRK4(
        model_arrays(scene.model),
        specs,
        target,
        law.stiffness,
        law.damping,
        law.friction,
        law.slip,
        contact.tolerances,
    )


def _shape_spec(shape: coal.CollisionGeometry, joint: int, placement: pin.SE3) -> Any | None:
    """The compiled ``ShapeSpec`` of a coal box, sphere or cylinder; ``None`` for another."""
    if isinstance(shape, coal.Box):
        kind, size = "box", 2.0 * np.asarray(shape.halfSide)
    elif isinstance(shape, coal.Sphere):
        kind, size = "sphere", np.array([shape.radius, 0.0, 0.0])
    elif isinstance(shape, coal.Cylinder):
        kind, size = "cylinder", np.array([shape.radius, 2.0 * shape.halfLength, 0.0])
    else:
        return None
    return compiled.ShapeSpec(kind, size, joint, placement.homogeneous)
