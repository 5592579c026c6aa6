"""The robot models stored in a run record, rebuilt for drawing.

Plots and playback never re-simulate: they rebuild each robot from the URDF
text the record stores (``meta["model_urdf"]``), so they draw exactly the
model that was simulated, and read its configurations from the ``q`` channel.

A single-robot record describes its robot in the top level of ``meta``. A
cooperative record may instead list one dict per robot in ``meta["robots"]``
(each with the model keys of :func:`gjmctl.record.model_meta`); their
configurations are concatenated in the ``q`` channel in that order, unless a
robot's dict gives ``"q_slice": [start, stop]``.
"""

from __future__ import annotations

import os
import stat
import tomllib
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from gjmctl.descriptions import file_sha256
from gjmctl.exceptions import GjmctlError, ModelFileError
from gjmctl.file_io import read_text
from gjmctl.record import RunRecord, RunRecordError
from gjmctl.record import require_channels as _require_channels
from gjmctl.robot import Robot
from gjmctl.urdf_structure import quiet_stderr
from gjmctl.viz.skeleton import visual_geometry

#: The bundled laws (``[controller] law``) in words, for figure and page titles.
LAW_NAMES = {
    "transpose": "transpose law (18)",
    "tracking": "tracking law (38)",
    "inverse": "inverse law",
}
#: The plants other than the held torque (``[simulation] plant``) in words.
PLANT_NAMES = {"velocity_servo": "velocity servos", "discrete_model": "discrete-time model"}
#: Model keys every robot description in a record must have.
MODEL_KEYS = ("model_urdf", "model_source", "model_sha256", "frame", "task")


class ModelChangedWarning(UserWarning):
    """The URDF file a run was recorded with has changed since (the recorded model is drawn)."""


class MissingMeshWarning(UserWarning):
    """Mesh files of a recorded model are not found: its kinematic skeleton is drawn instead."""


@dataclass(frozen=True)
class RecordedRobot:
    """One robot of a run record, rebuilt from its stored URDF.

    Attributes:
        name: The robot's name (``meta["robot"]``).
        robot: The robot model, built from the stored URDF text.
        visual_model: Its visual geometry (``pin.buildGeomFromUrdfString``).
        q_slice: Where its configuration sits in the record's ``q`` channel.
    """

    name: str
    robot: Robot
    visual_model: pin.GeometryModel
    q_slice: slice

    def configurations(self, run: RunRecord) -> np.ndarray:
        """Its configurations q(k), shape (steps, nq)."""
        return np.asarray(run["q"])[:, self.q_slice]


def robot_metas(run: RunRecord) -> list[dict[str, Any]]:
    """The per-robot model descriptions of a record (one for a single-robot run).

    Raises:
        RunRecordError: A description lacks a model key.
    """
    metas = run.meta.get("robots") or [run.meta]
    if not isinstance(metas, list):
        raise RunRecordError(f"{_where(run)}: meta['robots'] must be a list of robot models")
    for index, meta in enumerate(metas):
        where = f"meta['robots'][{index}]" if "robots" in run.meta else "meta"
        if not isinstance(meta, dict):
            raise RunRecordError(f"{_where(run)}: {where} must be a JSON object")
        missing = [key for key in MODEL_KEYS if key not in meta]
        if missing:
            raise RunRecordError(f"{_where(run)}: {where} lacks the model keys {missing}")
        wrong = [key for key in MODEL_KEYS if not isinstance(meta[key], str)]
        bounds = meta.get("q_slice", [0, 1])
        if not (
            isinstance(bounds, list)
            and len(bounds) == 2
            and all(isinstance(b, int) and not isinstance(b, bool) and b >= 0 for b in bounds)
        ):
            wrong.append("q_slice")
        if wrong:
            raise RunRecordError(f"{_where(run)}: {where} has keys of the wrong type: {wrong}")
    return list(metas)


def check_model(run: RunRecord) -> None:
    """Warn if a robot's URDF file has changed since the run was recorded.

    Only ``model_source`` values naming an existing file are checked (not
    ``arm:NAME``). The recorded model is what gets drawn either way.

    Warns:
        ModelChangedWarning: The file's sha256 differs from ``model_sha256``;
            the message names both hashes.
    """
    for meta in robot_metas(run):
        source = str(meta["model_source"])
        path = Path(source)
        if source.startswith("arm:") or not path.is_file():
            continue
        try:
            current = file_sha256(read_text(path, "robot description", ModelFileError, xml=True))
        except GjmctlError:
            continue
        recorded = meta["model_sha256"]
        if current != recorded:
            warnings.warn(
                f"{source} has changed since {_where(run)} was recorded: recorded model sha256 "
                f"{recorded}, file now {current}; drawing the recorded model",
                ModelChangedWarning,
                stacklevel=3,
            )


def recorded_robots(run: RunRecord) -> list[RecordedRobot]:
    """Every robot of a record, rebuilt from its stored URDF, with its slice of ``q``.

    A robot whose mesh files are not found is drawn as its kinematic skeleton
    (:mod:`gjmctl.viz.skeleton`) besides its other bodies.

    Raises:
        RunRecordError: A model description is missing, a mesh file cannot be
            read, or the ``q`` channel does not fit the models.

    Warns:
        MissingMeshWarning: Once, naming every mesh file that was not found.
    """
    _require_channels(run, ("q",), _where(run))
    robots = []
    start = 0
    missing: list[str] = []
    for index, meta in enumerate(robot_metas(run)):
        package_dirs = tuple(str(d) for d in meta.get("package_dirs", ()))
        stored = f"{_where(run)} meta['model_urdf'] (recorded from {meta['model_source']})"
        printed: list[str] = []
        try:
            robot = Robot(
                meta["model_urdf"],
                meta["frame"],
                meta["task"],
                str(meta.get("robot", f"robot{index}")),
                stored,
                package_dirs,
            )
            _check_meshes(robot, stored)
            with quiet_stderr() as printed:
                visual, lost = visual_geometry(
                    robot, meta["model_urdf"], _geometry_builder(robot, package_dirs)
                )
            missing += [name for name in lost if name not in missing]
        except GjmctlError as exc:
            raise RunRecordError(
                f"the robot model stored in a record is not usable: {exc}"
            ) from exc
        except (ValueError, RuntimeError) as exc:  # assimp: a missing or unreadable mesh
            said = f" ({'; '.join(printed)})" if printed else ""
            raise RunRecordError(
                f"{stored}: cannot load the robot's visual geometry: {exc}{said}"
            ) from exc
        bounds = meta.get("q_slice", (start, start + robot.model.nq))
        robots.append(RecordedRobot(robot.name, robot, visual, slice(*bounds)))
        start = bounds[1]
    if missing:
        folders = sorted({str(d) for m in robot_metas(run) for d in m.get("package_dirs", ())})
        warnings.warn(
            f"{_where(run)}: mesh file{'s' if len(missing) > 1 else ''} "
            f"{', '.join(map(repr, missing))} not found (package folders: "
            f"{', '.join(folders) or 'none'}); drawing the kinematic skeleton instead "
            "(links as lines between joint origins)",
            MissingMeshWarning,
            stacklevel=3,
        )
    width = np.asarray(run["q"]).shape[1]
    if max(r.q_slice.stop for r in robots) > width:
        raise RunRecordError(
            f"{_where(run)}: channel 'q' has {width} columns, the recorded models need "
            f"{max(r.q_slice.stop for r in robots)}"
        )
    return robots


def _geometry_builder(
    robot: Robot, package_dirs: tuple[str, ...]
) -> Callable[[str], pin.GeometryModel]:
    """A builder of the visual geometry of ``robot`` from URDF text (meshes in ``package_dirs``)."""

    def build(text: str) -> pin.GeometryModel:
        return pin.buildGeomFromUrdfString(
            robot.model, text, pin.VISUAL, package_dirs=list(package_dirs)
        )

    return build


def _check_meshes(robot: Robot, where: str) -> None:
    """Refuse a visual mesh file that exists but is not a regular file (a FIFO would hang assimp).

    Missing meshes are reported by Pinocchio itself (caught by the caller).
    """
    for mesh in ET.fromstring(robot.urdf_xml).iterfind(".//visual/geometry/mesh"):
        name = mesh.get("filename", "")
        if name.startswith("package://"):
            relative = name.removeprefix("package://")
            candidates = [os.path.join(folder, relative) for folder in robot.package_dirs]
        else:
            candidates = [name.removeprefix("file://")]
        for candidate in candidates:
            try:
                mode = os.stat(candidate).st_mode
            except (OSError, ValueError):
                continue
            if not stat.S_ISREG(mode):
                raise RunRecordError(f"{where}: mesh {name!r} is not a regular file ({candidate})")


def run_label(run: RunRecord) -> str:
    """A short name for a run: its scenario name, else its file name."""
    return str(run.meta.get("scenario_name") or (run.path.stem if run.path else "run"))


def controller_label(run: RunRecord) -> str:
    """The run's controller in words: ``meta["controller"]``, else the scenario's law.

    ``meta["controller"]`` names a controller of your own (its class); a bundled
    law is read from the scenario text the record keeps (``[controller] law``),
    with the plant when it is not the held torque ("tracking law (38), velocity
    servos") and "α = 0 (constant gains)" for law (38) without its gain
    schedule. ``"controller not recorded"`` when neither says.
    """
    named = run.meta.get("controller")
    if isinstance(named, str) and named:
        return named
    try:
        section = tomllib.loads(str(run.meta.get("scenario_text") or "")).get("controller")
    except tomllib.TOMLDecodeError:
        section = None
    law = section.get("law") if isinstance(section, dict) else None
    if not isinstance(law, str):
        return "controller not recorded"
    words = LAW_NAMES.get(law, f"{law} law")
    if law == "tracking" and all(section.get(k, 1.0) == 0.0 for k in ("alphaL", "alphaA")):
        words += ", α = 0 (constant gains)"
    plant = run.meta.get("plant")
    if isinstance(plant, str) and plant != "torque":
        words += ", " + PLANT_NAMES.get(plant, plant.replace("_", " "))
    return words


def figure_title(runs: Sequence[RunRecord], names: Sequence[str]) -> str:
    """The runs and their controllers: "planar_case1 — transpose law (18)".

    Runs whose label is not their scenario name show both; several runs
    under one controller name it once, under several a line each.
    """
    shown = []
    for run, name in zip(runs, names, strict=True):
        scenario = run_label(run)
        shown.append(name if name == scenario else f"{name} ({scenario})")
    controllers = [controller_label(run) for run in runs]
    if len(set(controllers)) == 1:
        return f"{', '.join(shown)} — {controllers[0]}"
    return "\n".join(f"{name}: {law}" for name, law in zip(shown, controllers, strict=True))


def per_robot(values: np.ndarray) -> np.ndarray:
    """A (steps, 3) or (steps, m, 3) channel as (steps, m, 3)."""
    values = np.asarray(values, dtype=float)
    return values[:, None, :] if values.ndim == 2 else values


def _where(run: RunRecord) -> str:
    return str(run.path) if run.path is not None else f"run {run_label(run)!r}"


def require_channels(run: RunRecord, names: tuple[str, ...]) -> None:
    """Raise a clear exception if the record lacks any of these channels.

    Raises:
        RunRecordError: Names the missing channels.
    """
    _require_channels(run, names, _where(run))
