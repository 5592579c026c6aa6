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
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from gjmctl._version import __version__
from gjmctl.exceptions import GjmctlError, RunRecordError, did_you_mean
from gjmctl.file_io import open_file, plain_file_name, write_atomically, write_or_keep
from gjmctl.record_schema import (
    CHANNELS,
    DERIVED_SOURCES,
    FORMAT,
    META_KEYS,
    UNPACKED_LIMIT,
    check_record,
    read_archive,
)
from gjmctl.record_table import record_columns
from gjmctl.robot import Robot

#: Longest repr of a record [characters], whatever the run's length.
REPR_LIMIT = 2000


@dataclass
class RunRecord:
    """A run's channels (arrays with the step axis first) and its metadata.

    Attributes:
        channels: Channel name -> array, see :data:`CHANNELS`.
        meta: Metadata, see :data:`META_KEYS`.
        path: Where the record was loaded from or last saved, if anywhere.
        save_error: Why :func:`keep_record` could not write it where asked
            (``path`` is then its copy in the temporary folder), else ``None``.
    """

    channels: dict[str, np.ndarray]
    meta: dict[str, Any]
    path: Path | None = field(default=None, compare=False)
    save_error: str | None = field(default=None, compare=False)

    def __getitem__(self, name: str) -> np.ndarray:
        """A stored channel, or one derived from them (``theta``, ``rotation_trace``).

        Raises:
            RunRecordError: No such channel (the message lists them and the closest names).
        """
        channel = self.channels.get(name)
        if channel is not None:
            return channel
        if name in self._derivable():
            return getattr(self, name)
        label = str(self.path) if self.path is not None else "the record"
        hint = did_you_mean(name, self.names)
        hint = f"; {hint}" if hint else ""
        raise RunRecordError(
            f"{label} has no channel {name!r}{hint} (it has: {', '.join(self.names)})"
        )

    def __repr__(self) -> str:
        """One line of at most 2,000 characters: scenario, steps, status, route, channels."""
        steps = self.steps if "time" in self.channels else 0
        span = f"{steps} steps to t = {float(self.channels['time'][-1]):g} s" if steps else "empty"
        status = "complete" if self.meta.get("complete") else "incomplete"
        route = self.meta.get("route")
        text = (
            f"RunRecord({self.meta.get('scenario_name', 'run')!r}, {span}, {status}"
            f"{f', route {route}' if route else ''}, channels: {', '.join(self.names)}"
            f"{f', path {self.path}' if self.path is not None else ''})"
        )
        return text if len(text) <= REPR_LIMIT else text[: REPR_LIMIT - 4] + " …)"

    @property
    def names(self) -> list[str]:
        """The channels it holds, and those it derives from them (:data:`DERIVED_SOURCES`)."""
        return [*self.channels, *self._derivable()]

    def _derivable(self) -> list[str]:
        """The derived channels whose sources it holds and that it does not store itself."""
        return [
            name
            for name, sources in DERIVED_SOURCES.items()
            if name not in self.channels and all(source in self.channels for source in sources)
        ]

    @property
    def theta(self) -> np.ndarray:
        """Joint angles θ(k) [rad], shape (steps, n): the joints of ``q``, robot by robot.

        A single robot's ``q`` is [p_B, quat_B, θ]; a cooperative record's holds each robot's
        own q (``meta["robots"][h]["q_slice"]``), whose joints are stacked in robot order as in
        ``theta_dot``.
        """
        q = self.channels["q"]
        robots = self.meta.get("robots")
        if not robots:
            return q[:, 7:]
        return np.concatenate([q[:, start + 7 : stop] for start, stop in _q_slices(robots)], axis=1)

    @property
    def rotation_trace(self) -> np.ndarray:
        """tr(A_Eᵀ(k) A_T(k)) = n_Eᵀn_T + s_Eᵀs_T + a_Eᵀa_T = 1 + 2 cos φ(k) [-], shape (steps,).

        φ is the hand's rotation from the target; Theorem 1's condition (21) asks for a trace
        above −1 (φ < π), where E_A = 0 ⇔ e_A = 0 (:mod:`gjmctl.stability`).
        """
        frame, target = self.channels["frame_rotation"], self.channels["target_rotation"]
        return np.einsum("kij,kij->k", frame, target)

    def to_pandas(self) -> Any:
        """The record as a ``pandas.DataFrame``: a row per control step, a column per component.

        Columns are named ``channel[component] [unit]`` (:mod:`gjmctl.record_table`), ``theta``
        included; ``time [s]`` comes first.

        Raises:
            GjmctlError: pandas is not installed (``pip install "gjmctl[pandas]"``).
        """
        try:
            import pandas
        except ImportError as exc:
            raise GjmctlError(
                f'RunRecord.to_pandas needs pandas ({exc}); pip install "gjmctl[pandas]"'
            ) from None
        channels = dict(self.channels)
        channels.update((name, getattr(self, name)) for name in self._derivable())
        return pandas.DataFrame(record_columns(channels, self.meta))

    @property
    def complete(self) -> bool:
        """Whether the run reached its planned duration."""
        return bool(self.meta["complete"])

    @property
    def steps(self) -> int:
        """Number of recorded control steps (0 for a run that stopped before its first row)."""
        time = self.channels.get("time")
        return 0 if time is None else len(time)

    def save(self, path: str | Path) -> Path:
        """Write the record atomically to ``path`` (``.npz``) and return the path.

        Raises:
            OutputError: ``path`` is not a regular file (never replaced) or
                cannot be written.
        """
        # Uncompressed (np.savez, still plain NumPy to load): the channels are floats that
        # deflate by a third only, at 40x the cost (sixdof_basic: 127 ms against 3 ms,
        # 2.6 MB against 3.8 MB; the compressed write was a sixth of the run).
        path = write_atomically(
            Path(path),
            lambda stream: np.savez(stream, meta=np.array(json.dumps(self.meta)), **self.channels),
        )
        self.path = path
        return path


def keep_record(record: RunRecord, output: str | Path) -> bool:
    """Save ``record`` to ``output``, or, when that fails, in the temporary folder.

    A record of no control period is not written (no file would load it).

    Returns:
        Whether it was written to ``output``. If not, ``record.save_error``
        says why and where the copy went (``record.path``; ``None`` when even
        the temporary folder could not be written, or for a record of no period).
    """
    if not record.steps:
        record.path, record.save_error = None, "no control period was recorded: nothing to keep"
        return False
    stem = plain_file_name(str(record.meta.get("scenario_name") or "run"), "")
    path, record.save_error = write_or_keep(output, record.save, "the record", stem, ".npz")
    record.path = path
    return record.save_error is None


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

    def table(self, columns: Sequence[tuple[str, int, tuple[int, ...]]], width: int) -> np.ndarray:
        """Rows for a writer that fills a whole row at once (the compiled period).

        The channels become column ranges of one (capacity, width) array: channel
        ``name`` is ``table[:, offset:offset + size]`` seen with its ``shape``.
        Rows count once :meth:`wrote` says so; :meth:`append` is not used then.

        Args:
            columns: (name, offset, shape) of every channel (``shape`` ``()``: a scalar).
            width: Values in a row.

        Returns:
            The (capacity, width) array to write rows into.
        """
        rows = self._capacity
        table = np.full((rows, width), np.nan)
        self._arrays = {
            name: table[:, offset].reshape(rows)
            if shape == ()
            else table[:, offset : offset + math.prod(shape)].reshape(rows, *shape)
            for name, offset, shape in columns
        }
        return table

    def wrote(self, count: int) -> None:
        """The first ``count`` rows of :meth:`table` are written (or kept: fewer ends a record)."""
        self._count = count

    def channel(self, name: str) -> np.ndarray:
        """Channel ``name``'s rows so far (a view: rows past :attr:`count` are not yet written)."""
        return self._arrays[name][: self._count]

    @property
    def count(self) -> int:
        """Rows written."""
        return self._count

    def record(self, complete: bool, status: str) -> RunRecord:
        """The record of the steps appended so far."""
        count = self._count
        channels = {name: array[:count].copy() for name, array in self._arrays.items()}
        return RunRecord(channels, {**self._meta, "complete": complete, "status": status})


def load_run(path: str | Path) -> RunRecord:
    """Load a run record written by gjmctl, checking its format.

    A record is a regular ``.npz`` file of at most the cap of
    :data:`gjmctl.file_io.SIZE_LIMITS` (and :data:`UNPACKED_LIMIT` unpacked)
    whose ``meta`` is a JSON object with every key of :data:`META_KEYS`, and
    whose channels are numeric arrays with one row per step (``time`` first).

    Raises:
        RunRecordError: The file is missing, not a regular file, too large,
            not an ``.npz``, or not a gjmctl record (the message says which).
    """
    path = Path(path)
    with open_file(path, "run record", RunRecordError) as stream:
        magic = stream.read(6)
        stream.seek(0)
        if magic.startswith(b"\x93NUMPY"):
            raise RunRecordError(f"{path} is a .npy array, not a gjmctl run record (.npz)")
        if not magic.startswith((b"PK\x03\x04", b"PK\x05\x06")):
            raise RunRecordError(f"{path} is not a gjmctl run record: not an .npz (zip) file")
        try:
            meta, channels = read_archive(path, stream)
        except RunRecordError:
            raise
        except Exception as exc:  # NumPy's header parser and zipfile raise many kinds of errors
            reason = f"{type(exc).__name__}: {exc}"
            raise RunRecordError(f"{path} is not a readable run record (.npz): {reason}") from exc
    check_record(channels, meta, str(path))
    return RunRecord(channels, meta, path)


def require_channels(record: RunRecord, names: Sequence[str], where: str | None = None) -> None:
    """Raise a clear exception if the record lacks any of these channels.

    Raises:
        RunRecordError: Names the missing channels.
    """
    missing = [name for name in names if name not in record.channels]
    if missing:
        label = where or (str(record.path) if record.path is not None else "the record")
        raise RunRecordError(f"{label} lacks the channels {missing} needed here")


def _q_slices(robots: list[dict[str, Any]]) -> list[tuple[int, int]]:
    """Each robot's (start, stop) in a cooperative record's ``q``."""
    return [(int(robot["q_slice"][0]), int(robot["q_slice"][1])) for robot in robots]


def peak(values: Sequence[float] | np.ndarray) -> float:
    """The largest non-NaN value, NaN if there is none (e.g. μ of laws that state none)."""
    values = np.asarray(values, dtype=float)
    finite = values[~np.isnan(values)]
    return float(finite.max()) if finite.size else float("nan")


__all__ = [
    "CHANNELS",
    "FORMAT",
    "META_KEYS",
    "UNPACKED_LIMIT",
    "Recorder",
    "RunRecord",
    "RunRecordError",
    "check_record",
    "keep_record",
    "load_run",
    "model_meta",
    "peak",
    "require_channels",
]
