"""A run record as named columns with units: one column per component of every channel.

:meth:`gjmctl.RunRecord.to_pandas` is the table of :func:`record_columns`: ``time [s]`` first,
then each channel's components, named ``channel[component] [unit]``. The components of a
channel are named after what they are — joint names for joint vectors, ``x, y, z`` for points,
``vx … wz`` for twists, ``p.x … quat.w`` and the joint names for the configuration, ``r0 …``
for per-robot values, row and column for matrices — and take their unit from the channel
catalogs of :mod:`gjmctl.record_schema` (per component where a channel mixes units).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gjmctl.record_schema import (
    CAPTURE_CHANNELS,
    CHANNELS,
    COOP_CHANNELS,
    DENSE_CHANNELS,
    DERIVED_CHANNELS,
    DIGITAL_CHANNELS,
    DISPERSION_CHANNELS,
)

#: Every channel's (shape, unit, meaning) that a record may hold.
CATALOG = {
    **CHANNELS,
    **CAPTURE_CHANNELS,
    **COOP_CHANNELS,
    **DENSE_CHANNELS,
    **DERIVED_CHANNELS,
    **DIGITAL_CHANNELS,
    **DISPERSION_CHANNELS,
}
#: Names of a point's, a twist's and a base pose's components.
POINT = ("x", "y", "z")
TWIST = ("vx", "vy", "vz", "wx", "wy", "wz")
BASE_POSE = ("p.x", "p.y", "p.z", "quat.x", "quat.y", "quat.z", "quat.w")


def record_columns(channels: dict[str, np.ndarray], meta: dict[str, Any]) -> dict[str, np.ndarray]:
    """Column name -> values (one per control step) of every channel's every component.

    Args:
        channels: The record's channels (step axis first), ``theta`` among them if wanted.
        meta: The record's ``meta`` (joint names; ``robots`` of a cooperative record).
    """
    joints = [str(name) for name in meta.get("joint_names", [])]
    columns: dict[str, np.ndarray] = {}
    for name, values in channels.items():
        values = np.asarray(values, dtype=float)
        flat = values.reshape(len(values), -1)
        labels = _labels(name, values.shape[1:], joints, meta)
        units = _units(name, flat.shape[1], single=not meta.get("robots"))
        if values.ndim == 1:
            columns[_column(name, None, units[0])] = values
            continue
        for index in range(flat.shape[1]):
            columns[_column(name, labels[index], units[index])] = flat[:, index]
    return columns


def _column(name: str, label: str | None, unit: str) -> str:
    """``name[label] [unit]`` (no brackets for what is missing)."""
    text = name if label is None else f"{name}[{label}]"
    return f"{text} [{unit}]" if unit else text


def _labels(name: str, shape: tuple[int, ...], joints: list[str], meta: dict) -> list[str]:
    """The names of a channel's components, in the order of its flattened row.

    From the catalog's shape symbol: ``n`` joints, ``3`` a point, ``6`` a twist, ``m`` robots,
    ``nq``/``nv`` a single robot's configuration and velocity; matrices as ``row,column``.
    """
    size = int(np.prod(shape)) if shape else 1
    symbol = CATALOG.get(name, ("",))[0]
    if len(shape) == 2:  # 3x3 rotations, m x 6 wrenches, N x n samples
        rows, cols = shape
        inner = joints if symbol.endswith("n") and cols == len(joints) else range(cols)
        return [f"{i},{j}" for i in range(rows) for j in inner]
    robots = len(meta.get("robots") or [])
    single = robots == 0
    if symbol == "n" and size == len(joints):
        return joints
    if symbol == "nq" and single and size == 7 + len(joints):
        return [*BASE_POSE, *joints]
    if symbol == "nv" and single and size == 6 + len(joints):
        return [*TWIST, *joints]
    if symbol == "3":
        return list(POINT)
    if symbol == "6":
        return list(TWIST)
    if symbol == "m" and size == max(robots, 1):
        return [f"r{h}" for h in range(size)]
    return [str(i) for i in range(size)]


def _units(name: str, size: int, single: bool) -> list[str]:
    """Each component's unit: the catalog's, split where a channel mixes units.

    A mix the layouts here do not know (a cooperative record's stacked ``q``) keeps the
    catalog's whole list, e.g. ``m, -, rad``.
    """
    unit = CATALOG.get(name, ("", "", ""))[1]
    if name == "q" and single and size >= 7:
        return ["m"] * 3 + [""] * 4 + ["rad"] * (size - 7)
    if name in ("frame_twist", "object_twist") or (name == "v" and single and size >= 6):
        return ["m/s"] * 3 + ["rad/s"] * (size - 3)
    if name in ("estimated_wrench", "share_wrench"):
        return ["N", "N", "N", "N·m", "N·m", "N·m"] * (size // 6)
    return [""] * size if unit in ("", "-") else [unit] * size
