"""Cooperative two-rate model (47)(48) with the disturbance observer (49)(50).

Robot h's model: robot h plus its share of the object
----------------------------------------------------------
Robot h's controller knows robot h's branch (its chain reversed, hand welded
to the object root, base a free leaf: :attr:`CooperativeSystem.branch_models`,
whose root is *massless*) and its share A_h of the object — the model behind
its distributed GJM Jʰ (46). Its state is

    ζʰ = [ξ_0; θ̇ʰ],   ξ_0 = [v_0; ω_0] (object CoM twist, world axes),
                       θ̇ʰ in robot h's own joint order,

its input uʰ = [fʰ; τʰ], fʰ the wrench (world axes, about the object CoM)
that the *other* robots (and any external agent) exert on robot h's share,
τʰ its joint torques. With the branch's Pinocchio velocity ν = S ζʰ,
``S = diag(B, P)``, ``B = diag(Rᵀ, Rᵀ)`` (world → object-local twist, R the
object attitude) and P the reversal of the joint order (the branch stores
θ̇ʰ_n first), Lagrange's equations in ζʰ are ``Hʰ ζ̇ʰ + cʰ = uʰ`` with

    Hʰ = Sᵀ M S + diag(H̄_0ʰ, 0),              H̄_0ʰ = A_h diag(m_0 E, R I_0 Rᵀ),
    cʰ = Sᵀ rnea(q, ν, Ṡ ζʰ) + [A_h [0; ω_0 × R I_0 Rᵀ ω_0]; 0],

M the branch's mass matrix (``pin.crba``), ``rnea(q, ν, a) = M a + nle``
and ``Ṡ ζʰ = [−ω_loc × ν_lin; 0; 0]`` (the rate of change of the local
linear velocity of a body whose world velocity is constant). The share enters
as A_h times the object's Newton–Euler equations about its CoM in world axes.
For a scalar share a E (the paper's case) this is an object of mass a m_0 and
inertia a I_0, the same share model as :meth:`DistributedLaw.reduced_inertia`
(whose H*ʰ is the Schur complement of Hʰ on θ̇ʰ); for a non-scalar diagonal
A_h this symmetric form is used. Because Σ_h A_h = E, the object rows of
``Hʰ ζ̇ʰ + cʰ`` summed over the robots are exactly the object rows of the
whole tree's equations: **Σ_h fʰ = the external wrench on the object** (the
interaction wrenches between robots cancel).

Rate commands (48)
------------------
At each T instant k the law (18)/(38) gives τ_dʰ(k) and Hʰ(k) is factored.
At each T1 instant (k1−1), from the measured ζʰ(k1−1) and cʰ(k1−1) and the
observer's estimate f̂ʰ(k1−1) (the latest, updated at this instant),

    ζ_dʰ(k1) = ζʰ(k1−1) − T1 Hʰ⁻¹(k){cʰ(k1−1) − u_dʰ},   u_dʰ = [f̂ʰ; τ_dʰ(k)],

and the joint-rate part of ζ_dʰ(k1) is the command θ̇_dʰ(k1) held over T1
(approximations H(k1) ≈ H(k), c(k1) ≈ c(k1−1) as in (40)).

Observer input (the choice)
---------------------------
:class:`~gjmctl.coop.observer.DisturbanceObserver` filters
``H̄_0ʰ (ξ̇_0 − ξ̇_0d)``. Here ξ̇_0 is the backward difference of the measured
object twist over the last period and ξ̇_0d the object acceleration that
robot h's own model accounts for, i.e. the share's acceleration under the
wrench of robot h's hand and the share's bias, from the measured motion of
the last period:

    H̄_0ʰ ξ̇_0d = H̄_0ʰ ξ̇_0 − [H̄ʰ ζ̇ʰ + c̄ʰ]_object rows,
    ζ̇ʰ = {ζʰ(k1) − ζʰ(k1−1)}/T1 (measured object twist and own joint rates),

with H̄ʰ, c̄ʰ the means of the model at (k1−1) and k1 (trapezoidal rule: with
ideal servos the rates step at (k1−1) and the velocity-dependent bias is
between its two end values; either end alone leaves an O(T1) drift, ~2 % of
a yaw moment after 3 s in exp. 5.3.3 against ~0.7 % with the mean).

So the filtered mismatch is exactly the object rows of the model residual,
fʰ = [Hʰ ζ̇ʰ + cʰ]_0, and the estimate is unbiased for any robot inertia.
The literal alternative — ξ̇_0d = the object part of Hʰ⁻¹([0; τ_d] − cʰ),
the acceleration (47) predicts *without* f — gives a biased estimate: the
robot's links and base load the object rows of Hʰ (object block ≈ 2.5 t and
61 000 kg·m² for exp. 5.3.3 against H̄_0ʰ ≈ 0.4 t and 792 kg·m²). With ideal
servos its fixed point is ``f̂ = (E − H̄_0 G_00 + H̄_0 H_00⁻¹)⁻¹ H̄_0 H_00⁻¹ f``
(G = Hʰ⁻¹, H_00 the object block of Hʰ): at the start of exp. 5.3.3 its
diagonal is 0.77–0.93 on the forces and 0.12 on the yaw moment, with
off-diagonal terms up to 0.7 — not a usable estimate of f.
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pinocchio as pin

from gjmctl.control.two_rate import ReducedModel, TwoRateConverter
from gjmctl.coop.control import DistributedLaw, RobotMeasurement
from gjmctl.coop.observer import DisturbanceObserver, nominal_share_inertia
from gjmctl.coop.plant import _cross


def share_model(law: DistributedLaw, measurement: RobotMeasurement) -> ReducedModel:
    """Hʰ, cʰ and ζʰ of robot h plus its share A_h of the object (module doc, (47)).

    Args:
        law: Robot h's controller (its system, index and share A_h are used).
        measurement: The object pose and twist and robot h's joints.
    """
    system, h, share = law.system, law.index, law.share
    pose = measurement.object_pose
    rotation = pose.rotation
    twist = np.asarray(measurement.object_twist, dtype=float)
    theta_dot = np.asarray(measurement.theta_dot, dtype=float)
    n = theta_dot.size
    model, data = system.branch_models[h], system.branch_datas[h]
    q = system.branch_configuration(h, pose, measurement.theta)
    local_linear, local_angular = rotation.T @ twist[:3], rotation.T @ twist[3:]
    v = np.concatenate([local_linear, local_angular, theta_dot[::-1]])
    a = np.zeros(6 + n)
    a[:3] = -_cross(local_angular, local_linear)  # Ṡ ζ: d/dt(Rᵀ v_0) at constant v_0
    mass = pin.crba(model, data, q)
    bias_local = pin.rnea(model, data, q, v, a)
    # S = diag(Rᵀ, Rᵀ, P): Sᵀ X S and Sᵀ x, blockwise.
    s = np.zeros((6 + n, 6 + n))
    s[:3, :3] = s[3:6, 3:6] = rotation.T
    s[6:, 6:] = np.eye(n)[::-1]
    inertia = s.T @ mass @ s
    bias = s.T @ bias_local
    world_inertia = rotation @ system.obj.inertia_tensor @ rotation.T
    body = np.zeros((6, 6))
    body[:3, :3] = system.obj.mass * np.eye(3)
    body[3:, 3:] = world_inertia
    inertia[:6, :6] += share @ body
    omega = twist[3:]
    bias[3:6] += np.diag(share)[3:] * _cross(omega, world_inertia @ omega)  # A_h diagonal
    return ReducedModel(0.5 * (inertia + inertia.T), bias, np.concatenate([twist, theta_dot]))


class ShareObserver:
    """Robot h's disturbance observer (50), fed with its share model (module doc).

    Args:
        law: Robot h's distributed law (its system and share A_h are used).
        fast_period: Servo period T1 > 0 [s], the observer's step.
        time_constant: Observer time constant T_f > 0 [s] (the paper: 1 s).

    Raises:
        ObserverError: A period or time constant is not a positive time.
    """

    def __init__(self, law: DistributedLaw, fast_period: float, time_constant: float) -> None:
        system = law.system
        self.fast_period = float(fast_period)
        self.nominal_inertia = nominal_share_inertia(
            law.share, system.obj.mass, system.obj.inertia_tensor
        )
        """H̄_0ʰ = A_h diag(m_0 E, I_0) (49) [kg, kg·m²]."""
        self.observer = DisturbanceObserver(
            self.nominal_inertia, fast_period, time_constant, rows=tuple(system.rows)
        )
        self.last: ReducedModel | None = None
        """The share model at the previous T1 instant (``None`` before the first)."""

    @property
    def estimate(self) -> np.ndarray:
        """f̂ʰ, the latest estimate [N, N·m] (world axes, about the object CoM)."""
        return self.observer.estimate

    def begin(self) -> None:
        """Start a run: f̂ʰ = 0 and no share model of an earlier instant."""
        self.observer.begin()
        self.last = None

    def observe(self, model: ReducedModel) -> None:
        """One T1 step (50) with the share model at this T1 instant.

        Uses the mean of Hʰ, cʰ at the previous and at this T1 instant and the
        backward difference of ζʰ (module doc); the first call only stores the
        model.
        """
        last = self.last
        if last is not None:
            rate = (model.velocity - last.velocity) / self.fast_period
            inertia = 0.5 * (model.inertia[:6] + last.inertia[:6])
            residual = inertia @ rate + 0.5 * (model.bias[:6] + last.bias[:6])  # fʰ (module doc)
            hand = rate[:6] - np.linalg.solve(self.nominal_inertia, residual)
            self.observer.update(model.velocity[:6], last.velocity[:6], hand)
        self.last = model


class CoopTwoRateConverter(TwoRateConverter):
    """Robot h's velocity commands at T1 from its distributed law at T (eqs. (47)–(50)).

    The two-rate converter on robot h's share model, with u = [f̂ʰ; τʰ] and
    f̂ʰ from :class:`ShareObserver` (updated at every T1 instant, first thing
    in :meth:`rate_command`).

    Args:
        law: Robot h's distributed law (18)/(38), evaluated at period T.
        period: Control period T > 0 [s].
        fast_period: Servo period T1 > 0 [s]; T/T1 must be a whole number.
        time_constant: Observer time constant T_f > 0 [s] (the paper: 1 s).

    Raises:
        GainError: A period is not positive or T1 does not divide T.
        ObserverError: ``time_constant`` is not a positive time.
    """

    def __init__(
        self, law: DistributedLaw, period: float, fast_period: float, time_constant: float = 1.0
    ) -> None:
        observer = ShareObserver(law, fast_period, time_constant)
        # Hʰ, cʰ, ζʰ from one compiled call where built (gjmctl.coop.share_pass), else share_model.
        model = partial(share_model, law) if law.compiled is None else law.compiled.share_model
        super().__init__(law, period, fast_period, model, observer)
        self.observer = observer.observer
        """The disturbance observer (50) itself."""
        self.nominal_inertia = observer.nominal_inertia
        """H̄_0ʰ (49) [kg, kg·m²]."""
