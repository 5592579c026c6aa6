"""What a playback scene shows besides the robots: paths, target marker, camera, no floor.

WebGL draws lines one pixel wide whatever their ``linewidth``, so the paths
are tubes (:func:`tube`) and the target's axes are rods, sized from the
camera's distance (:func:`scene_view`) so that they are :data:`PATH_PIXELS`
pixels wide or more in a 600-pixel-high view; every mark is opaque. A robot
in space has no ground: meshcat's default grid and origin axes are hidden
(:func:`hide_floor`).
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from typing import NamedTuple

import numpy as np

with warnings.catch_warnings():  # meshcat 0.3 imports zmq.eventloop.ioloop (deprecated)
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    import meshcat.transformations as mtf

from gjmctl.record import RunRecord
from gjmctl.viz.recorded_models import per_robot

#: Path colours (RGB as 0xRRGGBB): desired trajectory, controlled point, base.
TARGET_COLOR = 0x22AA22
FRAME_COLOR = 0xDD2222
BASE_COLOR = 0x777777
#: Colours of the target's x, y and z axes.
AXIS_COLORS = (0xE03030, 0x30B030, 0x3060E0)
#: Least width [px] of a path at the camera's distance in a 600-pixel-high view.
PATH_PIXELS = 4.0
#: meshcat's camera: vertical field of view [deg].
CAMERA_FOV = 75.0
#: From the view's centre toward the camera (a unit vector: aside and above).
CAMERA_DIRECTION = np.array([0.8, -0.6, 0.6]) / np.linalg.norm([0.8, -0.6, 0.6])
#: Most points a path's tube follows (longer paths are subsampled evenly).
TUBE_POINTS = 600
_VIEW_HEIGHT = 600.0


class SceneView(NamedTuple):
    """Where the camera looks from, and the size of the marks it shows."""

    centre: np.ndarray
    """The middle of the motion [m]."""
    distance: float
    """The camera's distance from it [m]."""

    @property
    def path_radius(self) -> float:
        """Radius [m] of a path's tube: :data:`PATH_PIXELS` wide at :attr:`distance`."""
        visible = 2.0 * self.distance * np.tan(np.radians(CAMERA_FOV) / 2.0)
        return 0.5 * PATH_PIXELS * visible / _VIEW_HEIGHT


def scene_view(run: RunRecord) -> SceneView:
    """A view that shows all of the base's and the controlled point's motion.

    The view keeps a margin around the motion, and sees at least a 2 m wide scene, both
    scaled by the robot's size: its base's largest box edge over robot A's 3.5 m, at most 1
    (:func:`base_scale`), so that a small robot (``dualarm``'s 0.6 m base) fills the view.
    """
    points = np.concatenate(
        [per_robot(run[name]).reshape(-1, 3) for name in ("base_position", "frame_position")]
    )
    points = points[np.all(np.isfinite(points), axis=1)]
    scale = base_scale(run.meta.get("model_urdf", ""))
    if len(points) == 0:
        return SceneView(np.zeros(3), 5.5 * scale)
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    extent = max(float(np.ptp(points, axis=0).max()), 2.0 * scale)
    return SceneView(centre, 1.3 * extent + 2.5 * scale)


#: Robot A's base edge [m]: the size the playback's view was set for.
ROBOT_A_BASE = 3.5


def base_scale(urdf: str) -> float:
    """The base's largest visual box edge over :data:`ROBOT_A_BASE`, in [0.1, 1].

    The base is the URDF's root link (the one no joint has as its child); 1 where it has no
    box visual or the text is no URDF.
    """
    try:
        robot = ET.fromstring(urdf)
    except ET.ParseError:
        return 1.0
    children = {child.get("link") for child in robot.iter("child")}
    roots = [link for link in robot.iter("link") if link.get("name") not in children]
    boxes = [
        box.get("size", "") for root in roots[:1] for box in root.iterfind("visual/geometry/box")
    ]
    edges = [float(edge) for size in boxes for edge in size.split()]
    return float(np.clip(max(edges, default=ROBOT_A_BASE) / ROBOT_A_BASE, 0.1, 1.0))


def aim_camera(viewer: meshcat.Visualizer, view: SceneView) -> None:
    """Look at the view's centre from its distance, from above and aside."""
    viewer["/Cameras/default"].set_transform(mtf.translation_matrix(view.centre))
    # The camera node is y-up (three.js): world (x, y, z) is (x, z, −y) there.
    offset = view.distance * CAMERA_DIRECTION
    viewer["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
    )


def hide_floor(viewer: meshcat.Visualizer) -> None:
    """Hide meshcat's ground grid and origin axes: there is no ground in space."""
    for node in ("/Grid", "/Axes"):
        viewer[node].set_property("visible", False)


def draw_paths(node: meshcat.Visualizer, run: RunRecord, radius: float) -> None:
    """The desired trajectory (green), the controlled point's (red) and the base's path (grey)."""
    for name, color in (
        ("target_position", TARGET_COLOR),
        ("frame_position", FRAME_COLOR),
        ("base_position", BASE_COLOR),
    ):
        points = per_robot(run[name])
        for i in range(points.shape[1]):
            finite = points[np.all(np.isfinite(points[:, i]), axis=1), i]
            geometry = tube(finite, radius)
            if geometry is not None:
                node[f"{name}{i}"].set_object(geometry, mg.MeshLambertMaterial(color=color))


def draw_target_marker(node: meshcat.Visualizer, radius: float) -> None:
    """The target: an opaque sphere and its three axes as rods (x red, y green, z blue)."""
    length = 16.0 * radius
    node["sphere"].set_object(mg.Sphere(4.0 * radius), mg.MeshLambertMaterial(color=TARGET_COLOR))
    # meshcat cylinders lie along y: turn each onto its axis, its base at the origin.
    turns = (
        mtf.rotation_matrix(-np.pi / 2, [0.0, 0.0, 1.0]),
        np.eye(4),
        mtf.rotation_matrix(np.pi / 2, [1.0, 0.0, 0.0]),
    )
    for axis, (name, turn, color) in enumerate(zip("xyz", turns, AXIS_COLORS, strict=True)):
        rod = node[f"axis_{name}"]
        rod.set_object(mg.Cylinder(length, 0.8 * radius), mg.MeshLambertMaterial(color=color))
        shift = np.zeros(3)
        shift[axis] = 0.5 * length
        rod.set_transform(mtf.translation_matrix(shift) @ turn)


#: Colour of the contact force's arrow, and its length at the run's peak force [m].
FORCE_COLOR = 0xD020D0
FORCE_LENGTH = 1.0


def draw_force_arrow(node: meshcat.Visualizer, radius: float) -> None:
    """The contact force: a rod of unit length along the node's y axis, from its origin."""
    rod = node["rod"]
    rod.set_object(mg.Cylinder(1.0, 3.0 * radius), mg.MeshLambertMaterial(color=FORCE_COLOR))
    rod.set_transform(mtf.translation_matrix([0.0, 0.5, 0.0]))


def force_pose(point: np.ndarray, force: np.ndarray, peak: float) -> tuple[np.ndarray, list]:
    """The arrow's transform and scale for ``force`` [N] at ``point`` [m]: its y axis along F.

    Its length is :data:`FORCE_LENGTH` at the ``peak`` force; without a force (apart, or
    held after the grasp) it shrinks to nothing at the origin.
    """
    size = float(np.linalg.norm(force))
    if not (size > 0.0 and np.isfinite(point).all()):
        return np.eye(4), [1e-9, 1e-9, 1e-9]
    along = force / size
    side = np.cross(along, [1.0, 0.0, 0.0] if abs(along[0]) < 0.9 else [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    matrix = np.eye(4)
    matrix[:3, :3] = np.column_stack([side, along, np.cross(side, along)])
    matrix[:3, 3] = point
    return matrix, [1.0, FORCE_LENGTH * size / peak, 1.0]


def tube(points: np.ndarray, radius: float, sides: int = 8) -> mg.TriangularMeshGeometry | None:
    """A tube of ``radius`` [m] along the polyline ``points`` (n, 3), or None for a point.

    Points closer than a tenth of the radius to the previous one are dropped,
    and at most :data:`TUBE_POINTS` are kept. The ring at each point is
    carried along the path (parallel transport), so the tube does not twist.
    """
    points = np.asarray(points, dtype=float)
    if len(points) > TUBE_POINTS:
        points = points[np.unique(np.linspace(0, len(points) - 1, TUBE_POINTS).round().astype(int))]
    kept = [points[0]] if len(points) else []
    for point in points[1:]:
        if np.linalg.norm(point - kept[-1]) > 0.1 * radius:
            kept.append(point)
    if len(kept) < 2:
        return None
    path = np.array(kept)
    tangents = np.gradient(path, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    seed = np.eye(3)[int(np.argmin(np.abs(tangents[0])))]
    normal = np.cross(tangents[0], seed)
    normal /= np.linalg.norm(normal)
    angles = np.linspace(0.0, 2.0 * np.pi, sides, endpoint=False)
    rings = []
    for k, tangent in enumerate(tangents):
        if k:
            carried = normal - tangent * float(normal @ tangent)
            if np.linalg.norm(carried) < 1e-6:  # the path turned back along the old normal
                carried = np.cross(tangent, np.eye(3)[int(np.argmin(np.abs(tangent)))])
            normal = carried / np.linalg.norm(carried)
        binormal = np.cross(tangent, normal)
        ring = np.cos(angles)[:, None] * normal + np.sin(angles)[:, None] * binormal
        rings.append(path[k] + radius * ring)
    vertices = np.concatenate(rings)
    faces = []
    for k in range(len(path) - 1):
        for j in range(sides):
            a, b = k * sides + j, k * sides + (j + 1) % sides
            faces += [[a, b, b + sides], [a, b + sides, a + sides]]
    return mg.TriangularMeshGeometry(vertices.astype(np.float32), np.array(faces, dtype=np.uint32))
