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
from gjmctl.native import MISSING, compiled, controlled_frame, model_arrays, redefined
from gjmctl.pose_error import PoseError

#: The laws whose arithmetic is compiled (``gjmctl._native.TaskLaw``).
COMPILED_LAWS = (TrackingLaw, TransposeLaw)


def kernel_refusal(law: object) -> str | None:
    """Why ``law``'s arithmetic cannot be the compiled ``TaskLaw``; ``None`` where it can.

    It can for law (18) or (38) (:data:`COMPILED_LAWS`) and for their subclasses that
    redefine none of their methods (or declare ``kernel_equivalent = True``,
    :func:`gjmctl.native.redefined`).
    """
    if compiled is None:
        return f"gjmctl._native is not built ({MISSING})"
    base, changed = redefined(law, COMPILED_LAWS)
    if base is None:
        names = " and ".join(cls.__name__ for cls in COMPILED_LAWS)
        return f"{type(law).__name__} is not law (18) or (38) ({names}), which are compiled"
    if changed:
        return (
            f"{type(law).__name__} redefines {', '.join(changed)} of {base.__name__}, which the "
            "compiled law replaces (set kernel_equivalent = True if it computes the same)"
        )
    return None


class CompiledLaw:
    """Law (18) or (38) evaluated from the measured configuration and velocity (module doc).

    Args:
        law: A :class:`~gjmctl.control.TransposeLaw` or
            :class:`~gjmctl.control.TrackingLaw`, with its robot and gains (a
            subclass that redefines their methods is refused: its changes would not be
            compiled).

    Raises:
        ControllerError: ``law``'s arithmetic is not the compiled law's (:func:`kernel_refusal`).
    """

    def __init__(self, law: TransposeLaw) -> None:
        refusal = None if compiled is None else kernel_refusal(law)
        if refusal is not None:
            raise ControllerError(
                f"CompiledLaw: {refusal}; call the law's "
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
