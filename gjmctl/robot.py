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
import xml.etree.ElementTree as ET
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
from gjmctl.exceptions import ModelError, ModelFileError, StateError, UnknownNameError
from gjmctl.file_io import read_text
from gjmctl.pose import Pose
from gjmctl.state_checks import finite_energy, finite_vector, real_vector, unit_quaternion
from gjmctl.urdf_structure import check_conditioning, check_structure, quiet_stderr

TASK_ROWS = {"spatial": SPATIAL_ROWS, "planar": PLANAR_ROWS}
_IDENTITY_XYZQUAT = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
_UNBOUNDED = "1e9"  # [rad] limit given to continuous joints turned revolute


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
        robot_element = _parse_xml(urdf_xml, source)
        check_structure(robot_element, source)  # before Pinocchio's parser sees it
        self.name = name
        self.source = source
        self.task = task
        self.rows = TASK_ROWS[task]
        self.urdf_xml = urdf_xml
        self.urdf_sha256 = file_sha256(urdf_xml)
        self.package_dirs = package_dirs
        self.base_link = _root_link(robot_element, source)
        self.model = _build_model(robot_element, source)
        self.model.gravity.setZero()
        self.data = self.model.createData()
        self.n = self.model.nv - 6
        self.joint_names = tuple(self.model.names[2:])
        self._per_joint = f" (one per arm joint of {name})"  # for length errors
        _check_base(self.model, self.base_link, source)
        check_conditioning(self.model, source)
        frame = frame if frame is not None else _default_frame(robot_element, source)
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


def load_robot(source: str | Path, frame: str | None = None, task: str | None = None) -> Robot:
    """Load a free-floating robot from a bundled name or a URDF file.

    Args:
        source: A bundled model name (``sixdof``, ``planar3``, ``planar3_arm``)
            or the path of a URDF file whose root link is the base.
        frame: The controlled frame; default: the bundled model's, or the
            URDF's only leaf link.
        task: ``"spatial"`` or ``"planar"``; default: the bundled model's, or
            spatial.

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
    return Robot(urdf_xml, frame, task or "spatial", name, str(path))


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


def _parse_xml(urdf_xml: str, source: str) -> ET.Element:
    try:
        root = ET.fromstring(urdf_xml)
    except ET.ParseError as exc:
        raise ModelFileError(f"{source} is not well-formed XML: {exc}") from exc
    if root.tag != "robot":
        raise ModelFileError(f"{source} is not a URDF: root element <{root.tag}>, expected <robot>")
    return root


def _root_link(robot: ET.Element, source: str) -> str:
    children = {child.get("link") for child in robot.iterfind("joint/child")}
    roots = [
        link.get("name") for link in robot.iterfind("link") if link.get("name") not in children
    ]
    if len(roots) != 1:
        raise ModelError(f"{source} must have exactly one root link (the base), found {roots}")
    return roots[0]


def _default_frame(robot: ET.Element, source: str) -> str:
    parents = {parent.get("link") for parent in robot.iterfind("joint/parent")}
    leaves = [
        link.get("name") for link in robot.iterfind("link") if link.get("name") not in parents
    ]
    if len(leaves) != 1:
        raise ModelError(
            f"{source} has several leaf links {sorted(leaves)}: choose the controlled frame "
            "with frame=NAME"
        )
    return leaves[0]


def _build_model(robot: ET.Element, source: str) -> pin.Model:
    """Build the Pinocchio model, giving the root link a free-flyer joint.

    Continuous joints become revolute joints with ±1e9 rad limits, so every
    arm joint has one configuration entry and θ = q[7:].
    """
    floating = [
        j.get("name") for j in robot.iterfind("joint") if j.get("type") in ("floating", "planar")
    ]
    if floating:
        raise ModelError(
            f"{source} already floats (joints {floating} are floating/planar); give the base as "
            "the root link with no floating joint: gjmctl adds the free-flyer root itself"
        )
    unsupported = [
        f"{j.get('name')} ({j.get('type')})"
        for j in robot.iterfind("joint")
        if j.get("type") not in ("revolute", "continuous", "fixed")
    ]
    if unsupported:
        raise ModelError(
            f"{source}: joints {unsupported} are not supported; arm joints must be revolute "
            "or continuous (or fixed)"
        )
    for joint in robot.iterfind("joint[@type='continuous']"):
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit", effort="1e6", velocity="1e3")
        limit.set("lower", "-" + _UNBOUNDED)
        limit.set("upper", _UNBOUNDED)
    try:
        with quiet_stderr() as printed:  # the parser's own lines go into the message
            return pin.buildModelFromXML(
                ET.tostring(robot, encoding="unicode"), pin.JointModelFreeFlyer()
            )
    except (RuntimeError, ValueError) as exc:
        said = f" ({'; '.join(printed)})" if printed else ""
        raise ModelFileError(f"Pinocchio cannot build a model from {source}: {exc}{said}") from exc


def _check_base(model: pin.Model, base_link: str, source: str) -> None:
    inertia = model.inertias[1]
    if not inertia.mass > 0.0:
        raise ModelError(
            f"{source}: the base link {base_link!r} (with the links fixed to it) has mass "
            f"{inertia.mass} kg; a free-floating base needs a positive <mass>"
        )
    if np.linalg.eigvalsh(inertia.inertia).min() <= 0.0:
        raise ModelError(
            f"{source}: the base link {base_link!r} has a singular rotational inertia "
            f"{np.diag(inertia.inertia)} kg·m²; give it a positive definite <inertia>"
        )
