"""The Pinocchio model of a free-floating robot, built from its URDF's XML.

The base is the URDF's root link and gets a free-flyer joint; continuous joints become
revolute joints with ±1e9 rad limits, so that every arm joint has one configuration entry and
θ = q[7:]. Used by :class:`gjmctl.robot.Robot`, after :func:`gjmctl.urdf_structure.check_structure`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

from gjmctl.exceptions import ModelError, ModelFileError
from gjmctl.urdf_structure import quiet_stderr

_UNBOUNDED = "1e9"  # [rad] limit given to continuous joints turned revolute


def parse_xml(urdf_xml: str, source: str) -> ET.Element:
    """The URDF's ``<robot>`` element."""
    try:
        root = ET.fromstring(urdf_xml)
    except ET.ParseError as exc:
        raise ModelFileError(f"{source} is not well-formed XML: {exc}") from exc
    if root.tag != "robot":
        raise ModelFileError(f"{source} is not a URDF: root element <{root.tag}>, expected <robot>")
    return root


def root_link(robot: ET.Element, source: str) -> str:
    """The one link that is no joint's child: the base."""
    children = {child.get("link") for child in robot.iterfind("joint/child")}
    roots = [
        link.get("name") for link in robot.iterfind("link") if link.get("name") not in children
    ]
    if len(roots) != 1:
        raise ModelError(f"{source} must have exactly one root link (the base), found {roots}")
    return roots[0]


def default_frame(robot: ET.Element, source: str) -> str:
    """The one leaf link, the controlled frame when none is named."""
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


def build_model(robot: ET.Element, source: str) -> pin.Model:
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


def check_base(model: pin.Model, base_link: str, source: str) -> None:
    """A free-floating base needs a positive mass and a positive definite inertia."""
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
