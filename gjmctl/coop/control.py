"""Per-robot control of a cooperatively held object (eq. (46) with law (18) or (38)).

Robot h runs the single-robot law — the basic law (18) or the tracking law
(38), with the same gains and saturations — with its own distributed GJM
Jʰ (46) in place of J*:

    τʰ(k) = Jʰ_Lᵀ{k_L ē_L − K_L v_int} + Jʰ_Aᵀ{k_A ē_A − K_A ω_int},

where the errors e_L, e_A (eq. (8)(16)) are those of the **point of
interest** on the object (the controlled frame of the cooperative task)
against the target, and ``[v_int; ω_int] = Jʰ θ̇ʰ`` is robot h's own estimate
of the point-of-interest twist by (46) (the analogue of eq. (5)(6)); with
``damping="measured"`` the measured object twist ``J_cs ξ_0`` is used
instead. A :class:`DistributedLaw` is given a :class:`RobotMeasurement` only:
the measured object pose and twist (A4) and robot h's own joints — it cannot
read any other robot's state. A law with joint damping D (§joint-damping)
adds −D θ̇ʰ to τʰ, and Jʰᵀ K Jʰ + D replaces Jʰᵀ K Jʰ in μʰ.

Damping margin μ and W (the choice)
-----------------------------------
The single-robot μ(k) = T λ_max(H*⁻¹ J*ᵀ K J*) (§damping-margin) and W (22)
need a reduced inertia. Robot h's controller knows robot h plus its share
A_h of the object, "as if alone" (the model behind Jʰ): its reduced inertia
is ``H*ʰ = M_jj − M_jr (M_rr + A_h M_0)⁻¹ M_rj`` with ``M`` the mass matrix
of robot h's branch on a massless object root and ``M_0`` the object's
spatial inertia (the Schur complement that Jʰ's elimination uses). So
μʰ = T λ_max(H*ʰ⁻¹ Jʰᵀ K Jʰ) and Wʰ = k_L e_Lᵀe_L + ½ k_A E_AᵀE_A +
θ̇ʰᵀ H*ʰ θ̇ʰ. Both are robot-local estimates of the real, coupled system, not
exact statements about it.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.control.base import Controller, Target
from gjmctl.control.compiled import kernel_refusal
from gjmctl.control.task import pose_energy, pose_task_error, split_task
from gjmctl.control.transpose import TransposeLaw, transpose_torque
from gjmctl.coop.distributed import (
    DistributedGjm,
    _share_matrix,
    _transforms,
    distributed_gjm,
    object_momentum_coefficient,
    poi_matrix,
)
from gjmctl.coop.share_pass import share_pass
from gjmctl.coop.state import CoopState
from gjmctl.coop.system import CooperativeSystem
from gjmctl.dynamics import FramePose
from gjmctl.exceptions import GainError, UnknownNameError
from gjmctl.native import compiled
from gjmctl.pose_error import PoseError

#: Which twist the damping terms act on: robot h's estimate Jʰθ̇ʰ or the measured one.
DAMPING_TWISTS = ("gjm", "measured")


class RobotMeasurement(NamedTuple):
    """What robot h's controller measures at kT: the object (A4) and its own joints."""

    object_pose: pin.SE3
    """Placement of the object frame (origin = object CoM) in I."""
    object_twist: np.ndarray
    """ξ_0 = [v_0; ω_0] of the object CoM, world axes, shape (6,) [m/s, rad/s]."""
    theta: np.ndarray
    """Robot h's joint angles θʰ, its own order, shape (n_h,) [rad]."""
    theta_dot: np.ndarray
    """Robot h's joint rates θ̇ʰ, its own order, shape (n_h,) [rad/s]."""


def measure(state: CoopState, h: int) -> RobotMeasurement:
    """Robot h's measurement of a cooperative state (the object and robot h's joints only).

    Raises:
        RobotIndexError: ``h`` is not a robot of the system.
    """
    state.system.branch(h)
    return RobotMeasurement(
        state.object_pose, state.object_twist.copy(), state.thetas[h], state.theta_dots[h]
    )


class RobotOutput(NamedTuple):
    """What robot h's controller computes at kT."""

    torque: np.ndarray
    """Joint torque command τʰ(k), robot h's order, shape (n_h,) [N·m]."""
    error: PoseError
    """Unsaturated pose error of the point of interest against the target."""
    lyapunov: float
    """Wʰ(k) (eq. (22) with robot h's share-reduced inertia, see the module doc) [J]."""
    gjm: DistributedGjm
    """Robot h's distributed GJM Jʰ (46) with its determinant and σ_min."""
    poi_twist: np.ndarray
    """The point-of-interest twist on the task rows the damping used [m/s, rad/s]."""
    reduced_inertia: np.ndarray
    """H*ʰ of robot h plus its share of the object (module doc), shape (n_h, n_h)."""


class DistributedLaw(Controller):
    """Robot h's controller: law (18) or (38) with its distributed GJM Jʰ (eq. (46)).

    Args:
        system: The cooperative system (robot h's branch, the object and the
            point of interest are what the controller's model knows).
        h: Robot index.
        law: The single-robot law whose gains, saturations and (for
            :class:`~gjmctl.TrackingLaw`) gain schedule (38) robot h uses;
            its robot's task rows must be the system's.
        share: A_h (scalar, 6 diagonal entries or 6×6 diagonal); default 1/M.
        damping: ``"gjm"`` (default) damps Jʰθ̇ʰ, ``"measured"`` the measured
            point-of-interest twist.

    Raises:
        RobotIndexError: ``h`` is not a robot of the system.
        ShareError: ``share`` is not a diagonal share.
        GainError: The law's task rows differ from the system's.
        UnknownNameError: Unknown ``damping``.
    """

    def __init__(
        self,
        system: CooperativeSystem,
        h: int,
        law: TransposeLaw,
        share: object = None,
        damping: str = "gjm",
    ) -> None:
        self.system = system
        self.branch = system.branch(h)
        self.index = self.branch.index
        self.law = law
        self.share = np.eye(6) / system.count if share is None else _share_matrix(share, h)
        """A_h as a 6×6 diagonal matrix."""
        if law.split != split_task(system.rows):
            raise GainError(
                f"robot {h}'s law controls task rows {law.robot.rows}, the cooperative task "
                f"has rows {system.rows}"
            )
        if damping not in DAMPING_TWISTS:
            raise UnknownNameError("damping twist", damping, DAMPING_TWISTS)
        self.damping = damping
        self.compiled = share_pass(system, self.index, self.share)
        """Robot h's compiled :class:`~gjmctl.coop.share_pass.SharePass`, ``None`` without it."""
        self.kernel = None
        """The law's arithmetic compiled (``gjmctl._native.TaskLaw``) where it is law (18)/(38)
        damping Jʰθ̇ʰ; ``None`` otherwise (the Python law, its reference). It holds the law's
        gains as they are here: after changing them, make a new DistributedLaw."""
        self.kernel_refusal = (
            kernel_refusal(law)
            if damping == "gjm"
            else f"damping = {damping!r}: the compiled law damps Jʰθ̇ʰ (damping = 'gjm')"
        )
        """Why :attr:`kernel` is ``None``; ``None`` where it is compiled."""
        if self.kernel_refusal is None:
            self.kernel = compiled.TaskLaw(**law.kernel_arguments())
        self._last: tuple[RobotMeasurement, RobotOutput] | None = None

    def __reduce__(self) -> tuple[type, tuple[CooperativeSystem, int, TransposeLaw, Any, str]]:
        """Pickled as its arguments: the compiled kernel and share pass are rebuilt."""
        return DistributedLaw, (self.system, self.index, self.law, self.share, self.damping)

    def set_share(self, share: object) -> None:
        """Give robot h a new share A_h from now on (a team's reconfiguration, §fault-tolerance).

        Args:
            share: A_h (scalar, 6 diagonal entries or 6×6 diagonal).

        Raises:
            ShareError: ``share`` is not a diagonal share.
        """
        self.share = _share_matrix(share, self.index)
        self.compiled = share_pass(self.system, self.index, self.share)
        self._last = None

    def poi_pose(self, measurement: RobotMeasurement) -> FramePose:
        """Pose (A_E, p_E) of the point of interest from the measured object pose."""
        placement = measurement.object_pose * self.system.poi.to_se3()
        return FramePose(placement.rotation, placement.translation)

    def command(self, measurement: RobotMeasurement, target: Target) -> RobotOutput:
        """τʰ(k) of eq. (18)/(38) with Jʰ in place of J* for robot h's ``measurement``."""
        gjm, inertia = self.quantities(measurement)
        pose = self.poi_pose(measurement)
        if self.kernel is not None:  # the same law, compiled (tests/test_compiled_law.py)
            torque, position, axes, orientation, value = self.kernel.command(
                gjm.gjm, measurement.theta_dot, pose.rotation, pose.position, inertia, *target
            )
            error, twist = PoseError(position, axes, orientation), gjm.gjm @ measurement.theta_dot
        else:
            law, split = self.law, self.law.split
            gains = law.gains_at(target)
            errors = pose_task_error(
                pose.rotation, pose.position, target, split, law.eL_max, law.eA_max
            )
            if self.damping == "gjm":
                twist = gjm.gjm @ measurement.theta_dot
            else:
                twist = (
                    poi_matrix(self.system, measurement.object_pose) @ measurement.object_twist
                )[list(self.system.rows)]
            torque = transpose_torque(gjm.gjm, twist, errors, law.task_gains(gains))
            torque = law.damp_joints(torque, measurement.theta_dot)  # − D θ̇ʰ (§joint-damping)
            value = pose_energy(
                errors, split, gains.position_stiffness, gains.orientation_stiffness
            )
            value += float(measurement.theta_dot @ inertia @ measurement.theta_dot)
            error = errors.error
        output = RobotOutput(torque, error, value, gjm, twist, inertia)
        self._last = (measurement, output)
        return output

    def quantities(self, measurement: RobotMeasurement) -> tuple[DistributedGjm, np.ndarray]:
        """Jʰ (46) and H*ʰ at robot h's measurement: one compiled call where it is built.

        Without the compiled module, :func:`~gjmctl.coop.distributed.distributed_gjm` and
        :meth:`reduced_inertia` (the reference the compiled call is tested against).
        """
        if self.compiled is not None:
            return self.compiled.distributed(measurement)
        gjm = distributed_gjm(
            self.system, self.index, measurement.object_pose, measurement.theta, self.share
        )
        return gjm, self.reduced_inertia(measurement)

    def reduced_inertia(self, measurement: RobotMeasurement) -> np.ndarray:
        """H*ʰ of robot h plus its share A_h of the object (module doc), shape (n_h, n_h)."""
        system, h = self.system, self.index
        q = system.branch_configuration(h, measurement.object_pose, measurement.theta)
        mass = pin.crba(system.branch_models[h], system.branch_datas[h], q)
        t, b = _transforms(measurement.object_pose)
        share = self.share @ object_momentum_coefficient(system, measurement.object_pose)
        root = mass[:6, :6] + np.linalg.solve(t, share) @ np.linalg.inv(b)
        reduced = mass[6:, 6:] - mass[6:, :6] @ np.linalg.solve(root, mass[:6, 6:])
        reduced = reduced[::-1, ::-1]  # branch rates are θ̇ʰ reversed
        return 0.5 * (reduced + reduced.T)

    def damping_margin(
        self, measurement: RobotMeasurement, period: float, target: Target | None = None
    ) -> float:
        """μʰ(k) = T λ_max(H*ʰ⁻¹ Jʰᵀ diag(K_L, K_A) Jʰ) (§share-reduced-inertia, module doc) [-].

        Args:
            measurement: Robot h's measurement.
            period: Sampling period T > 0 [s].
            target: With a target, the damping scheduled for it (eq. (38));
                without, the nominal K_L, K_A.
        """
        last = self._last
        if last is not None and last[0] is measurement:  # Jʰ, H*ʰ of this very measurement
            return self.margin(last[1].gjm.gjm, last[1].reduced_inertia, period, target)
        gjm, inertia = self.quantities(measurement)
        return self.margin(gjm.gjm, inertia, period, target)

    def margin(
        self,
        gjm: np.ndarray,
        reduced_inertia: np.ndarray,
        period: float,
        target: Target | None = None,
    ) -> float:
        """μʰ from a Jʰ and H*ʰ already computed (e.g. a :class:`RobotOutput`'s) [-].

        See :meth:`damping_margin`.
        """
        return self.law.margin(reduced_inertia, gjm, period, target)
