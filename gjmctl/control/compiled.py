"""Law (18) or (38) as a function of the measured (q, v): one compiled call per step.

For a control loop of your own (another simulator, a hardware-in-the-loop
rig): ``CompiledLaw(law).torque(q, v, target)`` is
``law.command(robot.state_from_qv(q, v), target).torque`` — the same checks of
q and v, the same state, the same law — computed by
``gjmctl._native.TaskController`` (native/control_period.cpp: the per-period
dynamics pass, then the law's arithmetic of native/task_law.cpp) in one call
instead of a Python :class:`~gjmctl.State` and the Python law. The Python law
is the reference (tests/test_compiled_law.py); without ``gjmctl._native`` the
class runs it.
"""

from __future__ import annotations

import numpy as np

from gjmctl.control.base import ControlOutput, Target
from gjmctl.control.tracking import TrackingLaw
from gjmctl.control.transpose import TransposeLaw
from gjmctl.exceptions import ControllerError, StateError
from gjmctl.native import compiled, controlled_frame, model_arrays
from gjmctl.pose_error import PoseError

#: The laws whose arithmetic is compiled (exactly these classes: a subclass may change it).
COMPILED_LAWS = (TransposeLaw, TrackingLaw)


class CompiledLaw:
    """Law (18) or (38) evaluated from the measured configuration and velocity (module doc).

    Args:
        law: A :class:`~gjmctl.control.TransposeLaw` or
            :class:`~gjmctl.control.TrackingLaw`, with its robot and gains (a
            subclass is refused: its changes would not be compiled).

    Raises:
        ControllerError: ``law`` is not one of :data:`COMPILED_LAWS`.
    """

    def __init__(self, law: TransposeLaw) -> None:
        if type(law) not in COMPILED_LAWS:
            names = ", ".join(cls.__name__ for cls in COMPILED_LAWS)
            raise ControllerError(
                f"CompiledLaw takes a {names} itself, not a {type(law).__name__}: call its "
                "command(robot.state_from_qv(q, v), target) instead"
            )
        self.law = law
        """The law it computes (the Python reference)."""
        robot = law.robot
        self._kernel = None
        if compiled is not None:
            self._kernel = compiled.TaskController(
                model_arrays(robot.model),
                **controlled_frame(robot.model, robot.frame_id, robot.rows),
                law=compiled.TaskLaw(**law.kernel_arguments()),
            )

    def __reduce__(self) -> tuple[type, tuple[TransposeLaw]]:
        """Pickled as its law: the compiled controller is rebuilt where it is unpickled."""
        return CompiledLaw, (self.law,)

    def torque(self, q: np.ndarray, v: np.ndarray, target: Target) -> np.ndarray:
        """τ_d of the law at the measured ``q``, ``v`` (eq. (18), or (38) with its schedule).

        Args:
            q: Configuration [p_B, quat_B (x, y, z, w), θ], shape (nq,).
            v: Velocity [v_B, ω_B (base LOCAL), θ̇], shape (nv,).
            target: The desired pose and twist at this instant.

        Returns:
            The joint torques [N·m], shape (n,).

        Raises:
            StateError: ``q`` or ``v`` is not a valid state (as for
                :meth:`gjmctl.Robot.state_from_qv`).
        """
        if self._kernel is None:
            return self.command(q, v, target).torque
        try:
            return self._kernel.torque(q, v, *target)
        except (TypeError, ValueError) as error:
            raise self._invalid(q, v, error) from None

    def command(self, q: np.ndarray, v: np.ndarray, target: Target) -> ControlOutput:
        """The law's whole output at the measured ``q``, ``v``: τ_d, the pose error, W(k).

        Raises:
            StateError: ``q`` or ``v`` is not a valid state.
        """
        if self._kernel is None:
            return self.law.command(self.law.robot.state_from_qv(q, v), target)
        try:
            torque, position, axes, orientation, lyapunov = self._kernel.command(q, v, *target)
        except (TypeError, ValueError) as error:
            raise self._invalid(q, v, error) from None
        return ControlOutput(torque, PoseError(position, axes, orientation), lyapunov)

    def _invalid(self, q: np.ndarray, v: np.ndarray, error: Exception) -> Exception:
        """The public state's own error for a (q, v) the compiled checks refused."""
        try:
            self.law.robot.state_from_qv(q, v)
        except StateError as reason:
            return reason
        return StateError(f"(q, v) is not a valid state of {self.law.robot.name!r}: {error}")
