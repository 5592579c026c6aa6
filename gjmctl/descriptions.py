"""Robot descriptions: bundled URDFs, example-robot-data arms, arms mounted on a base.

Three free-floating robots ship with gjmctl (``models/urdf/``, see
``docs/models.md`` for every modelling choice):

* ``sixdof`` — robot A of the paper (Table 1, Fig. 2), spatial task;
* ``planar3`` — robot B (Fig. 4) holding a 4.0 m, 100 kg disc, controlled at
  the disc centre (frame ``poi``), planar task;
* ``planar3_arm`` — robot B without the disc, controlled at its hand.

Any fixed-base arm that example-robot-data ships in :data:`ARMS` can be put on
a satellite body with :func:`mounted_arm_urdf`; the result is plain URDF text,
so every robot gjmctl handles is described by one URDF (and one hash).
"""

from __future__ import annotations

import hashlib
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from gjmctl.exceptions import ModelError, ModelFileError, UnknownNameError
from gjmctl.pose import Pose


@dataclass(frozen=True)
class BundledModel:
    """A URDF shipped with gjmctl.

    Attributes:
        file: File name in the bundled URDF folder.
        frame: Controlled frame (end-effector or point of interest).
        task: ``"spatial"`` (6 task rows) or ``"planar"`` (v_x, v_y, ω_z).
    """

    file: str
    frame: str
    task: str


BUNDLED_MODELS: dict[str, BundledModel] = {
    "sixdof": BundledModel("sixdof.urdf", "end_effector", "spatial"),
    "sixdof_hand": BundledModel("sixdof_hand.urdf", "end_effector", "spatial"),
    "sixdof_gripper": BundledModel("sixdof_gripper.urdf", "end_effector", "spatial"),
    "planar3": BundledModel("planar3.urdf", "poi", "planar"),
    "planar3_arm": BundledModel("planar3_arm.urdf", "hand", "planar"),
    "dualarm": BundledModel("dualarm.urdf", "left_hand", "spatial"),
}


@dataclass(frozen=True)
class Arm:
    """A fixed-base arm shipped by example-robot-data.

    Attributes:
        urdf: Path of its URDF under example-robot-data's ``robots`` folder.
        tool_frame: The frame that becomes the controlled frame.
    """

    urdf: str
    tool_frame: str


ARMS: dict[str, Arm] = {
    "ur3": Arm("ur_description/urdf/ur3_robot.urdf", "tool0"),
    "ur5": Arm("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": Arm("ur_description/urdf/ur10_robot.urdf", "tool0"),
    "panda": Arm("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "kinova": Arm("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
    "z1": Arm("z1_description/urdf/z1.urdf", "gripperStator"),
}


@dataclass(frozen=True)
class BaseBody:
    """The satellite body an arm is mounted on: a uniform-looking box.

    Attributes:
        mass: Mass [kg], positive.
        inertia: Principal moments (Ixx, Iyy, Izz) about the CoM, or a full
            3×3 tensor in the base frame [kg·m²]; positive definite.
        size: Box edge lengths, used for drawing only [m].
        color: RGBA colour of the drawn box, each in [0, 1].
    """

    mass: float
    inertia: tuple[float, float, float] | np.ndarray
    size: tuple[float, float, float] = (1.0, 1.0, 1.0)
    color: tuple[float, float, float, float] = (0.75, 0.65, 0.3, 1.0)

    def __post_init__(self) -> None:
        mass = self.mass
        if isinstance(mass, bool) or not isinstance(mass, int | float | np.number):
            raise ModelError(f"BaseBody.mass must be a number of kg, got {mass!r:.60}")
        if not np.isfinite(mass) or mass <= 0.0:
            raise ModelError(f"BaseBody.mass must be a positive number of kg, got {mass!r}")
        _real_array(self.inertia, "inertia", ((3,), (3, 3)), "3 moments or a 3×3 tensor")
        tensor = self.inertia_tensor
        if not np.allclose(tensor, tensor.T) or np.linalg.eigvalsh(tensor).min() <= 0.0:
            raise ModelError(
                f"BaseBody.inertia must be positive definite [kg·m²], got {self.inertia!r:.80}"
            )
        size = _real_array(self.size, "size", ((3,),), "3 box edges in m")
        if not (size > 0.0).all():
            raise ModelError(f"BaseBody.size must be 3 positive edges in m, got {self.size!r:.80}")
        color = _real_array(self.color, "color", ((4,),), "RGBA, 4 numbers in [0, 1]")
        if not ((color >= 0.0) & (color <= 1.0)).all():
            raise ModelError(f"BaseBody.color must be RGBA in [0, 1], got {self.color!r:.80}")

    @property
    def inertia_tensor(self) -> np.ndarray:
        """The rotational inertia about the CoM as a 3×3 matrix [kg·m²]."""
        inertia = np.asarray(self.inertia, dtype=float)
        return np.diag(inertia) if inertia.shape == (3,) else inertia


def _real_array(
    value: object, name: str, shapes: tuple[tuple[int, ...], ...], expected: str
) -> np.ndarray:
    """``value`` as a finite float array of one of ``shapes``, else a :class:`ModelError`."""
    try:
        array = np.asarray(value)
    except (ValueError, TypeError):
        array = np.asarray(None)
    if array.dtype.kind not in "iuf" or array.shape not in shapes or not np.isfinite(array).all():
        raise ModelError(f"BaseBody.{name} must be {expected}, got {value!r:.80}")
    return array.astype(float)


def bundled_dir(kind: str) -> Path:
    """Folder of bundled files: ``"urdf"`` or ``"scenarios"``.

    In a source checkout (including an editable install) these are the
    repository's ``models/urdf`` and ``scenarios``; a regular install carries
    copies inside the package (``gjmctl/bundled/``).
    """
    source = {"urdf": "models/urdf", "scenarios": "scenarios"}[kind]
    in_checkout = Path(__file__).resolve().parent.parent / source
    if in_checkout.is_dir():
        return in_checkout
    from importlib.resources import files  # here: a checkout never needs it

    return Path(str(files("gjmctl").joinpath("bundled", kind)))


def bundled_urdf(name: str) -> Path:
    """Path of a bundled model's URDF.

    Raises:
        UnknownNameError: ``name`` is not bundled (the message lists those that are).
    """
    if name not in BUNDLED_MODELS:
        raise UnknownNameError("model", name, BUNDLED_MODELS)
    return bundled_dir("urdf") / BUNDLED_MODELS[name].file


def example_robot_data_dir() -> Path:
    """The ``share/example-robot-data/robots`` folder of the installed distribution.

    example-robot-data 6.x ships no Python module; its files are found through
    the installed distribution's file list.

    Raises:
        ModelFileError: example-robot-data is not installed or has no robots folder.
    """
    import importlib.metadata  # here: it loads email and csv, which a bundled model never needs

    try:
        distribution = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelFileError(
            "example-robot-data is not installed; `pip install example-robot-data` "
            "provides the arms that mount_arm uses"
        ) from exc
    for entry in distribution.files or ():
        parts = Path(str(entry)).parts
        if "example-robot-data" in parts and "robots" in parts:
            index = parts.index("robots")
            if parts[index - 1] == "example-robot-data":
                return Path(str(distribution.locate_file(Path(*parts[: index + 1]))))
    raise ModelFileError(
        "the installed example-robot-data has no share/example-robot-data/robots folder"
    )


def file_sha256(text: str) -> str:
    """SHA-256 hex digest of a model description's text (recorded with every run)."""
    return hashlib.sha256(text.encode()).hexdigest()


def mounted_arm_urdf(arm: str, base: BaseBody, mount: Pose | None = None) -> tuple[str, str]:
    """URDF text of an example-robot-data arm fixed on a satellite body.

    The new root link ``satellite_base`` carries the base body's inertia and a
    box visual; a fixed joint ``satellite_mount`` puts the arm's root link at
    ``mount`` in the base frame. Joints that do not move the tool frame (the
    grippers' fingers) are made fixed at zero, so the arm joints are exactly
    the chain from the base to the tool.

    Args:
        arm: A name from :data:`ARMS`.
        base: The satellite body.
        mount: Placement of the arm's root link in the base frame; default: on
            top of the box, centred.

    Returns:
        The URDF text and the arm's tool frame name.

    Raises:
        UnknownNameError: ``arm`` is not in :data:`ARMS` (the message lists them).
        ModelFileError: example-robot-data or the arm's URDF is missing.
    """
    if not isinstance(arm, str) or arm not in ARMS:
        raise UnknownNameError("arm", str(arm), ARMS, where="example-robot-data")
    if not isinstance(base, BaseBody):
        raise ModelError(f"the base must be a gjmctl.BaseBody, got {type(base).__name__}")
    if mount is not None and not isinstance(mount, Pose):
        raise ModelError(f"mount must be a gjmctl.Pose, got {type(mount).__name__}")
    spec = ARMS[arm]
    path = example_robot_data_dir() / spec.urdf
    if not path.is_file():
        raise ModelFileError(f"example-robot-data has no {spec.urdf} (looked for {path})")
    robot = ET.parse(path).getroot()
    child_joint = {joint.find("child").get("link"): joint for joint in robot.findall("joint")}
    links = [link.get("name") for link in robot.findall("link")]
    (root,) = [name for name in links if name not in child_joint]
    chain_link = spec.tool_frame
    on_chain = set()
    while chain_link in child_joint:
        joint = child_joint[chain_link]
        on_chain.add(joint.get("name"))
        chain_link = joint.find("parent").get("link")
    for joint in robot.findall("joint"):
        if joint.get("name") not in on_chain and joint.get("type") != "fixed":
            joint.set("type", "fixed")
    mount = mount if mount is not None else Pose(p=np.array([0.0, 0.0, base.size[2] / 2]))
    robot.set("name", f"{arm}_satellite")
    robot.insert(0, _base_link(base))
    robot.insert(1, _fixed_joint("satellite_mount", "satellite_base", root, mount))
    return ET.tostring(robot, encoding="unicode"), spec.tool_frame


def _vector(values: np.ndarray) -> str:
    return " ".join(repr(float(value)) for value in values)


def _base_link(base: BaseBody) -> ET.Element:
    link = ET.Element("link", name="satellite_base")
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(float(base.mass)))
    tensor = base.inertia_tensor
    names = {
        "ixx": (0, 0),
        "ixy": (0, 1),
        "ixz": (0, 2),
        "iyy": (1, 1),
        "iyz": (1, 2),
        "izz": (2, 2),
    }
    ET.SubElement(
        inertial, "inertia", {key: repr(float(tensor[i, j])) for key, (i, j) in names.items()}
    )
    visual = ET.SubElement(link, "visual")
    ET.SubElement(visual, "origin", xyz="0 0 0", rpy="0 0 0")
    geometry = ET.SubElement(visual, "geometry")
    ET.SubElement(geometry, "box", size=_vector(np.asarray(base.size)))
    material = ET.SubElement(visual, "material", name="satellite_gold")
    ET.SubElement(material, "color", rgba=_vector(np.asarray(base.color)))
    return link


def _fixed_joint(name: str, parent: str, child: str, placement: Pose) -> ET.Element:
    joint = ET.Element("joint", name=name, type="fixed")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    ET.SubElement(
        joint, "origin", xyz=_vector(placement.p), rpy=_vector(pin.rpy.matrixToRpy(placement.R))
    )
    return joint
