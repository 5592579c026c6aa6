"""A robot's visual geometry when some of its mesh files are missing: the kinematic skeleton.

A record made on one machine may be drawn on another where the URDF's mesh
files (``package://…``, ``file://…``) are not found. :func:`visual_geometry`
then drops the visuals whose mesh Pinocchio cannot find, keeps every other
body (boxes, cylinders, meshes that are there) and adds the robot's skeleton:
a thin cylinder from each joint origin to its children's (and to the
controlled frame and fixed frames), and a small sphere at each joint origin,
placed on the joints of the model, so that playback animates it and the
motion figures outline it like any body. It returns the mesh names it left
out, for one warning that names them.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Callable

import coal
import numpy as np
import pinocchio as pin

from gjmctl.robot import Robot

#: RGBA colour of the skeleton's links and joints.
SKELETON_COLOR = np.array([0.25, 0.27, 0.32, 1.0])
#: Pinocchio's message for a mesh it cannot find: the mesh name is its group.
_NOT_FOUND = re.compile(r"Mesh (.+?) could not be found")
#: Most meshes left out before giving up (a URDF rarely has more visuals).
_MOST_MISSING = 10_000


def visual_geometry(
    robot: Robot, urdf: str, build: Callable[[str], pin.GeometryModel]
) -> tuple[pin.GeometryModel, list[str]]:
    """The visual geometry of ``urdf``; with missing meshes, the rest and the skeleton.

    Args:
        robot: The robot model built from ``urdf``.
        urdf: The URDF text.
        build: Builds a geometry model from URDF text (Pinocchio's
            ``buildGeomFromUrdfString`` with the record's package folders).

    Returns:
        The geometry model, and the names of the meshes that were not found
        (empty when every mesh was: then no skeleton is added).

    Raises:
        ValueError, RuntimeError: Pinocchio's errors other than a missing mesh
            (an unreadable mesh file, say).
    """
    missing: list[str] = []
    text = urdf
    while True:
        try:
            visual = build(text)
            break
        except (ValueError, RuntimeError) as exc:
            found = _NOT_FOUND.search(str(exc))
            if found is None or len(missing) >= _MOST_MISSING:
                raise
            name = found.group(1)
            stripped = without_mesh(text, name)
            if stripped == text:  # Pinocchio names a mesh this URDF's visuals do not hold
                raise
            missing.append(name)
            text = stripped
    if missing:
        add_skeleton(robot, visual)
    return visual, missing


def without_mesh(urdf: str, name: str) -> str:
    """The URDF text without the ``<visual>`` elements whose mesh file is ``name``."""
    root = ET.fromstring(urdf)
    removed = False
    for link in root.iter("link"):
        for visual in list(link.findall("visual")):
            mesh = visual.find("geometry/mesh")
            if mesh is not None and mesh.get("filename", "") == name:
                link.remove(visual)
                removed = True
    return ET.tostring(root, encoding="unicode") if removed else urdf


def add_skeleton(robot: Robot, visual: pin.GeometryModel) -> None:
    """Add the kinematic skeleton of ``robot`` to ``visual`` (module doc)."""
    model = robot.model
    segments = skeleton_segments(robot)
    length = sum(float(np.linalg.norm(offset)) for _, offset in segments)
    radius = float(np.clip(0.012 * length, 0.005, 0.08))
    for index, (joint, offset) in enumerate(segments):
        span = float(np.linalg.norm(offset))
        rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), offset / span)
        placement = pin.SE3(rotation.matrix(), 0.5 * offset)
        _add(visual, f"skeleton_link_{index}", joint, placement, coal.Cylinder(radius, span))
    for joint in range(1, model.njoints):
        _add(visual, f"skeleton_joint_{joint}", joint, pin.SE3.Identity(), coal.Sphere(2 * radius))


def skeleton_segments(robot: Robot) -> list[tuple[int, np.ndarray]]:
    """The skeleton's links: (joint, offset in its frame [m]) to each child joint and frame.

    A frame (the controlled one, a fixed joint's) adds a link from its joint's
    origin unless it sits there.
    """
    model = robot.model
    segments = []
    for joint in range(2, model.njoints):
        segments.append((model.parents[joint], model.jointPlacements[joint].translation.copy()))
    for index, frame in enumerate(model.frames):
        if index != robot.frame_id and frame.type != pin.FrameType.FIXED_JOINT:
            continue
        segments.append((frame.parentJoint, frame.placement.translation.copy()))
    unique: dict[tuple, tuple[int, np.ndarray]] = {}
    for joint, offset in segments:
        if joint >= 1 and np.linalg.norm(offset) > 1e-9:
            unique.setdefault((joint, *np.round(offset, 9)), (joint, offset))
    return list(unique.values())


def _add(
    visual: pin.GeometryModel, name: str, joint: int, placement: pin.SE3, shape: object
) -> None:
    body = pin.GeometryObject(name, joint, placement, shape)
    body.meshColor = SKELETON_COLOR.copy()
    visual.addGeometryObject(body)
