"""The robot model: a Pinocchio model with a free-flyer base, its arm and its controlled frame.

``load_robot`` and ``mount_arm`` are the two ways in. A :class:`Robot` knows
its base body (the URDF's root link, given a free-flyer joint), its arm joints
(every other joint, one revolute degree of freedom each), the controlled frame
and whether the task space is spatial (6 rows) or planar (v_x, v_y, ω_z).
Gravity is zero (assumption A3).
"""

from __future__ import annotations

import copy
import math
import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from gjmctl.descriptions import (
    BUNDLED_MODELS,
    BaseBody,
    bundled_urdf,
    example_robot_data_dir,
    file_sha256,
    mounted_arm_urdf,
)
from gjmctl.dynamics import PLANAR_ROWS, SPATIAL_ROWS, State
from gjmctl.dynamics_pass import DynamicsPass
from gjmctl.exceptions import ModelFileError, StateError, UnknownNameError
from gjmctl.file_io import read_text
from gjmctl.meshes import MeshWarning, describe_missing, missing_meshes, package_roots
from gjmctl.pose import Pose
from gjmctl.state_checks import finite_energy, finite_vector, real_vector, unit_quaternion
from gjmctl.urdf_model import build_model, check_base, default_frame, parse_xml, root_link
from gjmctl.urdf_structure import check_conditioning, check_structure

TASK_ROWS = {"spatial": SPATIAL_ROWS, "planar": PLANAR_ROWS}
_IDENTITY_XYZQUAT = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


class Robot:
    """A free-floating robot: uncontrolled base, revolute arm joints, one controlled frame.

    Args:
        urdf_xml: The URDF text the model was built from.
        frame: Name of the controlled frame.
        task: ``"spatial"`` or ``"planar"``.
        name: A short name for messages and records.
        source: Where the URDF came from (a path, a bundled name or ``arm:NAME``).
        package_dirs: Folders that ``package://`` mesh URIs resolve against.

    Threads: the model is only read, but every :class:`State` of this robot
    writes into its one ``data``, so two threads must not use states of one
    robot at the same time. Give each thread its own robot: :meth:`copy`
    (which shares the read-only model and makes new data).

    Attributes:
        model: The Pinocchio model (free flyer first, zero gravity).
        data: Scratch Pinocchio data, reused by every :class:`State` of this robot.
        n: Number of arm joints.
        joint_names: Names of the arm joints, in θ order.
        frame_id: Index of the controlled frame in ``model.frames``.
        rows: Task rows of a LOCAL_WORLD_ALIGNED twist.
        dynamics: Makes this robot's states (:class:`~gjmctl.dynamics_pass.DynamicsPass`:
            every quantity in one compiled call where ``gjmctl._native`` is built).
        urdf_sha256: Hash of ``urdf_xml`` (recorded with every run).
    """

    def __init__(
        self,
        urdf_xml: str,
        frame: str | None,
        task: str,
        name: str,
        source: str,
        package_dirs: tuple[str, ...] = (),
    ) -> None:
        if task not in TASK_ROWS:
            raise UnknownNameError("task", task, TASK_ROWS)
        robot_element = parse_xml(urdf_xml, source)
        check_structure(robot_element, source)  # before Pinocchio's parser sees it
        self.name = name
        self.source = source
        self.task = task
        self.rows = TASK_ROWS[task]
        self.urdf_xml = urdf_xml
        self.urdf_sha256 = file_sha256(urdf_xml)
        self.package_dirs = package_dirs
        self.base_link = root_link(robot_element, source)
        self.model = build_model(robot_element, source)
        self.model.gravity.setZero()
        self.data = self.model.createData()
        self.n = self.model.nv - 6
        self.joint_names = tuple(self.model.names[2:])
        self._per_joint = f" (one per arm joint of {name})"  # for length errors
        check_base(self.model, self.base_link, source)
        check_conditioning(self.model, source)
        frame = frame if frame is not None else default_frame(robot_element, source)
        self.frame_name = frame
        self.frame_id = _frame_index(self.model, frame, source)
        self.dynamics = DynamicsPass(self.model, self.data, self.frame_id, self.rows, repr(name))

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, n={self.n}, frame={self.frame_name!r}, task={self.task!r})"

    def copy(self) -> Robot:
        """The same robot with its own ``pin.Data``, for use in another thread.

        The model is shared: Pinocchio's algorithms only read it. The copy has
        its own :attr:`dynamics` too.
        """
        return self.with_model(self.model)

    def with_model(self, model: pin.Model) -> Robot:
        """The same robot (URDF, frame, task, names) on ``model``, with its own ``pin.Data``.

        ``model`` must have this robot's joints and frames; only its inertias
        may differ (a dispersed plant's, :mod:`gjmctl.dispersion`).
        """
        twin = copy.copy(self)
        twin.model = model
        twin.data = model.createData()
        twin.dynamics = DynamicsPass(model, twin.data, self.frame_id, self.rows, repr(self.name))
        return twin

    @property
    def total_mass(self) -> float:
        """Mass of the whole system [kg]."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    def configuration(self, theta: np.ndarray, base_pose: Pose | None = None) -> np.ndarray:
        """Pinocchio configuration q = [p_B, quat_B (x, y, z, w), θ].

        Args:
            theta: Joint angles, shape (n,) [rad].
            base_pose: Base placement in I; default: identity.

        Raises:
            StateError: ``theta`` has the wrong length, or ``theta`` or the
                base pose is not finite.
        """
        theta = real_vector(theta, self.n, "theta", self._per_joint)
        q = np.empty(self.model.nq)
        if base_pose is None:
            q[:7] = _IDENTITY_XYZQUAT
        elif not isinstance(base_pose, Pose):
            raise StateError(f"base_pose must be a gjmctl.Pose, got {type(base_pose).__name__}")
        else:
            q[:3] = base_pose.p
            q[3:7] = pin.Quaternion(base_pose.R).coeffs()
        q[7:] = theta
        if not all_finite(q):  # one check for θ and the pose
            finite_vector(theta, "theta")
            finite_vector(q[:7], "the base pose [p_B, quat_B]")
        return q

    def state(
        self,
        theta: np.ndarray,
        theta_dot: np.ndarray | None = None,
        base_pose: Pose | None = None,
    ) -> State:
        """The zero-momentum state with these joint angles and rates (eq. (2)).

        The base twist is the one that makes total momentum zero:
        ``v_B = −M_bb⁻¹ M_bj θ̇``.

        Args:
            theta: Joint angles, shape (n,) [rad].
            theta_dot: Joint rates, shape (n,) [rad/s]; default zero.
            base_pose: Base placement in I; default identity.

        Raises:
            StateError: A vector has the wrong length or is not finite.
        """
        q = self.configuration(theta, base_pose)
        rates = None if theta_dot is None else self._joint_vector(theta_dot, "theta_dot")
        return finite_energy(self.dynamics.state(q, theta_dot=rates), rates)

    def state_at(self, q: np.ndarray, theta_dot: np.ndarray | None = None) -> State:
        """The zero-momentum state at a full configuration ``q`` with joint rates ``theta_dot``.

        Raises:
            StateError: ``q`` or ``theta_dot`` has the wrong length or is not
                finite, or the base quaternion ``q[3:7]`` is not a unit one
                (:data:`gjmctl.state_checks.QUATERNION_TOLERANCE`).
        """
        q = unit_quaternion(_finite_vector(q, self.model.nq, "q"))
        rates = None if theta_dot is None else self._joint_vector(theta_dot, "theta_dot")
        return finite_energy(self.dynamics.state(q, theta_dot=rates), rates)

    def state_from_qv(self, q: np.ndarray, v: np.ndarray) -> State:
        """A state from a full Pinocchio configuration and velocity (momentum not imposed).

        Raises:
            StateError: ``q`` or ``v`` has the wrong length or is not finite,
                or the base quaternion ``q[3:7]`` is not a unit one
                (:data:`gjmctl.state_checks.QUATERNION_TOLERANCE`).
        """
        q = unit_quaternion(_finite_vector(q, self.model.nq, "q"))
        v = _finite_vector(v, self.model.nv, "v")
        return finite_energy(self.dynamics.state(q, v), v[6:])

    def gjm(self, state: State) -> np.ndarray:
        """The GJM J* at ``state`` (eq. (4)); shape (len(rows), n)."""
        return state.gjm

    def reduced_inertia(self, state: State) -> np.ndarray:
        """The reduced inertia H* at ``state`` (eq. (3)); shape (n, n) [kg·m²]."""
        return state.reduced_inertia

    def reduced_bias(self, state: State) -> np.ndarray:
        """The reduced bias c* = C* θ̇ at ``state`` (eq. (3)); shape (n,) [N·m]."""
        return state.reduced_bias

    def _joint_vector(self, values: np.ndarray, name: str) -> np.ndarray:
        return finite_vector(real_vector(values, self.n, name, self._per_joint), name)


def load_robot(
    source: str | Path,
    frame: str | None = None,
    task: str | None = None,
    package_dirs: Sequence[str | Path] = (),
) -> Robot:
    """Load a free-floating robot from a bundled name or a URDF file.

    Args:
        source: A bundled model name (``sixdof``, ``planar3``, ``planar3_arm``)
            or the path of a URDF file whose root link is the base.
        frame: The controlled frame; default: the bundled model's, or the
            URDF's only leaf link.
        task: ``"spatial"`` or ``"planar"``; default: the bundled model's, or
            spatial.
        package_dirs: Folders holding the packages of ``package://`` meshes (searched with
            those of :mod:`gjmctl.meshes`: ``GJMCTL_PACKAGE_PATH``, the URDF's folder and two
            above it). A mesh found nowhere is a :class:`~gjmctl.meshes.MeshWarning`.

    Raises:
        ModelFileError: The file is missing, unreadable or not valid URDF XML.
        ModelError: The URDF already floats, has a massless base or a joint
            gjmctl cannot use.
        UnknownNameError: Unknown bundled name or frame (the valid ones are listed).
    """
    text = str(source)
    if text in BUNDLED_MODELS:
        spec = BUNDLED_MODELS[text]
        path = bundled_urdf(text)
        frame = frame if frame is not None else spec.frame
        task = task if task is not None else spec.task
        name = text
    else:
        path = Path(text)
        if path.suffix.lower() != ".urdf" and not os.path.exists(path):  # False for a NUL
            raise UnknownNameError("model", text, BUNDLED_MODELS, where="the bundled models")
        name = path.stem
    urdf_xml = read_text(path, "robot description", ModelFileError, xml=True)
    roots = package_roots(path, package_dirs)
    robot = Robot(urdf_xml, frame, task or "spatial", name, str(path), roots)
    missing = missing_meshes(urdf_xml, roots)
    if missing:
        warnings.warn(describe_missing(name, missing), MeshWarning, stacklevel=2)
    return robot


def mount_arm(
    arm: str,
    base: BaseBody,
    mount: Pose | None = None,
    frame: str | None = None,
) -> Robot:
    """Put an example-robot-data arm on a satellite body and load it as a free-floating robot.

    Args:
        arm: An arm name: ``ur3``, ``ur5``, ``ur10``, ``panda``, ``kinova``, ``z1``.
        base: The satellite body (mass, inertia, size).
        mount: Placement of the arm's root link in the base frame; default:
            centred on the top face.
        frame: Controlled frame; default the arm's tool frame.

    Raises:
        UnknownNameError: The arm is not one of :data:`gjmctl.descriptions.ARMS`.
        ModelFileError: example-robot-data or the arm's URDF is missing.
    """
    urdf_xml, tool_frame = mounted_arm_urdf(arm, base, mount)
    package_dirs = (str(example_robot_data_dir().parent.parent),)
    return Robot(
        urdf_xml, frame or tool_frame, "spatial", f"{arm}_satellite", f"arm:{arm}", package_dirs
    )


def _frame_index(model: pin.Model, frame: str, source: str) -> int:
    """Index of the frame named ``frame``, preferring the link (BODY) when a joint shares it."""
    matches = [i for i, f in enumerate(model.frames) if f.name == frame]
    if not matches:
        names = {f.name for f in model.frames if f.name not in ("universe", "root_joint")}
        raise UnknownNameError("frame", frame, names, where=source)
    bodies = [i for i in matches if model.frames[i].type == pin.FrameType.BODY]
    index = (bodies or matches)[0]
    if model.frames[index].parentJoint == 0:
        names = {f.name for f in model.frames if f.parentJoint != 0 and f.name != "root_joint"}
        raise UnknownNameError(
            "frame", frame, names, where=f"{source} (it is the fixed inertial frame: J* ≡ 0)"
        )
    return index


def _finite_vector(values: np.ndarray, size: int, name: str) -> np.ndarray:
    return finite_vector(real_vector(values, size, name), name)


def all_finite(vector: np.ndarray) -> bool:
    """Whether a float vector holds no NaN or ±inf."""
    # Kept speed trick: np.isfinite(vector).all() would cost 15 % of a checked J* (bench_core).
    return all(map(math.isfinite, vector.tolist()))
