"""A recorded robot placed at one configuration, and its outline seen from above.

:func:`place_robot` places a recorded robot by forward kinematics on its
recorded URDF (every visual body, and the chain of joint origins to the
controlled frame); :func:`draw_outline` projects that onto the x–y plane for
the top-view motion figure (the convex hull of each body and the chain), and
:mod:`gjmctl.viz.motion3d` draws it in 3-D.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin
from matplotlib.axes import Axes

from gjmctl.viz.recorded_models import RecordedRobot


class PlacedRobot(NamedTuple):
    """A recorded robot placed at one configuration by forward kinematics."""

    bodies: list[tuple[pin.GeometryObject, pin.SE3]]
    """Each visual body with its placement in I."""
    chain: np.ndarray
    """The joint origins, then the controlled frame's, shape (joints + 1, 3) [m]."""


def place_robot(recorded: RecordedRobot, q: np.ndarray) -> PlacedRobot:
    """Forward kinematics of the recorded URDF at ``q``: body placements and the joint chain."""
    model = recorded.robot.model
    data = model.createData()
    visual = recorded.visual_model
    visual_data = pin.GeometryData(visual)
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, visual, visual_data)
    pin.updateFramePlacement(model, data, recorded.robot.frame_id)
    chain = np.array(
        [data.oMi[j].translation for j in range(1, model.njoints)]
        + [data.oMf[recorded.robot.frame_id].translation]
    )
    bodies = [
        (geometry, visual_data.oMg[index]) for index, geometry in enumerate(visual.geometryObjects)
    ]
    return PlacedRobot(bodies, chain)


def draw_outline(
    axes: Axes, recorded: RecordedRobot, q: np.ndarray, colour: str, label: str
) -> None:
    """Project the robot at ``q`` onto the x–y plane: body hulls and the joint chain."""
    placed = place_robot(recorded, q)
    for geometry, placement in placed.bodies:
        corners = body_points(geometry)
        if corners is None:
            continue
        world = corners @ placement.rotation.T + placement.translation
        hull = _convex_hull(world[:, :2])
        closed = np.vstack([hull, hull[:1]])
        axes.plot(closed[:, 0], closed[:, 1], color=colour, linewidth=0.8, label=label)
    chain = placed.chain
    axes.plot(
        chain[:, 0], chain[:, 1], "o-", color=colour, markersize=3, linewidth=1.5, label=label
    )


def body_points(geometry: pin.GeometryObject) -> np.ndarray | None:
    """Points on a visual body's surface in its own frame (scaled), or None.

    Cylinders and spheres are sampled on their rims and great circles, so a
    disc projects as a disc; any other shape is its local bounding box.
    """
    shape = geometry.geometry
    ring = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
    circle = np.stack([np.cos(ring), np.sin(ring), np.zeros_like(ring)], axis=1)
    kind = type(shape).__name__
    if kind == "Cylinder":
        radius, half = shape.radius, shape.halfLength
        points = np.vstack([circle * radius + [0.0, 0.0, z] for z in (-half, half)])
    elif kind == "Sphere":
        points = shape.radius * np.vstack([circle, circle[:, [0, 2, 1]], circle[:, [2, 0, 1]]])
    else:
        try:
            shape.computeLocalAABB()
            low, high = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
        except (AttributeError, RuntimeError):
            return None
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            return None
        grid = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)
        points = low + grid * (high - low)
    return points * np.asarray(geometry.meshScale, dtype=float)


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise (Andrew's monotone chain)."""
    unique = np.unique(np.round(points, 12), axis=0)
    if len(unique) < 3:
        return unique

    def half(ordered: np.ndarray) -> list[np.ndarray]:
        hull: list[np.ndarray] = []
        for point in ordered:
            while len(hull) >= 2 and _turn(hull[-2], hull[-1], point) <= 0:
                hull.pop()
            hull.append(point)
        return hull

    lower, upper = half(unique), half(unique[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _turn(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """The z component of (b − a) × (c − a): positive for a left turn."""
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
