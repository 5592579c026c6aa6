"""Playback of a run record in meshcat: an animation to play, pause and scrub in a browser.

The robot geometry comes from the URDF stored in the record, loaded by
Pinocchio's own meshcat visualizer (``pinocchio.visualize.MeshcatVisualizer``);
each animation frame is one recorded configuration ``q(k)`` placed with
``display`` inside ``meshcat.animation.Animation.at_frame``. The animation
clock is the record's time: the meshcat "time" slider reads seconds of
simulated time. Besides the robot the scene shows

* the target: a small triad and sphere at ``target_position`` / ``target_rotation``;
* the desired trajectory (``target_position``, green line), the path of the
  controlled point (``frame_position``, red line) and the base's path
  (``base_position``, grey line);
* for cooperative records, each robot of ``meta["robots"]`` and, when the
  record has ``object_position`` / ``object_rotation`` channels, the object
  (a disc of ``meta["object"]["radius"]`` [m] when given, else a box of
  ``meta["object"]["size"]`` [m], default 0.5 m).

:func:`play` serves the scene (the page listens on 127.0.0.1 unless asked
otherwise); :func:`export_html` writes meshcat's self-contained static page
(:func:`static_page` returns it). In a notebook a :class:`Playback` shows that
page inline (:func:`inline_frame`; :mod:`gjmctl.viz.notebook` shows a record).
"""

from __future__ import annotations

import contextlib
import html
import os
import subprocess
import warnings
import webbrowser
from collections.abc import Iterator
from pathlib import Path

import numpy as np

with warnings.catch_warnings():  # meshcat 0.3 imports zmq.eventloop.ioloop (deprecated)
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    import meshcat.transformations as mtf
    from meshcat.animation import Animation
    from pinocchio.visualize import MeshcatVisualizer

from gjmctl.file_io import write_atomically
from gjmctl.record import RunRecord, load_run
from gjmctl.viz.recorded_models import check_model, per_robot, recorded_robots, require_channels
from gjmctl.viz.serving import check_address, start_viewer, stop_server

#: Most animation frames put in a scene; longer runs are subsampled evenly.
MAX_FRAMES = 300
#: Path colours (RGB as 0xRRGGBB): desired trajectory, controlled point, base.
TARGET_COLOR = 0x22AA22
FRAME_COLOR = 0xDD2222
BASE_COLOR = 0x777777
OBJECT_COLOR = 0xCC8833
#: Height [px] of a playback shown in a notebook cell.
CELL_HEIGHT = 400

_CHANNELS = ("time", "q", "target_position", "target_rotation", "frame_position", "base_position")


class Playback(str):
    """The URL of a running meshcat playback (a ``str``), with the means to stop it.

    Attributes:
        viewer: The ``meshcat.Visualizer`` connected to the server.
        process: The server process.
    """

    viewer: meshcat.Visualizer
    process: subprocess.Popen

    def __new__(cls, url: str, viewer: meshcat.Visualizer, process: subprocess.Popen) -> Playback:
        """A playback of ``viewer`` served by ``process`` at ``url``."""
        self = super().__new__(cls, url)
        self.viewer = viewer
        self.process = process
        return self

    @property
    def url(self) -> str:
        """The page to open in a browser."""
        return str(self)

    def wait(self) -> None:
        """Block until the server stops (Ctrl-C stops it)."""
        try:
            self.process.wait()
        finally:
            self.close()

    def close(self) -> None:
        """Stop the server."""
        stop_server(self.process)

    def _repr_html_(self) -> str | None:
        """In a notebook: the scene's static page inline, with a link to this live viewer.

        The page comes from the server through the kernel, so it shows also
        when the browser cannot reach the server's address; a stopped playback
        shows its URL only.
        """
        if self.process.poll() is not None:
            return None
        return inline_frame(self.viewer.static_html(), url=self.url)


def play(
    run: RunRecord | str | os.PathLike,
    host: str = "127.0.0.1",
    port: int | None = None,
    open_browser: bool = False,
    autoplay: bool = True,
) -> Playback:
    """Serve a run as a meshcat animation and return its URL.

    The server keeps running in a subprocess until :meth:`Playback.close`
    (or the end of the Python process).

    Args:
        run: A run record or the path of one.
        host: Interface the page listens on; 127.0.0.1 keeps it local.
        port: HTTP port; default: the first free one from 7000.
        open_browser: Open the page in the default browser.
        autoplay: Start playing as soon as a browser connects.

    Returns:
        The page's URL (a ``str``), with ``close()`` to stop the server.

    Raises:
        RunRecordError: ``run`` is not a readable run record.
        PlaybackError: The server could not start (e.g. the port is taken).

    Warns:
        ModelChangedWarning: The URDF file changed since the run was recorded.
    """
    check_address(host, port)
    run = _as_run(run)
    check_model(run)
    viewer, process = start_viewer(host, port)
    try:
        build_scene(viewer, run, autoplay=autoplay)
    except BaseException:
        stop_server(process)
        raise
    playback = Playback(viewer.url(), viewer, process)
    if open_browser:
        webbrowser.open(playback, new=2)
    return playback


def export_html(
    run: RunRecord | str | os.PathLike, path: str | os.PathLike, autoplay: bool = True
) -> Path:
    """Write the run's meshcat animation as one self-contained HTML page.

    The page (meshcat's ``static_html()``) embeds the viewer, the geometry and
    the animation, and opens with no server running. Written atomically.

    Args:
        run: A run record or the path of one.
        path: The HTML file to write.
        autoplay: Start playing when the page opens.

    Returns:
        The path written.

    Raises:
        RunRecordError: ``run`` is not a readable run record.
        PlaybackError: The temporary meshcat server could not start.

    Warns:
        ModelChangedWarning: The URDF file changed since the run was recorded.
    """
    page = static_page(run, autoplay=autoplay)
    path = Path(path)
    write_atomically(path, lambda stream: stream.write(page.encode("utf-8")))
    return path


def static_page(run: RunRecord | str | os.PathLike, autoplay: bool = True) -> str:
    """The page :func:`export_html` writes, as text (built in a server on 127.0.0.1, then stopped).

    Takes the arguments of :func:`export_html` but the path, and raises and
    warns as it does.
    """
    run = _as_run(run)
    check_model(run)
    viewer, process = start_viewer("127.0.0.1", None)
    try:
        build_scene(viewer, run, autoplay=autoplay)
        return viewer.static_html()
    finally:
        stop_server(process)


def inline_frame(
    page: str, height: int = CELL_HEIGHT, url: str | None = None, live: bool = False
) -> str:
    """A notebook cell's HTML: ``page`` in an ``<iframe srcdoc>`` (``live``: the page at ``url``).

    With ``url``, a link to that live viewer follows the frame. The frame is
    ``height`` pixels high and can be resized from its corner.
    """
    source = f'src="{html.escape(url or "")}"' if live else f'srcdoc="{html.escape(page)}"'
    cell = (
        f'<div style="height: {height}px; width: 100%; resize: vertical; overflow: hidden">'
        f'<iframe {source} title="gjmctl playback" style="width: 100%; height: 100%; border: 0">'
        "</iframe></div>"
    )
    if url is not None:
        link = html.escape(url)
        cell += (
            f'<p>Live viewer: <a href="{link}" target="_blank">{link}</a> '
            "(from a browser on the kernel's machine)</p>"
        )
    return cell


def frame_indices(steps: int, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Evenly spaced step indices, first and last included, at most ``max_frames``."""
    if steps <= 0:
        return np.zeros(0, dtype=int)
    count = min(steps, max(max_frames, 2))
    return np.unique(np.linspace(0, steps - 1, count).round().astype(int))


def build_scene(
    viewer: meshcat.Visualizer,
    run: RunRecord,
    max_frames: int = MAX_FRAMES,
    autoplay: bool = True,
) -> Animation:
    """Draw a run into a meshcat viewer and load its animation.

    Args:
        viewer: A connected ``meshcat.Visualizer``.
        run: The run record.
        max_frames: Most animation frames (the run is subsampled evenly).
        autoplay: Start the animation when a browser shows it.

    Returns:
        The animation sent to the viewer (frame "numbers" are record times [s]).

    Raises:
        RunRecordError: The record lacks a channel the scene needs.
    """
    require_channels(run, _CHANNELS)
    time = np.asarray(run["time"], dtype=float)
    visualizers = []
    for recorded in recorded_robots(run):
        visualizer = MeshcatVisualizer(recorded.robot.model, None, recorded.visual_model)
        visualizer.initViewer(viewer=viewer)
        visualizer.loadViewerModel(rootNodeName=f"robots/{recorded.name}")
        visualizers.append((visualizer, recorded.configurations(run)))
    target_position = per_robot(run["target_position"])
    target_rotation = np.asarray(run["target_rotation"], dtype=float)
    if target_rotation.ndim == 3:
        target_rotation = target_rotation[:, None]
    markers = viewer["markers"]
    for i in range(target_position.shape[1]):
        _draw_target_marker(markers[f"target{i}"])
    _draw_paths(viewer["paths"], run)
    has_object = "object_position" in run.channels and "object_rotation" in run.channels
    if has_object:
        _draw_object(viewer["object"], run.meta.get("object", {}))
    _aim_camera(viewer, run)

    animation = Animation(default_framerate=1)
    for k in frame_indices(len(time), max_frames):
        with animation.at_frame(viewer, float(time[k])) as frame:
            for visualizer, configurations in visualizers:
                with _drawing_into(visualizer, frame):
                    visualizer.display(configurations[k])
            for i in range(target_position.shape[1]):
                frame["markers"][f"target{i}"].set_transform(
                    _homogeneous(target_rotation[k, i], target_position[k, i])
                )
            if has_object:
                frame["object"].set_transform(
                    _homogeneous(run["object_rotation"][k], run["object_position"][k])
                )
    viewer.set_animation(animation, play=autoplay, repetitions=1)
    return animation


def _draw_object(node: object, description: dict) -> None:
    """The held object: a disc when the record gives its radius, else a box of ``size``."""
    material = mg.MeshPhongMaterial(color=OBJECT_COLOR)
    if "radius" in description:
        thickness = description.get("size", [0.0, 0.0, 0.1])[2]
        node["disc"].set_object(mg.Cylinder(thickness, description["radius"]), material)
        # meshcat cylinders lie along y; the disc's axis is the object frame's z.
        node["disc"].set_transform(mtf.rotation_matrix(np.pi / 2, [1.0, 0.0, 0.0]))
    else:
        size = description.get("size", [0.5, 0.5, 0.5])
        node.set_object(
            mg.Box(np.broadcast_to(np.asarray(size, dtype=float), 3).tolist()), material
        )


@contextlib.contextmanager
def _drawing_into(visualizer: MeshcatVisualizer, frame: object) -> Iterator[None]:
    """Let Pinocchio's visualizer write its placements into an animation frame."""
    viewer = visualizer.viewer
    visualizer.viewer = frame
    try:
        yield
    finally:
        visualizer.viewer = viewer


def _draw_target_marker(node: meshcat.Visualizer, size: float = 0.3) -> None:
    node["sphere"].set_object(mg.Sphere(0.05 * size / 0.3), mg.MeshLambertMaterial(color=0x22AA22))
    node["triad"].set_object(mg.triad(size))


def _draw_paths(node: meshcat.Visualizer, run: RunRecord) -> None:
    for name, color in (
        ("target_position", TARGET_COLOR),
        ("frame_position", FRAME_COLOR),
        ("base_position", BASE_COLOR),
    ):
        points = per_robot(run[name])
        for i in range(points.shape[1]):
            finite = points[np.all(np.isfinite(points[:, i]), axis=1), i]
            if len(finite) < 2:
                continue
            node[f"{name}{i}"].set_object(
                mg.Line(
                    mg.PointsGeometry(finite.T.astype(np.float32)),
                    mg.LineBasicMaterial(color=color, linewidth=2),
                )
            )


def _aim_camera(viewer: meshcat.Visualizer, run: RunRecord) -> None:
    """Look at the middle of the motion from a distance that shows all of it."""
    points = np.concatenate(
        [per_robot(run[name]).reshape(-1, 3) for name in ("base_position", "frame_position")]
    )
    points = points[np.all(np.isfinite(points), axis=1)]
    if len(points) == 0:
        return
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    extent = max(float(np.ptp(points, axis=0).max()), 2.0)
    distance = 1.5 * extent + 2.5
    viewer["/Cameras/default"].set_transform(mtf.translation_matrix(centre))
    # The camera node is y-up (three.js): world (x, y, z) is (x, z, −y) there.
    offset = distance * np.array([0.8, -0.6, 0.6])
    viewer["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
    )


def _homogeneous(rotation: np.ndarray, position: np.ndarray) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = position
    return matrix


def _as_run(run: RunRecord | str | os.PathLike) -> RunRecord:
    return run if isinstance(run, RunRecord) else load_run(run)
