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

from gjmctl.integrator import DEFAULT_TOLERANCE
from gjmctl.sim.capture_section import CaptureSpec
from gjmctl.sim.conservation import DEFAULT_DRIFT
from gjmctl.sim.effect_sections import DigitalSpec, DispersionSpec
from gjmctl.sim.registry import LAWS, PLANTS, ROUTES
from gjmctl.sim.section_key import key

#: ``[coop] reconfigure``: what a team does once it has detected a breakdown.
RESPONSES = ("none", "shares", "brakes", "both")


@dataclass(frozen=True)
class RobotSpec:
    """``[robot]``: a URDF model, or an example-robot-data arm mounted on a satellite body."""

    model: str | None = field(default=None, metadata=key("a bundled model name or URDF path"))
    """Bundled model name or URDF path (relative to the scenario file)."""
    arm: str | None = field(default=None, metadata=key("an example-robot-data arm name"))
    """Arm to mount on a box-shaped base (instead of ``model``)."""
    frame: str | None = field(default=None, metadata=key("a frame name"))
    """Controlled frame (default: the model's end effector)."""
    task: str | None = field(default=None, metadata=key("the task", choices=("spatial", "planar")))
    """``"spatial"`` (6 task rows) or ``"planar"`` (x, y and the yaw); default: the bundled
    model's, else spatial."""
    package_dirs: tuple[str, ...] | None = field(
        default=None, metadata=key("a list of folders holding mesh packages")
    )
    """Folders that ``package://`` meshes resolve against (relative to the scenario file;
    :mod:`gjmctl.meshes`)."""
    base_mass: float | None = field(default=None, metadata=key("a mass in kg", positive=True))
    """Mounted arm's base mass [kg] (default 2000)."""
    base_inertia: tuple[float, ...] | None = field(
        default=None, metadata=key("three principal moments in kg·m²", size=3, positive=True)
    )
    """Mounted arm's base principal moments [kg·m²] (default 1933, 1936, 2537)."""
    base_size: tuple[float, ...] | None = field(
        default=None, metadata=key("three box edges in m", size=3, positive=True)
    )
    """Mounted arm's base box edges [m] (default 3.5 each)."""


@dataclass(frozen=True)
class InitialSpec:
    """``[initial]``: the start state (zero total momentum)."""

    theta: tuple[float, ...] = field(metadata=key("a list of joint angles in rad"))
    """Joint angles θ(0) [rad]."""
    theta_dot: tuple[float, ...] | None = field(
        default=None, metadata=key("a list of joint rates in rad/s")
    )
    """Joint rates θ̇(0) [rad/s] (default 0)."""
    base_position: tuple[float, ...] | None = field(
        default=None, metadata=key("a position [x, y, z] in m", size=3)
    )
    """Base position [m] (default the origin)."""
    base_rpy: tuple[float, ...] | None = field(
        default=None, metadata=key("roll, pitch, yaw in rad", size=3)
    )
    """Base roll, pitch, yaw [rad] (default identity)."""


@dataclass(frozen=True)
class TargetSpec:
    """``[target]``: a pose (or the frame pose at angles ``theta``), reached or tracked."""

    theta: tuple[float, ...] | None = field(
        default=None, metadata=key("joint angles in rad whose frame pose is the target")
    )
    """Joint angles whose controlled-frame pose (base at its initial pose) is the target."""
    position: tuple[float, ...] | None = field(
        default=None, metadata=key("a position [x, y, z] in m", size=3)
    )
    """Target position p_T [m]."""
    rpy: tuple[float, ...] | None = field(
        default=None, metadata=key("roll, pitch, yaw in rad", size=3)
    )
    """Target orientation as roll, pitch, yaw [rad] (default identity)."""
    motion: str = field(
        default="stationary",
        metadata=key("the motion", choices=("stationary", "straight_line", "grasp", "cage")),
    )
    """``stationary`` (jump to the target at t = 0), ``straight_line``, ``grasp``: after a
    capture's approach (``[approach]``), hold the hand's pose at the grasp, carried at the
    centre of mass's velocity, or ``cage``: close two hands on the target (``[capture]``);
    neither of the last two takes ``theta`` or ``position``."""
    profile: str = field(
        default="minimum_jerk",
        metadata=key("the path profile", choices=("minimum_jerk", "trapezoidal")),
    )
    """Time law of the straight line."""
    orientation: str = field(
        default="hold", metadata=key("the orientation rule", choices=("hold", "slerp"))
    )
    """Hold the initial orientation along the line, or slerp to the target's."""
    start_time: float = field(default=0.0, metadata=key("a time in s", nonnegative=True))
    """Start of the straight line [s]."""
    duration: float = field(default=10.0, metadata=key("a duration in s", positive=True))
    """Duration of the straight line [s]."""


@dataclass(frozen=True)
class ControllerSpec:
    """``[controller]``: the law and its gains; which gains apply depends on the law."""

    law: str = field(metadata=key("the control law", choices=tuple(LAWS)))
    """A name of :data:`gjmctl.sim.registry.LAWS`."""
    kL: float | None = field(default=None, metadata=key("a positive number", positive=True))
    """Position stiffness k_L [N/m]."""
    kA: float | None = field(default=None, metadata=key("a positive number", positive=True))
    """Orientation stiffness k_A [N·m]."""
    KL: Any = field(default=None, metadata=key("a number, a diagonal or a matrix"))
    """Linear damping K_L [N·s/m] (scalar, diagonal list or matrix)."""
    KA: Any = field(default=None, metadata=key("a number, a diagonal or a matrix"))
    """Angular damping K_A [N·m·s/rad] (scalar, diagonal list or matrix)."""
    eL_max: float | None = field(
        default=None, metadata=key("a positive length in m", positive=True)
    )
    """Position error saturation e_Lmax [m], eq. (34)."""
    eA_max: float | None = field(default=None, metadata=key("a positive number", positive=True))
    """Orientation error saturation e_Amax [-], eq. (35)."""
    alphaL: float | None = field(default=None, metadata=key("a number ≥ 0", nonnegative=True))
    """Tracking law (38): linear gain-schedule exponent."""
    alphaA: float | None = field(default=None, metadata=key("a number ≥ 0", nonnegative=True))
    """Tracking law (38): angular gain-schedule exponent."""
    gammaL: float | None = field(default=None, metadata=key("a number in [0, 1)", nonnegative=True))
    """Tracking law (38): linear gain-schedule floor."""
    gammaA: float | None = field(default=None, metadata=key("a number in [0, 1)", nonnegative=True))
    """Tracking law (38): angular gain-schedule floor."""
    damping: float | None = field(default=None, metadata=key("a damping λ ≥ 0", nonnegative=True))
    """Inverse law: damped least-squares λ."""
    joint_damping: float | tuple[float, ...] | None = field(
        default=None,
        metadata=key("a number ≥ 0 or one per joint, in N·m·s/rad", nonnegative=True),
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
class ApproachSpec(ControllerSpec):
    """``[approach]``: the law and gains the hand closes on a capture's target with.

    Its target is the grasp frame on the target's predicted motion (docs/theory.md#approach);
    ``[controller]`` is the law after the grasp.
    """


@dataclass(frozen=True)
class SimulationSpec:
    """``[simulation]``: periods, length and the plant."""

    period: float = field(metadata=key("the control period T in s", positive=True))
    """Control period T [s]."""
    duration: float = field(metadata=key("the run length in s", positive=True))
    """Run length [s]."""
    plant: str = field(default="torque", metadata=key("the plant", choices=tuple(PLANTS)))
    """A name of :data:`gjmctl.sim.registry.PLANTS`."""
    rate_period: float | None = field(
        default=None, metadata=key("the servo period T1 in s", positive=True)
    )
    """Servo period T1 [s] of the velocity-servo plant (T/T1 a whole number)."""
    max_step: float | None = field(
        default=None, metadata=key("the integrator's largest step in s", positive=True)
    )
    """Largest integrator step [s] (default T, or T1 with velocity servos): the fixed step's
    bound, the error-controlled steps' ceiling."""
    integrator: str = field(
        default="adaptive",
        metadata=key("the plant's step rule", choices=("adaptive", "fixed")),
    )
    """``"adaptive"``: error-controlled RK4 steps inside each hold interval, to ``tolerance``;
    ``"fixed"``: each hold interval split into equal steps no longer than ``max_step``
    (docs/theory.md#step-control)."""
    tolerance: float = field(
        default=DEFAULT_TOLERANCE,
        metadata=key("a local error bound per step, in m, rad, m/s, rad/s", positive=True),
    )
    """Bound on each coordinate's local error estimate per plant step (``"adaptive"``)
    [m, rad, m/s, rad/s; kg·m/s, kg·m²/s for a cooperative servo plant's momentum]."""
    momentum_drift: float = field(
        default=DEFAULT_DRIFT,
        metadata=key("a drift bound relative to the run's own scale", positive=True),
    )
    """A run stops as failed when its momentum, or the energy identity of a held-torque plant,
    drifts by more than this times the run's own scale (docs/theory.md#conservation-monitor)
    [-]."""
    servo: str = field(
        default="kinematic",
        metadata=key("the velocity servos' model", choices=("kinematic", "torque")),
    )
    """Velocity servos: ``"kinematic"`` (θ̇ follows the command, ideal or first order, no
    torque behind it) or ``"torque"`` (digital drives on the full dynamics, their torque
    limited and recorded; docs/theory.md#torque-servo-plant)."""
    servo_time_constant: float = field(
        default=0.0, metadata=key("a time constant in s (0 = ideal)", nonnegative=True)
    )
    """Servo time constant [s]: first order; 0 is an ideal kinematic servo, and T1/3 for
    ``servo = "torque"``."""
    servo_torque_limit: float | tuple[float, ...] | None = field(
        default=None,
        metadata=key("a torque in N·m, or one per joint", positive=True),
    )
    """Torque servos: each drive's largest torque [N·m]; default the URDF's effort limits."""
    servo_sample_period: float | None = field(
        default=None, metadata=key("the drives' sample period in s", positive=True)
    )
    """Torque servos: the drives' sample period T_s [s]; default a quarter of their time
    constant."""
    dense_samples: int = field(
        default=0,
        metadata=key("instants recorded inside each period (0 = none)", nonnegative=True),
    )
    """θ and θ̇ recorded at this many instants inside each period (held-torque plant; 0: off)."""
    route: str = field(default="auto", metadata=key("the loop's route", choices=ROUTES))
    """How each control period runs (:mod:`gjmctl.sim.compiled`): ``"auto"`` (one compiled
    call where the setup allows it), ``"python"`` (the loop's Python step) or ``"compiled"``
    (an error where the compiled period cannot apply, naming why)."""


@dataclass(frozen=True)
class CoopSpec:
    """``[coop]``: M robots holding one object: a disc, a cylinder or a box."""

    robots: int = field(metadata=key("the number of robots M", positive=True))
    """Number of robots M."""
    object_mass: float | None = field(
        default=None, metadata=key("the object mass in kg", positive=True)
    )
    """Object mass [kg] (not with ``object_shape = "urdf"``, whose URDF gives it)."""
    object_shape: str = field(
        default="disc",
        metadata=key("the object's shape", choices=("disc", "cylinder", "box", "urdf")),
    )
    """``disc`` (the paper's: diameter, thickness and Izz given), ``cylinder`` (uniform:
    diameter and thickness, its length), ``box`` (uniform: ``object_size``) or ``urdf``
    (``object_urdf``: its mass, inertia and box or cylinder)."""
    object_urdf: str | None = field(
        default=None, metadata=key("a one-link URDF file of the object")
    )
    """The object from a one-link URDF, read as a capture's ``[capture] urdf`` target is: its
    mass and inertia (not necessarily uniform), one box or cylinder ``<collision>`` centred
    on its centre of mass, grasped at the box's faces or the cylinder's rim; relative to the
    scenario's folder."""
    object_diameter: float | None = field(
        default=None, metadata=key("the disc's or cylinder's diameter in m", positive=True)
    )
    """Disc or cylinder diameter [m]."""
    object_izz: float | None = field(
        default=None, metadata=key("the disc's Izz in kg·m²", positive=True)
    )
    """The disc's moment of inertia about its axis [kg·m²]."""
    object_size: tuple[float, ...] | None = field(
        default=None, metadata=key("the box's edges [x, y, z] in m", size=3, positive=True)
    )
    """The box's edges along the object axes [m]."""
    grasp_faces: tuple[str, ...] | None = field(
        default=None, metadata=key("one box face per robot: +x, -x, +y, -y, +z or -z")
    )
    """Robot h grasps the centre of the box's face ``grasp_faces[h]`` (default +x, -x, +y,
    -y, … in turn)."""
    models: tuple[str, ...] | None = field(
        default=None, metadata=key("one bundled model name or URDF path per robot")
    )
    """Robot h's model (default: copies of ``[robot] model``, whose task rows all use)."""
    object_thickness: float = field(
        default=0.1, metadata=key("the disc's thickness, the cylinder's length in m", positive=True)
    )
    """Disc thickness, cylinder length [m]."""
    object_position: tuple[float, ...] | None = field(
        default=None, metadata=key("the object CoM position [x, y, z] in m", size=3)
    )
    """Object CoM start position [m]."""
    object_rpy: tuple[float, ...] | None = field(
        default=None, metadata=key("the object roll, pitch, yaw in rad", size=3)
    )
    """Object start orientation [rad]."""
    object_velocity: tuple[float, ...] | None = field(
        default=None, metadata=key("the object's centre velocity [x, y, z] in m/s", size=3)
    )
    """The object's velocity when the team's grasp closes on it at t = 0, the robots at rest
    (``gjmctl.coop.closure``: a plastic closure; default at rest, zero momentum)."""
    object_spin: tuple[float, ...] | None = field(
        default=None, metadata=key("the object's angular velocity [x, y, z] in rad/s", size=3)
    )
    """The object's tumble when the team's grasp closes on it at t = 0 [rad/s]."""
    grasp_angles: tuple[float, ...] | None = field(
        default=None, metadata=key("one rim angle per robot in rad")
    )
    """Robot h grasps the rim at angle ``grasp_angles[h]`` [rad] (default 2πh/M)."""
    shares: tuple[Any, ...] | None = field(
        default=None, metadata=key("one share A_h per robot (numbers summing to 1)")
    )
    """Shares A_h of the object (default 1/M each)."""
    thetas: tuple[tuple[float, ...], ...] | None = field(
        default=None, metadata=key("one list of joint angles per robot in rad")
    )
    """Start angles of each robot [rad] (default ``[initial] theta``)."""
    damping: str = field(
        default="gjm", metadata=key("the damped twist", choices=("gjm", "measured"))
    )
    """Damp robot h's estimate Jʰθ̇ʰ (``gjm``) or the measured object twist."""
    faults: tuple[dict[str, Any], ...] = field(
        default=(), metadata=key("inline tables {robot = h, time = t, mode = 'limp'}")
    )
    """Breakdowns ``{robot = h, time = t [s], mode = "limp" | "lock"}``."""
    reconfigure: str = field(
        default="none",
        metadata=key("the team's answer to a detected breakdown", choices=RESPONSES),
    )
    """What the team does once a robot's joint-torque residual flags it
    (``gjmctl.coop.reconfigure``): ``"none"``, ``"shares"`` (its share to the healthy robots),
    ``"brakes"`` (its brakes lock its joints) or ``"both"``; torque plant only."""
    residual_threshold: float = field(
        default=1.0,
        metadata=key("the joint-torque residual that flags a robot in N·m", positive=True),
    )
    """The joint-torque residual |commanded − measured| of one joint that counts [N·m]."""
    residual_periods: int = field(
        default=3, metadata=key("the periods in a row the residual must exceed it", positive=True)
    )
    """A robot is flagged once its residual exceeded the threshold in this many periods in a row."""
    observer_time_constant: float | None = field(
        default=None, metadata=key("the observer time constant Tf in s", positive=True)
    )
    """Disturbance observer (50) time constant T_f [s] (velocity servos; default 1)."""
    object_wrench: tuple[float, ...] | None = field(
        default=None, metadata=key("an external wrench [F; τ] on the object in N, N·m", size=6)
    )
    """Constant external wrench on the object, world axes, about its CoM [N, N·m]."""


#: Section name -> its dataclass, in file order.
SECTIONS: dict[str, type] = {
    "robot": RobotSpec,
    "initial": InitialSpec,
    "target": TargetSpec,
    "controller": ControllerSpec,
    "simulation": SimulationSpec,
    "coop": CoopSpec,
    "capture": CaptureSpec,
    "approach": ApproachSpec,
    "digital": DigitalSpec,
    "dispersion": DispersionSpec,
}
#: Keys at the top level of a scenario file.


TOP_LEVEL = ("name", "description")
