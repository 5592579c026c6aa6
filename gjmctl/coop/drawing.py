"""Visual geometry of a cooperative system: every robot's URDF visuals and the object."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from gjmctl.coop.system import CooperativeSystem


def visual_model(system: CooperativeSystem) -> pin.GeometryModel:
    """A Pinocchio visual geometry model of the cooperative tree.

    The object is drawn as its box, or as a cylinder of its radius and thickness (at
    least 1 mm), in its colour; each robot's URDF visuals are re-attached to the
    tree joints that carry their links, named with the robot's prefix
    (``r{h}/``). Place them with ``pin.updateGeometryPlacements(system.model,
    system.data, geometry, geometry_data, q)``.

    Args:
        system: The cooperative system.
    """
    import coal  # Pinocchio's collision library, needed only for drawing

    geometry = pin.GeometryModel()
    obj = system.obj
    shape = (
        coal.Box(*obj.size)
        if obj.shape == "box"
        else coal.Cylinder(obj.radius, max(obj.thickness, 1e-3))
    )
    disc = pin.GeometryObject("object_disc", 1, system.object_frame_id, pin.SE3.Identity(), shape)
    disc.meshColor = np.asarray(obj.color, dtype=float)
    geometry.addGeometryObject(disc)
    for branch in system.branches:
        robot = branch.robot
        source = pin.buildGeomFromUrdfString(
            robot.model, robot.urdf_xml, pin.GeometryType.VISUAL, None, list(robot.package_dirs)
        )
        for item in source.geometryObjects:
            joint, placement = branch.link_placements[item.parentJoint]
            copy = item.copy()
            copy.name = branch.prefix + item.name
            copy.parentJoint = joint
            copy.parentFrame = 0
            copy.placement = placement * item.placement
            geometry.addGeometryObject(copy)
    return geometry
