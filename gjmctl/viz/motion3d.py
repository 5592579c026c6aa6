"""The 3-D motion figure of a spatial run (Fig. 3(a)): base, arm and end-effector paths.

:func:`plot_motion_3d` draws, in one 3-D axes at equal scale, the paths of the
controlled point, of the target and of the base, and the robot at the first
and last recorded configurations: the chain of joint origins to the
controlled frame and a wireframe of each visual body (a box's edges, a
cylinder's rims, a sphere's great circles; other shapes their bounding box),
placed by forward kinematics of the recorded ``q`` on the recorded URDF.
Nothing is re-simulated. :func:`gjmctl.viz.plots.plot_motion` draws it for
runs of spatial tasks (the top view for planar ones).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin
from matplotlib.figure import Figure, SubFigure

from gjmctl.record import RunRecord
from gjmctl.viz.outline import body_points, place_robot
from gjmctl.viz.recorded_models import RecordedRobot, recorded_robots, run_label

#: Box corners in body_points' order (i, j, k ∈ {0, 1}): the pairs that differ in one bit.
_BOX_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
#: Points per rim or great circle in body_points.
_RING = 48


def body_wires(geometry: pin.GeometryObject) -> list[np.ndarray]:
    """Polylines outlining a visual body in its own frame (scaled), or none."""
    points = body_points(geometry)
    if points is None:
        return []
    kind = type(geometry.geometry).__name__
    if kind in ("Cylinder", "Sphere"):
        rings = [np.vstack([ring, ring[:1]]) for ring in points.reshape(-1, _RING, 3)]
        if kind == "Cylinder":  # and four lines joining the rims
            rings += [points[[i, _RING + i]] for i in range(0, _RING, _RING // 4)]
        return rings
    return [points[[a, b]] for a, b in _BOX_EDGES]


def draw_robot_3d(axes, recorded: RecordedRobot, q: np.ndarray, colour: str, label: str) -> None:
    """The robot at ``q``: its joint chain and the wireframe of each visual body."""
    placed = place_robot(recorded, q)
    for geometry, placement in placed.bodies:
        for wire in body_wires(geometry):
            world = wire @ placement.rotation.T + placement.translation
            axes.plot(*world.T, color=colour, linewidth=0.6, alpha=0.7)
    axes.plot(*placed.chain.T, "o-", color=colour, markersize=3, linewidth=1.8, label=label)


def plot_motion_3d(run: RunRecord, area: Figure | SubFigure | None = None) -> Figure:
    """The 3-D motion figure of a single-robot run (module doc), drawn in ``area`` or a new figure.

    Returns:
        The figure drawn in (``area``'s own, when given).
    """
    if area is None:
        area = plt.figure(figsize=(7, 7), layout="constrained")
    axes = area.add_subplot(projection="3d")
    for name, label, style in (
        ("target_position", "target path", dict(color="tab:green", linestyle="--")),
        ("frame_position", "end-effector path", dict(color="tab:red")),
        ("base_position", "base path", dict(color="tab:gray")),
    ):
        axes.plot(*np.asarray(run[name]).T, label=label, **style)
    target = np.asarray(run["target_position"])[-1]
    axes.plot(*target[:, None], "*", color="tab:green", markersize=12, label="target at the end")
    for recorded in recorded_robots(run):
        configurations = recorded.configurations(run)
        for moment, k, colour in (("start", 0, "tab:blue"), ("end", -1, "black")):
            draw_robot_3d(axes, recorded, configurations[k], colour, f"robot at the {moment}")
    axes.set_box_aspect((1.0, 1.0, 1.0))
    _equal_limits(axes)
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.set_zlabel("z [m]")
    axes.set_title(f"motion: {run_label(run)}")
    axes.legend(fontsize="small", loc="upper left")
    return area.get_figure(root=True)


def _equal_limits(axes) -> None:
    """Equal scale on the three axes: a cube around everything drawn."""
    points = np.vstack([np.column_stack(line.get_data_3d()) for line in axes.lines])
    centre = 0.5 * (points.max(axis=0) + points.min(axis=0))
    half = 0.5 * float((points.max(axis=0) - points.min(axis=0)).max()) or 1.0
    for setter, middle in zip((axes.set_xlim, axes.set_ylim, axes.set_zlim), centre, strict=True):
        setter(middle - half, middle + half)
