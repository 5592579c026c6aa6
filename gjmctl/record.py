"""The run record: everything a simulation computed, as one self-describing ``.npz``.

A record loads with plain NumPy::

    with np.load("run.npz") as f:
        meta = json.loads(str(f["meta"]))     # scenario text, hashes, versions, complete flag
        t, e_L = f["time"], f["position_error"]

Every channel is an array whose first axis is the control step k (time kT);
:data:`CHANNELS` lists them with shapes and units. ``meta`` is a JSON string
with at least the keys of :data:`META_KEYS`. Files are written atomically (a
temporary file in the same folder, then ``os.replace``), so a reader never sees
half a file; an interrupted or diverging run is saved with ``complete: false``
and a ``status`` message.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl._version import __version__
from gjmctl.exceptions import RunRecordError
from gjmctl.files import write_atomically
from gjmctl.robot import Robot

#: Channel name -> (shape after the step axis, unit, meaning). ``n``: arm joints,
#: ``nq``/``nv``: Pinocchio sizes, ``m``: robots (1 for a single robot).
CHANNELS: dict[str, tuple[str, str, str]] = {
    "time": ("", "s", "time kT of the control step"),
    "q": ("nq", "m, -, rad", "Pinocchio configuration [p_B, quat_B, θ]"),
    "v": ("nv", "m/s, rad/s", "Pinocchio velocity [v_B (local), ω_B (local), θ̇]"),
    "theta_dot": ("n", "rad/s", "measured joint rates"),
    "torque_command": ("n", "N·m", "torque computed by the controller at kT"),
    "torque_applied": ("n", "N·m", "torque the plant received over [kT, (k+1)T)"),
    "rate_command": ("n", "rad/s", "joint-rate command of velocity servos at kT (NaN if none)"),
    "target_position": ("3", "m", "desired position p_T(k) of the controlled frame"),
    "target_rotation": ("3x3", "-", "desired orientation A_T(k)"),
    "target_linear_velocity": ("3", "m/s", "desired linear velocity v_d(k)"),
    "target_angular_velocity": ("3", "rad/s", "desired angular velocity ω_d(k)"),
    "frame_position": ("3", "m", "controlled-frame position p_E(k)"),
    "frame_rotation": ("3x3", "-", "controlled-frame orientation A_E(k)"),
    "frame_twist": ("6", "m/s, rad/s", "controlled-frame twist [v_E; ω_E]"),
    "position_error": ("3", "m", "e_L(k) = p_T − p_E (eq. (8))"),
    "orientation_error": ("3", "-", "e_A(k) (eq. (16))"),
    "lyapunov": ("", "J", "W(k) of eq. (22)"),
    "damping_margin": ("", "-", "sampled damping margin μ(k), docs/theory.md#damping-margin"),
    "momentum_linear": ("3", "kg·m/s", "total linear momentum"),
    "momentum_angular": ("3", "kg·m²/s", "total angular momentum about the inertial origin"),
    "center_of_mass": ("3", "m", "system centre of mass"),
    "gjm_determinant": ("m", "-", "det J* per robot (NaN if J* is not square)"),
    "gjm_min_singular": ("m", "-", "smallest singular value of J* per robot"),
    "base_position": ("3", "m", "base position p_B"),
    "base_rotation": ("3x3", "-", "base orientation R_B"),
}

#: Keys every record's ``meta`` has.
META_KEYS = (
    "format",
    "complete",
    "status",
    "scenario_name",
    "scenario_text",
    "model_source",
    "model_sha256",
    "model_urdf",
    "package_dirs",
    "robot",
    "joint_names",
    "frame",
    "task",
    "period",
    "gjmctl_version",
    "pinocchio_version",
)
FORMAT = "gjmctl-run-1"


@dataclass
class RunRecord:
    """A run's channels (arrays with the step axis first) and its metadata.

    Attributes:
        channels: Channel name -> array, see :data:`CHANNELS`.
        meta: Metadata, see :data:`META_KEYS`.
        path: Where the record was loaded from or last saved, if anywhere.
    """

    channels: dict[str, np.ndarray]
    meta: dict[str, Any]
    path: Path | None = field(default=None, compare=False)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channels[name]

    @property
    def complete(self) -> bool:
        """Whether the run reached its planned duration."""
        return bool(self.meta["complete"])

    @property
    def steps(self) -> int:
        """Number of recorded control steps."""
        return len(self.channels["time"])

    def save(self, path: str | Path) -> Path:
        """Write the record atomically to ``path`` (``.npz``) and return the path."""
        path = write_atomically(
            Path(path),
            lambda stream: np.savez_compressed(
                stream, meta=np.array(json.dumps(self.meta)), **self.channels
            ),
        )
        self.path = path
        return path


def model_meta(robot: Robot) -> dict[str, Any]:
    """The ``meta`` entries that describe the robot model of a run.

    The URDF text itself is stored, so playback draws exactly what was
    simulated; ``model_sha256`` lets a reader warn when the file at
    ``model_source`` has changed since.
    """
    return {
        "model_source": robot.source,
        "model_sha256": robot.urdf_sha256,
        "model_urdf": robot.urdf_xml,
        "package_dirs": list(robot.package_dirs),
        "robot": robot.name,
        "joint_names": list(robot.joint_names),
        "frame": robot.frame_name,
        "task": robot.task,
    }


class Recorder:
    """Collects one row of channels per control step, then builds a :class:`RunRecord`.

    Rows are written into preallocated arrays (one per channel, made on the
    first :meth:`append` from the shapes it is given); ``capacity`` is the
    number of rows to allocate at first, and the arrays double when full.

    Every record it builds is stamped with the format and the gjmctl and
    Pinocchio versions.

    Args:
        meta: The record's metadata.
        capacity: Expected number of steps (a hint; more may be appended).
    """

    def __init__(self, meta: dict[str, Any], capacity: int = 1024) -> None:
        self._arrays: dict[str, np.ndarray] = {}
        self._count = 0
        self._capacity = max(1, int(capacity))
        self._meta = {
            "format": FORMAT,
            **meta,
            "gjmctl_version": __version__,
            "pinocchio_version": pin.__version__,
        }

    def append(self, **row: Any) -> None:
        """Add one step; every call must give the same channels with the same shapes."""
        arrays, count = self._arrays, self._count
        if not arrays:
            for name, value in row.items():
                shape = np.shape(value)
                arrays[name] = np.empty((self._capacity, *shape), dtype=float)
        elif count == self._capacity:
            self._capacity *= 2
            for name, array in arrays.items():
                grown = np.empty((self._capacity, *array.shape[1:]), dtype=float)
                grown[:count] = array[:count]
                arrays[name] = grown
        if row.keys() != arrays.keys():
            raise ValueError(
                f"step {count} gives channels {sorted(row)}, expected {sorted(arrays)}"
            )
        for name, value in row.items():
            arrays[name][count] = value
        self._count = count + 1

    def record(self, complete: bool, status: str) -> RunRecord:
        """The record of the steps appended so far."""
        count = self._count
        channels = {name: array[:count].copy() for name, array in self._arrays.items()}
        return RunRecord(channels, {**self._meta, "complete": complete, "status": status})


def load_run(path: str | Path) -> RunRecord:
    """Load a run record written by gjmctl.

    Raises:
        RunRecordError: The file is missing, not an ``.npz`` or not a gjmctl
            record (the message says which).
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as archive:
            if not isinstance(archive, np.lib.npyio.NpzFile) or "meta" not in archive.files:
                raise RunRecordError(f"{path} is not a gjmctl run record: it has no 'meta' entry")
            meta = json.loads(str(archive["meta"]))
            channels = {name: archive[name] for name in archive.files if name != "meta"}
    except FileNotFoundError as exc:
        raise RunRecordError(f"no such run record: {path}") from exc
    except (OSError, ValueError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
        raise RunRecordError(f"{path} is not a gjmctl run record (.npz): {exc}") from exc
    if meta.get("format") != FORMAT:
        raise RunRecordError(
            f"{path} is not a gjmctl run record: format {meta.get('format')!r}, expected {FORMAT!r}"
        )
    return RunRecord(channels, meta, path)


class RunSummary(NamedTuple):
    """The headline numbers of a run."""

    final_position_error: float
    """‖e_L‖ at the last step [m]."""
    final_orientation_error: float
    """‖e_A‖ at the last step [-]."""
    peak_torque: np.ndarray
    """max_k |τ_i(k)| per joint, shape (n,) [N·m]."""
    momentum_drift: float
    """max_k of the largest |P| or |L| component [kg·m/s, kg·m²/s]."""
    com_drift: float
    """max_k ‖c(k) − c(0)‖ of the system CoM [m]."""
    peak_damping_margin: float
    """max_k μ(k) [-]."""
    simulated_time: float
    """Last recorded time [s]."""
    wall_time: float
    """Wall-clock time of the run [s]."""

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.simulated_time / self.wall_time if self.wall_time > 0 else float("inf")


def summarize(record: RunRecord) -> RunSummary:
    """The headline numbers of a run record."""
    com = record["center_of_mass"]
    momentum = np.concatenate([record["momentum_linear"], record["momentum_angular"]], axis=1)
    return RunSummary(
        final_position_error=float(np.linalg.norm(record["position_error"][-1])),
        final_orientation_error=float(np.linalg.norm(record["orientation_error"][-1])),
        peak_torque=np.nanmax(np.abs(record["torque_command"]), axis=0),
        momentum_drift=float(np.abs(momentum).max()),
        com_drift=float(np.linalg.norm(com - com[0], axis=1).max()),
        peak_damping_margin=peak(record["damping_margin"]),
        simulated_time=float(record["time"][-1]),
        wall_time=float(record.meta.get("wall_time", float("nan"))),
    )


def peak(values: Sequence[float] | np.ndarray) -> float:
    """The largest non-NaN value, NaN if there is none (e.g. μ of laws that state none)."""
    values = np.asarray(values, dtype=float)
    finite = values[~np.isnan(values)]
    return float(finite.max()) if finite.size else float("nan")
