"""A capture's target from a URDF: one link, its inertia, and one box or cylinder to touch.

The target's body frame is its centre of mass (:class:`~gjmctl.capture.target.FreeTarget`),
so the link's ``<collision>`` — a box, or a cylinder along its z axis — must be centred
there: its origin at the ``<inertial>`` origin's position. The body axes are the collision
shape's; the link's inertia (about its centre of mass, in the ``<inertial>`` frame) is
turned into them, and need not be a uniform body's: a satellite whose fuel or payload
moves its inertia away from its outline's is such a target. Gravity is not read (the
target is in orbit).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from gjmctl.capture.target import FreeTarget
from gjmctl.exceptions import ModelError, ModelFileError
from gjmctl.file_io import read_text
from gjmctl.urdf_model import parse_xml
from gjmctl.urdf_structure import check_structure, quiet_stderr

#: How far the collision shape's centre may be from the centre of mass [m].
CENTRED = 1e-9


def urdf_target(path: str | Path) -> FreeTarget:
    """The target the URDF file ``path`` describes (module doc).

    Raises:
        ModelFileError: The file cannot be read, or is not XML.
        ModelError: A number or name the URDF checks refuse (:mod:`gjmctl.urdf_structure`),
            or it is not one link with a positive mass and one box or cylinder
            collision shape centred on its centre of mass (the reason named, with the file).
    """
    text = read_text(path, "target URDF", ModelFileError, xml=True)
    where = f"target URDF {path}"
    check_structure(parse_xml(text, where), where)  # urdfdom would load what it cannot read
    try:
        with quiet_stderr():
            model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
            geometry = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.COLLISION)
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"{where} is not a URDF Pinocchio reads: {exc}") from exc
    if model.njoints != 2:
        raise ModelError(f"{where}: a target is one rigid link; this one has joints")
    shapes = geometry.geometryObjects
    if len(shapes) != 1:
        raise ModelError(f"{where}: a target has one <collision> shape, this one {len(shapes)}")
    (shape,) = shapes
    kind = type(shape.geometry).__name__
    if kind == "Box":
        size = tuple(2.0 * np.asarray(shape.geometry.halfSide))
        name = "box"
    elif kind == "Cylinder":
        size = (shape.geometry.radius, 2.0 * shape.geometry.halfLength)
        name = "cylinder"
    else:
        raise ModelError(f"{where}: a target's <collision> is a box or a cylinder, not a {kind}")
    inertia = model.inertias[1]
    if not inertia.mass > 0.0:
        raise ModelError(f"{where}: a target's mass is positive [kg], got {inertia.mass!r}")
    offset = np.linalg.norm(shape.placement.translation - inertia.lever)
    if offset > CENTRED:
        raise ModelError(
            f"{where}: the <collision> shape's centre is {offset:.3g} m from the centre of "
            "mass; put its <origin> at the <inertial> origin's xyz"
        )
    axes = shape.placement.rotation  # the body axes in the link frame
    moments = tuple(map(tuple, axes.T @ inertia.inertia @ axes))
    try:
        return FreeTarget(name, size, inertia.mass, moments)
    except ModelError as exc:
        raise ModelError(f"{where}: {exc}") from exc
