"""Playback of a run record in meshcat: an animation to play, pause and scrub in a browser.

The robot geometry comes from the URDF stored in the record, loaded by
Pinocchio's own meshcat visualizer (``pinocchio.visualize.MeshcatVisualizer``);
each animation frame is one recorded configuration ``q(k)`` placed with
``display`` inside ``meshcat.animation.Animation.at_frame``. The animation
clock is the record's time, and the animation loops. Besides the robot the
scene shows (:mod:`gjmctl.viz.scene_marks`; no ground grid, no origin axes)

* the target: an opaque sphere and its axes as rods at ``target_position`` /
  ``target_rotation``;
* the desired trajectory (``target_position``, green), the path of the
  controlled point (``frame_position``, red) and the base's path
  (``base_position``, grey), as opaque tubes at least 4 px wide;
* for cooperative records, each robot of ``meta["robots"]`` and, when the
  record has ``object_position`` / ``object_rotation`` channels, the object
  (a disc of ``meta["object"]["radius"]`` [m] when given, else a box of
  ``meta["object"]["size"]`` [m], default 0.5 m) — in a capture run with an approach the
  target, and its contact force (``contact_force`` at ``contact_point``) as a magenta rod
  1 m long at the run's peak force.

A robot whose mesh files are missing is drawn as its kinematic skeleton, with
a warning (:mod:`gjmctl.viz.skeleton`). The page carries its own controls
(:mod:`gjmctl.viz.page_controls`): its title (scenario and controller), the
current time, play/pause, a time slider to scrub and a loop box.

:func:`play` serves the scene (the page listens on 127.0.0.1 unless asked
otherwise); :func:`export_html` writes meshcat's self-contained static page
(:func:`static_page` returns it). In a notebook a :class:`Playback` shows that
page inline (:func:`inline_frame`; :mod:`gjmctl.viz.notebook` shows a record, and can
show the page from a file instead, in a cell of a few hundred bytes).
"""

from __future__ import annotations

import contextlib
import html
import math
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
from gjmctl.viz.page_controls import with_controls
from gjmctl.viz.recorded_models import (
    check_model,
    figure_title,
    per_robot,
    recorded_robots,
    require_channels,
    run_label,
)
from gjmctl.viz.scene_marks import (
    aim_camera,
    draw_force_arrow,
    draw_paths,
    draw_target_marker,
    force_pose,
    hide_floor,
    scene_view,
)
from gjmctl.viz.serving import check_address, start_viewer, stop_server

#: Most animation frames put in a scene; longer runs are subsampled evenly.
MAX_FRAMES = 300
#: Colour (RGB as 0xRRGGBB) of a cooperative run's object; paths: :mod:`gjmctl.viz.scene_marks`.
OBJECT_COLOR = 0xCC8833
#: Height [px] of a playback shown in a notebook cell.
CELL_HEIGHT = 400

_CHANNELS = ("time", "q", "target_position", "target_rotation", "frame_position", "base_position")


class Playback(str):
    """The URL of a running meshcat playback (a ``str``), with the means to stop it.

    Attributes:
        viewer: The ``meshcat.Visualizer`` connected to the server.
        process: The server process.
        title: The page's title: the scenario and the controller.
    """

    viewer: meshcat.Visualizer
    process: subprocess.Popen
    title: str

    def __new__(
        cls, url: str, viewer: meshcat.Visualizer, process: subprocess.Popen, title: str = ""
    ) -> Playback:
        """A playback of ``viewer`` served by ``process`` at ``url``, its page titled ``title``."""
        self = super().__new__(cls, url)
        self.viewer = viewer
        self.process = process
        self.title = title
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

    def static_page(self) -> str:
        """The scene now as one self-contained page, with the controls (:func:`static_page`)."""
        return with_controls(self.viewer.static_html(), self.title)

    def _repr_html_(self) -> str | None:
        """In a notebook: the scene's static page inline, with a link to this live viewer.

        The page comes from the server through the kernel, so it shows also
        when the browser cannot reach the server's address; it makes a cell of
        about 1 MB (``notebook_view(playback, path=...)``: a few hundred bytes).
        A stopped playback shows its URL only.
        """
        if self.process.poll() is not None:
            return None
        return inline_frame(self.static_page(), url=self.url)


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
        MissingMeshWarning: Mesh files of the model are not found (its skeleton is drawn).
    """
    check_address(host, port)
    run = _as_run(run)
    check_model(run)
    title = page_title(run)
    viewer, process = start_viewer(host, port, title=title)
    try:
        build_scene(viewer, run, autoplay=autoplay)
    except BaseException:
        stop_server(process)
        raise
    playback = Playback(viewer.url(), viewer, process, title)
    if open_browser:
        webbrowser.open(playback, new=2)
    return playback


def export_html(
    run: RunRecord | str | os.PathLike, path: str | os.PathLike, autoplay: bool = True
) -> Path:
    """Write the run's meshcat animation as one self-contained HTML page.

    The page (meshcat's ``static_html()`` with the controls of
    :mod:`gjmctl.viz.page_controls`) embeds the viewer, the geometry and the
    animation, and opens with no server running. Written atomically.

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
        MissingMeshWarning: Mesh files of the model are not found (its skeleton is drawn).
    """
    return write_page(static_page(run, autoplay=autoplay), path)


def write_page(page: str, path: str | os.PathLike) -> Path:
    """Write a page (UTF-8) atomically to ``path``, a regular file or none; return the path.

    Raises:
        OutputError: ``path`` is a folder, a FIFO or a device, or writing failed.
    """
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
        return with_controls(viewer.static_html(), page_title(run))
    finally:
        stop_server(process)


def page_title(run: RunRecord) -> str:
    """The playback page's title: "sixdof_basic — transpose law (18)" (and INCOMPLETE: why)."""
    title = figure_title([run], [run_label(run)])
    if not run.complete:
        title += f" (INCOMPLETE: {run.meta.get('status', 'no status')})"
    return title


def inline_frame(
    page: str | None, height: int = CELL_HEIGHT, url: str | None = None, src: str | None = None
) -> str:
    """A notebook cell's HTML: a frame that loads ``src``, or else holds ``page`` (``srcdoc``).

    ``src`` is an address (the live viewer's, or a page file's relative to the notebook); a
    frame holding ``page`` carries all of it, about 1 MB. With ``url``, a link to that live
    viewer follows the frame. The frame is ``height`` pixels high and can be resized from its
    corner.
    """
    source = (
        f'src="{html.escape(src)}"' if src is not None else f'srcdoc="{html.escape(page or "")}"'
    )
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
    view = scene_view(run)
    hide_floor(viewer)
    markers = viewer["markers"]
    for i in range(target_position.shape[1]):
        draw_target_marker(markers[f"target{i}"], view.path_radius)
    draw_paths(viewer["paths"], run, view.path_radius)
    has_object = "object_position" in run.channels and "object_rotation" in run.channels
    if has_object:
        _draw_object(viewer["object"], run.meta.get("object", {}))
    forces = run["contact_force"] if "contact_force" in run.channels else None
    if forces is not None:
        draw_force_arrow(viewer["contact"], view.path_radius)
        peak = float(np.linalg.norm(forces, axis=1).max()) or 1.0
    aim_camera(viewer, view)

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
            if forces is not None:
                matrix, scale = force_pose(run["contact_point"][k], forces[k], peak)
                frame["contact"].set_transform(matrix)
                frame["contact"].set_property("scale", "vector3", scale)
    viewer.set_animation(animation, play=autoplay, repetitions=math.inf)  # it loops
    return animation


def _draw_object(node: object, description: dict) -> None:
    """The held object: a disc when the record gives its radius, else a box of ``size``.

    It is see-through, so the paths of its centre and of the target show inside it.
    """
    material = mg.MeshPhongMaterial(color=OBJECT_COLOR, transparent=True, opacity=0.6)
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


def _homogeneous(rotation: np.ndarray, position: np.ndarray) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = position
    return matrix


def _as_run(run: RunRecord | str | os.PathLike) -> RunRecord:
    return run if isinstance(run, RunRecord) else load_run(run)
