"""The run record's format: its channels, its ``meta`` keys, and the checks a loaded one passes.

:func:`gjmctl.record.load_run` reads a file with :func:`read_archive` and
checks it with :func:`check_record`; the names here are re-exported by
:mod:`gjmctl.record`.
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from gjmctl.exceptions import RunRecordError

#: Channel name -> (shape after the step axis, unit, meaning). ``n``: arm joints,
#: ``nq``/``nv``: Pinocchio sizes, ``m``: robots (1 for a single robot). Every channel
#: holds the plant's true state; what the controllers measured, when ``[digital]`` sensor
#: effects corrupt it, is in :data:`gjmctl.record_schema.DIGITAL_CHANNELS`.
CHANNELS: dict[str, tuple[str, str, str]] = {
    "time": ("", "s", "time kT of the control step"),
    "q": ("nq", "m, -, rad", "Pinocchio configuration [p_B, quat_B, θ]"),
    "v": ("nv", "m/s, rad/s", "Pinocchio velocity [v_B (local), ω_B (local), θ̇]"),
    "theta_dot": ("n", "rad/s", "joint rates of the plant (true: [digital] noise is not in them)"),
    "torque_command": ("n", "N·m", "torque computed by the controller at kT"),
    "torque_applied": (
        "n",
        "N·m",
        "torque the plant received over [kT, (k+1)T): the delayed, clipped command "
        "([digital]); with a fractional delay f over [kT + fT, (k+1)T), the previous row's before",
    ),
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
    "kinetic_energy": ("", "J", "total kinetic energy ½ vᵀ M v"),
    "gjm_determinant": ("m", "-", "det J* per robot (NaN if J* is not square)"),
    "gjm_min_singular": ("m", "-", "smallest singular value of J* per robot"),
    "base_position": ("3", "m", "base position p_B"),
    "base_rotation": ("3x3", "-", "base orientation R_B"),
}

#: Channels of a cooperative record beyond :data:`gjmctl.record.CHANNELS`
#: (name -> shape after the step axis, unit, meaning; ``m`` robots).
COOP_CHANNELS: dict[str, tuple[str, str, str]] = {
    "tree_q": ("nq_tree", "m, -, rad", "tree configuration [p_0, quat_0, joint angles]"),
    "tree_v": ("nv_tree", "m/s, rad/s", "tree velocity [v_0, ω_0 (object local), rates]"),
    "object_position": ("3", "m", "object CoM position r_0"),
    "object_rotation": ("3x3", "-", "object orientation"),
    "object_twist": ("6", "m/s, rad/s", "object CoM twist ξ_0, world axes"),
    "robot_lyapunov": ("m", "J", "Wʰ(k) of each robot's law (gjmctl.coop.control)"),
    "robot_damping_margin": ("m", "-", "μʰ(k) of each robot (NaN once broken)"),
    "robot_broken": ("m", "-", "1 once robot h has broken down, else 0"),
    "torque_residual": (
        "m",
        "N·m",
        "each robot's largest |commanded − measured| joint torque ([coop] reconfigure only)",
    ),
    "robot_detected": ("m", "-", "1 once robot h's residual has flagged it ([coop] reconfigure)"),
    "estimated_wrench": (
        "m x 6",
        "N, N·m",
        "each robot's estimate f̂ʰ (50) at kT, world axes, about the object CoM "
        "(velocity-servo runs only)",
    ),
    "share_wrench": (
        "m x 6",
        "N, N·m",
        "what f̂ʰ estimates: fʰ = w_h + A_h (F_ext − Σ_j w_j) (docs/theory.md#observed-wrench), "
        "averaged over the period ending at kT (NaN at k = 0); velocity-servo runs only",
    ),
}

#: Channels of a capture run's record beyond :data:`gjmctl.record.CHANNELS`
#: (:mod:`gjmctl.capture`; name -> shape after the step axis, unit, meaning). Its target's
#: pose and twist are the ``object_*`` channels of :data:`COOP_CHANNELS`, its ``momentum_*``,
#: ``center_of_mass`` and ``kinetic_energy`` the whole scene's (robot and target).
CAPTURE_CHANNELS: dict[str, tuple[str, str, str]] = {
    "contact_point": (
        "3",
        "m",
        "where the contact force acts, on the hand shape deepest in the target (NaN while apart)",
    ),
    "contact_force": ("3", "N", "the contact's force on the hand(s), summed over their shapes"),
    "grasped": ("1", "-", "1 once the grasp has closed, else 0"),
    "hand2_position": ("3", "m", "a cage's second hand: its frame's position"),
    "hand2_rotation": ("3x3", "-", "a cage's second hand: its frame's orientation"),
    "hand2_target_position": ("3", "m", "a cage's second hand: its desired position"),
    "caged": ("1", "-", "a cage's: 1 while the target's centre is in the hands' envelope"),
}

#: Channels of a dispersed run's record beyond :data:`gjmctl.record.CHANNELS`
#: (name -> shape after the step axis, unit, meaning). Its ``momentum_*`` and
#: ``center_of_mass`` are the plant's (the conserved ones); ``damping_margin`` is the nominal μ.
DISPERSION_CHANNELS: dict[str, tuple[str, str, str]] = {
    "plant_damping_margin": (
        "",
        "-",
        "μ(k) of the controller's gains on the plant's dispersed model, docs/theory.md#dispersion",
    ),
    "robot_plant_damping_margin": ("m", "-", "[coop] each robot's μʰ(k) on the plant's model"),
}

#: Channels of a record made with ``[simulation] dense_samples = N`` beyond
#: :data:`gjmctl.record.CHANNELS` (name -> shape after the step axis, unit, meaning);
#: the row of the last control instant, which no period follows, is NaN.
DENSE_CHANNELS: dict[str, tuple[str, str, str]] = {
    "dense_time": ("N", "s", "instants kT + jT/N, j = 0 … N − 1, inside the period from kT"),
    "dense_theta": ("N x n", "rad", "joint angles θ at those instants (advance_dense)"),
    "dense_theta_dot": ("N x n", "rad/s", "joint rates θ̇ at those instants (advance_dense)"),
}

#: Channels a run with [digital] sensor effects adds to its record (name -> shape, unit, meaning).
DIGITAL_CHANNELS: dict[str, tuple[str, str, str]] = {
    "measured_theta": ("n", "rad", "θ(k) as the controllers measured it (noise, quantization)"),
    "measured_theta_dot": ("n", "rad/s", "θ̇(k) as the controllers measured it (noise)"),
}

#: Channels a loaded record derives rather than stores (:class:`gjmctl.record.RunRecord`).
DERIVED_CHANNELS: dict[str, tuple[str, str, str]] = {
    "theta": ("n", "rad", "joint angles θ: the joints of q, robot by robot"),
    "rotation_trace": (
        "",
        "-",
        "tr(A_Eᵀ A_T) = 1 + 2 cos φ, the hand's rotation φ from the target; Theorem 1's "
        "condition (21) holds while it is above −1",
    ),
}
#: The stored channels each derived channel is computed from.
DERIVED_SOURCES: dict[str, tuple[str, ...]] = {
    "theta": ("q",),
    "rotation_trace": ("frame_rotation", "target_rotation"),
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
#: The type of each of :data:`META_KEYS` (a number for ``period``).
_META_TYPES: dict[str, type | tuple[type, ...]] = {
    **dict.fromkeys(META_KEYS, str),
    "complete": bool,
    "package_dirs": list,
    "joint_names": list,
    "period": (int, float),
}
#: Largest sum of the uncompressed channel sizes a record may have [bytes].
UNPACKED_LIMIT = 4 * 2**30


#: Channels renamed since records were first written: old name -> name (records written
#: before load with the current names).
RENAMED_CHANNELS = {
    "observer_wrench": "estimated_wrench",
    "observed_wrench": "share_wrench",
}


def read_archive(path: Path, stream: Any) -> tuple[Any, dict[str, np.ndarray]]:
    """``meta`` (parsed JSON, not yet checked) and the channels of an ``.npz`` stream.

    Channels under a former name (:data:`RENAMED_CHANNELS`) come back under today's.

    Raises:
        RunRecordError: Unpacked over :data:`UNPACKED_LIMIT`, no ``meta``, or
            a ``meta`` that is not a JSON string.
        zipfile.BadZipFile, ValueError, OSError: A damaged archive.
    """
    with zipfile.ZipFile(stream) as archive:
        unpacked = sum(info.file_size for info in archive.infolist())
    if unpacked > UNPACKED_LIMIT:
        raise RunRecordError(
            f"{path} unpacks to {unpacked} bytes, more than the {UNPACKED_LIMIT} bytes (cap) "
            "of a run record"
        )
    stream.seek(0)
    with np.load(stream, allow_pickle=False) as archive:
        if "meta" not in archive.files:
            raise RunRecordError(f"{path} is not a gjmctl run record: it has no 'meta' entry")
        text = archive["meta"]
        if text.shape != () or text.dtype.kind != "U":
            raise RunRecordError(f"{path}: its 'meta' entry is not a JSON string")
        try:
            meta = json.loads(str(text))
        except json.JSONDecodeError as exc:
            raise RunRecordError(f"{path}: its 'meta' entry is not valid JSON: {exc}") from exc
        channels = {
            RENAMED_CHANNELS.get(name, name): archive[name]
            for name in archive.files
            if name != "meta"
        }
    return meta, channels


def check_record(channels: dict[str, Any], meta: Any, where: str) -> None:
    """Check a record's format: ``meta`` keys and types, channels numeric with one row a step.

    Raises:
        RunRecordError: Names the key or channel at fault.
    """
    if not isinstance(meta, dict):
        raise RunRecordError(
            f"{where}: 'meta' is a JSON {type(meta).__name__}, expected an object of "
            f"the keys {', '.join(META_KEYS)}"
        )
    if meta.get("format") != FORMAT:
        raise RunRecordError(
            f"{where} is not a gjmctl run record: format {meta.get('format')!r}, "
            f"expected {FORMAT!r}"
        )
    missing = [key for key in META_KEYS if key not in meta]
    if missing:
        raise RunRecordError(f"{where}: meta lacks the keys {missing} every run record has")
    for key, kind in _META_TYPES.items():
        value = meta[key]
        if key == "period":
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            ok = ok and math.isfinite(value) and value > 0
        else:
            ok = isinstance(value, kind)
        if not ok:
            expected = "a positive number" if key == "period" else f"a JSON {_json_name(kind)}"
            raise RunRecordError(f"{where}: meta[{key!r}] = {value!r:.60}; expected {expected}")
    if "time" not in channels:
        raise RunRecordError(f"{where}: it has no 'time' channel")
    steps = None
    for name, values in channels.items():
        if not isinstance(values, np.ndarray) or values.dtype.kind not in "biuf":
            kind = getattr(getattr(values, "dtype", None), "name", type(values).__name__)
            raise RunRecordError(f"{where}: channel {name!r} is not numeric ({kind})")
        if values.ndim == 0:
            raise RunRecordError(f"{where}: channel {name!r} has no step axis")
        steps = len(channels["time"]) if steps is None else steps
        if len(values) != steps:
            raise RunRecordError(
                f"{where}: channel {name!r} has {len(values)} rows, 'time' has {steps}"
            )
    time = channels["time"]
    if time.ndim != 1 or steps == 0 or not np.isfinite(time).all():
        raise RunRecordError(f"{where}: channel 'time' must be a non-empty list of finite times")


def _json_name(kind: type | tuple[type, ...]) -> str:
    return {str: "string", bool: "boolean", list: "list"}.get(kind, "number")  # type: ignore[call-overload]
