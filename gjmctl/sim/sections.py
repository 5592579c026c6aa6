"""The sections of a scenario file: one frozen dataclass per TOML table.

Each field is a key of its section, with the meaning and unit in its
docstring and, in its metadata, what :mod:`gjmctl.sim.spec` checks: a
description for messages, the allowed words, a fixed length, positivity.
``None`` means "not given" (the builder then uses the documented default).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from gjmctl.sim.registry import LAWS, PLANTS, ROUTES

#: ``[coop] reconfigure``: what a team does once it has detected a breakdown.
RESPONSES = ("none", "shares", "brakes", "both")


def _key(
    doc: str,
    *,
    choices: tuple[str, ...] = (),
    size: int | None = None,
    positive: bool = False,
    nonnegative: bool = False,
) -> dict[str, Any]:
    """Field metadata: what the value means (for messages) and its constraints.

    Every number must be finite; ``positive`` asks for > 0 and ``nonnegative``
    for ≥ 0 (of each entry of a list).
    """
    return {
        "doc": doc,
        "choices": choices,
        "size": size,
        "positive": positive,
        "nonnegative": nonnegative,
    }


@dataclass(frozen=True)
class RobotSpec:
    """``[robot]``: a URDF model, or an example-robot-data arm mounted on a satellite body."""

    model: str | None = field(default=None, metadata=_key("a bundled model name or URDF path"))
    """Bundled model name or URDF path (relative to the scenario file)."""
    arm: str | None = field(default=None, metadata=_key("an example-robot-data arm name"))
    """Arm to mount on a box-shaped base (instead of ``model``)."""
    frame: str | None = field(default=None, metadata=_key("a frame name"))
    """Controlled frame (default: the model's end effector)."""
    task: str | None = field(default=None, metadata=_key("the task", choices=("spatial", "planar")))
    """``"spatial"`` (6 task rows) or ``"planar"`` (x, y and the yaw); default: the bundled
    model's, else spatial."""
    package_dirs: tuple[str, ...] | None = field(
        default=None, metadata=_key("a list of folders holding mesh packages")
    )
    """Folders that ``package://`` meshes resolve against (relative to the scenario file;
    :mod:`gjmctl.meshes`)."""
    base_mass: float | None = field(default=None, metadata=_key("a mass in kg", positive=True))
    """Mounted arm's base mass [kg] (default 2000)."""
    base_inertia: tuple[float, ...] | None = field(
        default=None, metadata=_key("three principal moments in kg·m²", size=3, positive=True)
    )
    """Mounted arm's base principal moments [kg·m²] (default 1933, 1936, 2537)."""
    base_size: tuple[float, ...] | None = field(
        default=None, metadata=_key("three box edges in m", size=3, positive=True)
    )
    """Mounted arm's base box edges [m] (default 3.5 each)."""


@dataclass(frozen=True)
class InitialSpec:
    """``[initial]``: the start state (zero total momentum)."""

    theta: tuple[float, ...] = field(metadata=_key("a list of joint angles in rad"))
    """Joint angles θ(0) [rad]."""
    theta_dot: tuple[float, ...] | None = field(
        default=None, metadata=_key("a list of joint rates in rad/s")
    )
    """Joint rates θ̇(0) [rad/s] (default 0)."""
    base_position: tuple[float, ...] | None = field(
        default=None, metadata=_key("a position [x, y, z] in m", size=3)
    )
    """Base position [m] (default the origin)."""
    base_rpy: tuple[float, ...] | None = field(
        default=None, metadata=_key("roll, pitch, yaw in rad", size=3)
    )
    """Base roll, pitch, yaw [rad] (default identity)."""


@dataclass(frozen=True)
class TargetSpec:
    """``[target]``: a pose (or the frame pose at angles ``theta``), reached or tracked."""

    theta: tuple[float, ...] | None = field(
        default=None, metadata=_key("joint angles in rad whose frame pose is the target")
    )
    """Joint angles whose controlled-frame pose (base at its initial pose) is the target."""
    position: tuple[float, ...] | None = field(
        default=None, metadata=_key("a position [x, y, z] in m", size=3)
    )
    """Target position p_T [m]."""
    rpy: tuple[float, ...] | None = field(
        default=None, metadata=_key("roll, pitch, yaw in rad", size=3)
    )
    """Target orientation as roll, pitch, yaw [rad] (default identity)."""
    motion: str = field(
        default="stationary", metadata=_key("the motion", choices=("stationary", "straight_line"))
    )
    """``stationary`` (jump to the target at t = 0) or ``straight_line``."""
    profile: str = field(
        default="minimum_jerk",
        metadata=_key("the path profile", choices=("minimum_jerk", "trapezoidal")),
    )
    """Time law of the straight line."""
    orientation: str = field(
        default="hold", metadata=_key("the orientation rule", choices=("hold", "slerp"))
    )
    """Hold the initial orientation along the line, or slerp to the target's."""
    start_time: float = field(default=0.0, metadata=_key("a time in s", nonnegative=True))
    """Start of the straight line [s]."""
    duration: float = field(default=10.0, metadata=_key("a duration in s", positive=True))
    """Duration of the straight line [s]."""


@dataclass(frozen=True)
class ControllerSpec:
    """``[controller]``: the law and its gains; which gains apply depends on the law."""

    law: str = field(metadata=_key("the control law", choices=tuple(LAWS)))
    """A name of :data:`gjmctl.sim.registry.LAWS`."""
    kL: float | None = field(default=None, metadata=_key("a positive number", positive=True))
    """Position stiffness k_L [N/m]."""
    kA: float | None = field(default=None, metadata=_key("a positive number", positive=True))
    """Orientation stiffness k_A [N·m]."""
    KL: Any = field(default=None, metadata=_key("a number, a diagonal or a matrix"))
    """Linear damping K_L [N·s/m] (scalar, diagonal list or matrix)."""
    KA: Any = field(default=None, metadata=_key("a number, a diagonal or a matrix"))
    """Angular damping K_A [N·m·s/rad] (scalar, diagonal list or matrix)."""
    eL_max: float | None = field(
        default=None, metadata=_key("a positive length in m", positive=True)
    )
    """Position error saturation e_Lmax [m], eq. (34)."""
    eA_max: float | None = field(default=None, metadata=_key("a positive number", positive=True))
    """Orientation error saturation e_Amax [-], eq. (35)."""
    alphaL: float | None = field(default=None, metadata=_key("a number ≥ 0", nonnegative=True))
    """Tracking law (38): linear gain-schedule exponent."""
    alphaA: float | None = field(default=None, metadata=_key("a number ≥ 0", nonnegative=True))
    """Tracking law (38): angular gain-schedule exponent."""
    gammaL: float | None = field(
        default=None, metadata=_key("a number in [0, 1)", nonnegative=True)
    )
    """Tracking law (38): linear gain-schedule floor."""
    gammaA: float | None = field(
        default=None, metadata=_key("a number in [0, 1)", nonnegative=True)
    )
    """Tracking law (38): angular gain-schedule floor."""
    damping: float | None = field(default=None, metadata=_key("a damping λ ≥ 0", nonnegative=True))
    """Inverse law: damped least-squares λ."""
    joint_damping: float | tuple[float, ...] | None = field(
        default=None,
        metadata=_key("a number ≥ 0 or one per joint, in N·m·s/rad", nonnegative=True),
    )
    """Transpose and tracking laws: joint damping D = diag(d_i) [N·m·s/rad] (§joint-damping)."""

    def gains(self) -> dict[str, Any]:
        """The keys given in the scenario other than ``law``, as keyword arguments of the law."""
        return {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if f.name != "law" and getattr(self, f.name) is not None
        }


@dataclass(frozen=True)
class SimulationSpec:
    """``[simulation]``: periods, length and the plant."""

    period: float = field(metadata=_key("the control period T in s", positive=True))
    """Control period T [s]."""
    duration: float = field(metadata=_key("the run length in s", positive=True))
    """Run length [s]."""
    plant: str = field(default="torque", metadata=_key("the plant", choices=tuple(PLANTS)))
    """A name of :data:`gjmctl.sim.registry.PLANTS`."""
    rate_period: float | None = field(
        default=None, metadata=_key("the servo period T1 in s", positive=True)
    )
    """Servo period T1 [s] of the velocity-servo plant (T/T1 a whole number)."""
    max_step: float | None = field(
        default=None, metadata=_key("the integrator's largest step in s", positive=True)
    )
    """Largest integrator step [s] (default T, or T1 with velocity servos)."""
    servo_time_constant: float = field(
        default=0.0, metadata=_key("a time constant in s (0 = ideal)", nonnegative=True)
    )
    """First-order servo time constant [s]; 0 is an ideal servo."""
    dense_samples: int = field(
        default=0,
        metadata=_key("instants recorded inside each period (0 = none)", nonnegative=True),
    )
    """θ and θ̇ recorded at this many instants inside each period (held-torque plant; 0: off)."""
    route: str = field(default="auto", metadata=_key("the loop's route", choices=ROUTES))
    """How each control period runs (:mod:`gjmctl.sim.compiled`): ``"auto"`` (one compiled
    call where the setup allows it), ``"python"`` (the loop's Python step) or ``"compiled"``
    (an error where the compiled period cannot apply, naming why)."""


@dataclass(frozen=True)
class CoopSpec:
    """``[coop]``: M robots holding a disc-shaped object (the robots are ``[robot]`` copies)."""

    robots: int = field(metadata=_key("the number of robots M", positive=True))
    """Number of robots M."""
    object_diameter: float = field(metadata=_key("the disc diameter in m", positive=True))
    """Disc diameter [m]."""
    object_mass: float = field(metadata=_key("the object mass in kg", positive=True))
    """Object mass [kg]."""
    object_izz: float = field(metadata=_key("the object Izz in kg·m²", positive=True))
    """Object moment of inertia about its axis [kg·m²]."""
    models: tuple[str, ...] | None = field(
        default=None, metadata=_key("one bundled model name or URDF path per robot")
    )
    """Robot h's model (default: copies of ``[robot] model``, whose task rows all use)."""
    object_thickness: float = field(
        default=0.1, metadata=_key("the disc thickness in m", positive=True)
    )
    """Disc thickness [m]."""
    object_position: tuple[float, ...] | None = field(
        default=None, metadata=_key("the object CoM position [x, y, z] in m", size=3)
    )
    """Object CoM start position [m]."""
    object_rpy: tuple[float, ...] | None = field(
        default=None, metadata=_key("the object roll, pitch, yaw in rad", size=3)
    )
    """Object start orientation [rad]."""
    grasp_angles: tuple[float, ...] | None = field(
        default=None, metadata=_key("one rim angle per robot in rad")
    )
    """Robot h grasps the rim at angle ``grasp_angles[h]`` [rad] (default 2πh/M)."""
    shares: tuple[Any, ...] | None = field(
        default=None, metadata=_key("one share A_h per robot (numbers summing to 1)")
    )
    """Shares A_h of the object (default 1/M each)."""
    thetas: tuple[tuple[float, ...], ...] | None = field(
        default=None, metadata=_key("one list of joint angles per robot in rad")
    )
    """Start angles of each robot [rad] (default ``[initial] theta``)."""
    damping: str = field(
        default="gjm", metadata=_key("the damped twist", choices=("gjm", "measured"))
    )
    """Damp robot h's estimate Jʰθ̇ʰ (``gjm``) or the measured object twist."""
    faults: tuple[dict[str, Any], ...] = field(
        default=(), metadata=_key("inline tables {robot = h, time = t, mode = 'limp'}")
    )
    """Breakdowns ``{robot = h, time = t [s], mode = "limp" | "lock"}``."""
    reconfigure: str = field(
        default="none",
        metadata=_key("the team's answer to a detected breakdown", choices=RESPONSES),
    )
    """What the team does once a robot's joint-torque residual flags it
    (``gjmctl.coop.reconfigure``): ``"none"``, ``"shares"`` (its share to the healthy robots),
    ``"brakes"`` (its brakes lock its joints) or ``"both"``; torque plant only."""
    residual_threshold: float = field(
        default=1.0,
        metadata=_key("the joint-torque residual that flags a robot in N·m", positive=True),
    )
    """The joint-torque residual |commanded − measured| of one joint that counts [N·m]."""
    residual_periods: int = field(
        default=3, metadata=_key("the periods in a row the residual must exceed it", positive=True)
    )
    """A robot is flagged once its residual exceeded the threshold in this many periods in a row."""
    observer_time_constant: float | None = field(
        default=None, metadata=_key("the observer time constant Tf in s", positive=True)
    )
    """Disturbance observer (50) time constant T_f [s] (velocity servos; default 1)."""
    object_wrench: tuple[float, ...] | None = field(
        default=None, metadata=_key("an external wrench [F; τ] on the object in N, N·m", size=6)
    )
    """Constant external wrench on the object, world axes, about its CoM [N, N·m]."""


@dataclass(frozen=True)
class DigitalSpec:
    """``[digital]``: what a real digital controller adds — delay, sensor noise, limits.

    Every key is off by default; the controller sees only the corrupted
    measurements, the plant stays exact (:mod:`gjmctl.sim.digital`,
    §digital-effects). A per-joint key takes one number for every joint or
    one per joint (record order: robot 0's joints first).
    """

    delay: float = field(
        default=0.0, metadata=_key("a delay in control periods T (≥ 0)", nonnegative=True)
    )
    """Computation delay d [periods T]: the command computed at kT is applied from kT + dT."""
    seed: int = field(
        default=0, metadata=_key("the noise seed, a whole number ≥ 0", nonnegative=True)
    )
    """Seed of the measurement noise (a sweep point that does not set it keeps this one)."""
    theta_noise: float | tuple[float, ...] | None = field(
        default=None, metadata=_key("σ of θ in rad, ≥ 0, one or one per joint", nonnegative=True)
    )
    """Standard deviation of the joint-angle noise [rad]."""
    theta_dot_noise: float | tuple[float, ...] | None = field(
        default=None,
        metadata=_key("σ of θ̇ in rad/s, ≥ 0, one or one per joint", nonnegative=True),
    )
    """Standard deviation of the joint-rate noise [rad/s]."""
    base_pose_noise: tuple[float, ...] | None = field(
        default=None,
        metadata=_key("[σ position in m, σ orientation in rad]", size=2, nonnegative=True),
    )
    """Base pose noise: σ of each position axis [m] and of each rotation-vector axis [rad]."""
    base_twist_noise: tuple[float, ...] | None = field(
        default=None,
        metadata=_key("[σ linear in m/s, σ angular in rad/s]", size=2, nonnegative=True),
    )
    """Base twist noise (base frame): σ of each linear [m/s] and angular [rad/s] axis."""
    object_pose_noise: tuple[float, ...] | None = field(
        default=None,
        metadata=_key("[σ position in m, σ orientation in rad]", size=2, nonnegative=True),
    )
    """``[coop]``: object pose noise as each robot measures it, as ``base_pose_noise`` [m, rad]."""
    object_twist_noise: tuple[float, ...] | None = field(
        default=None,
        metadata=_key("[σ linear in m/s, σ angular in rad/s]", size=2, nonnegative=True),
    )
    """``[coop]``: object twist noise (world axes) as each robot measures it [m/s, rad/s]."""
    encoder_resolution: float | tuple[float, ...] | None = field(
        default=None,
        metadata=_key("an encoder step in rad, > 0, one or one per joint", positive=True),
    )
    """Encoder quantization step [rad]: the measured θ is a whole multiple of it."""
    torque_limit: float | tuple[float, ...] | None = field(
        default=None,
        metadata=_key("a torque limit in N·m, > 0, one or one per joint", positive=True),
    )
    """Torque saturation |τ_i| ≤ limit_i [N·m] of the applied torque (torque plant)."""
    rate_limit: float | tuple[float, ...] | None = field(
        default=None,
        metadata=_key("a rate limit in rad/s, > 0, one or one per joint", positive=True),
    )
    """Rate-command saturation |θ̇_d,i| ≤ limit_i [rad/s] (velocity servos)."""


@dataclass(frozen=True)
class DispersionSpec:
    """``[dispersion]``: the plant's inertias dispersed from the model's (the controller's stay).

    Every spread is 0 (off) by default and lies in [0, 1). Each value is drawn
    uniformly within its spread: a mass as m (1 + s u), each CoM coordinate as
    c + s ρ u (ρ = √(tr I_c / 2m), the body's RMS mass radius), each second
    moment of mass as σ (1 + s u), which keeps the inertia physically valid and
    its principal moments within ±s; u uniform in [−1, 1] (§dispersion,
    :mod:`gjmctl.dispersion`).
    """

    mass: float = field(default=0.0, metadata=_key("a relative spread in [0, 1)", nonnegative=True))
    """Relative spread of the arm bodies' masses [-]."""
    com: float = field(default=0.0, metadata=_key("a relative spread in [0, 1)", nonnegative=True))
    """Spread of the arm bodies' CoM coordinates, in RMS mass radii ρ [-]."""
    inertia: float = field(
        default=0.0, metadata=_key("a relative spread in [0, 1)", nonnegative=True)
    )
    """Relative spread of the arm bodies' second moments of mass (so of their inertias) [-]."""
    base_mass: float = field(
        default=0.0, metadata=_key("a relative spread in [0, 1)", nonnegative=True)
    )
    """Relative spread of the base's mass (fuel spent or left) [-]."""
    base_com: float = field(
        default=0.0, metadata=_key("a relative spread in [0, 1)", nonnegative=True)
    )
    """Spread of the base's CoM coordinates, in its RMS mass radius ρ [-]."""
    base_inertia: float = field(
        default=0.0, metadata=_key("a relative spread in [0, 1)", nonnegative=True)
    )
    """Relative spread of the base's second moments of mass [-]."""
    seed: int = field(default=0, metadata=_key("a seed, a whole number ≥ 0", nonnegative=True))
    """Seed of the draws (``numpy.random.default_rng``); one seed, one dispersed model."""


#: Section name -> its dataclass, in file order.
SECTIONS: dict[str, type] = {
    "robot": RobotSpec,
    "initial": InitialSpec,
    "target": TargetSpec,
    "controller": ControllerSpec,
    "simulation": SimulationSpec,
    "coop": CoopSpec,
    "digital": DigitalSpec,
    "dispersion": DispersionSpec,
}
#: Keys at the top level of a scenario file.
TOP_LEVEL = ("name", "description")
