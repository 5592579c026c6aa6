"""Support of the property-based tests (``tests/test_properties.py``): profiles, counts, timeouts
and the strategies that make bad input.

Profiles (environment variable ``GJMCTL_HYPOTHESIS``):

* ``ci`` (default): derandomized (the same examples on every run), no example database, a
  fixed number of examples per test (:data:`EXAMPLES`), about a minute in all on 2 cores;
* ``long``: random, 10 times the examples, for a local run that looks further.

Every example runs under :func:`time_limit` (SIGALRM), since hypothesis' deadlines only report
slow examples and cannot stop a hang. :data:`COUNTS` counts the inputs of each entry point:
``bad`` (a mutated or damaged input), ``refused`` (a GjmctlError), ``accepted`` (a correct
result); ``conftest.py`` prints them at the end of the session.

Scenario strategies are derived from the typed spec: every field of
``gjmctl/sim/sections.py`` (:func:`gjmctl.sim.spec.fields`) gets values from its declared type
and metadata (:func:`gjmctl.sim.spec.field_info`), so a new key is fuzzed without new code.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import signal
import typing
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from gjmctl.exceptions import GjmctlError
from gjmctl.sim.sections import SECTIONS
from gjmctl.sim.spec import field_info, fields

PROFILE = os.environ.get("GJMCTL_HYPOTHESIS", "ci")
_QUIET = [HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large]
settings.register_profile(
    "ci", derandomize=True, database=None, deadline=None, print_blob=True,
    suppress_health_check=_QUIET,
)  # fmt: skip
settings.register_profile("long", deadline=None, print_blob=True, suppress_health_check=_QUIET)
settings.load_profile(PROFILE)
#: Examples per test in the ``ci`` profile (``long``: 10 times as many).
EXAMPLES = {"scenario": 400, "valid scenario": 80, "urdf": 300, "record": 300, "cli": 300}
#: Seconds an example may take before it counts as a hang.
TIME_LIMIT = 30.0
#: Per entry point: bad inputs, refused (a GjmctlError), accepted (a checked result).
COUNTS: dict[str, Counter] = {}


def examples(entry: str) -> int:
    """How many examples the test of ``entry`` runs in this profile."""
    return EXAMPLES[entry] * (10 if PROFILE == "long" else 1)


def count(entry: str, what: str) -> None:
    """Count one input of ``entry`` as ``what`` (``bad``, ``refused``, ``accepted``, ...)."""
    COUNTS.setdefault(entry, Counter())[what] += 1


class Hang(BaseException):
    """An example ran past :data:`TIME_LIMIT` (BaseException: no ``except Exception`` eats it)."""


@contextlib.contextmanager
def time_limit(seconds: float = TIME_LIMIT) -> Iterator[None]:
    """Raise :class:`Hang` in the main thread when the block runs longer than ``seconds``."""

    def expire(signum: int, frame: Any) -> None:
        raise Hang(f"an example ran longer than {seconds} s (a hang)")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def refused(entry: str, error: GjmctlError, *names: str) -> None:
    """Check a refusal: one line that names one of ``names`` (file, key or frame); count it."""
    message = str(error)
    assert message and message == message.splitlines()[0], repr(message)  # no break of any kind
    assert any(name and name in message for name in names), (names, message)
    assert "reinstall" not in message, message  # a model problem is not blamed on the install
    count(entry, "refused")


def temporaries(folder: Path) -> list[str]:
    """Temporary files gjmctl left in ``folder`` (atomic writes, probes)."""
    return sorted(str(p) for p in folder.rglob("*") if p.name.endswith(".tmp"))


# --- values from a field's declared type ---------------------------------------------------

FINITE = st.floats(allow_nan=False, allow_infinity=False, width=64)
EDGES = st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e300, 1e-9, 1e9, math.nan, math.inf, -math.inf])
NUMBERS = st.one_of(st.floats(), EDGES, st.integers(-(10**6), 10**6))
WRONG = st.one_of(
    st.booleans(),
    st.text(max_size=6),
    st.lists(st.integers(-3, 3), max_size=2),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)


def bad_value(kind: Any, choices: tuple[str, ...]) -> st.SearchStrategy:
    """Values of any quality for a field of declared type ``kind``: edges, wrong types, shapes."""
    if kind is float:
        return st.one_of(NUMBERS, WRONG)
    if kind is int:
        return st.one_of(st.integers(-5, 10**7), NUMBERS, WRONG)
    if kind is str:
        words = st.sampled_from(choices) if choices else st.text(max_size=12)
        return st.one_of(words, st.text(max_size=12), WRONG)
    if typing.get_origin(kind) is tuple:
        item = typing.get_args(kind)[0]
        if item is float:
            flat = st.lists(NUMBERS, max_size=8)
        elif typing.get_origin(item) is tuple:
            flat = st.lists(st.lists(NUMBERS, max_size=6), max_size=5)
        elif item is str:
            flat = st.lists(st.one_of(st.text(max_size=8), st.sampled_from(["planar3_arm"])))
        elif typing.get_origin(item) is dict or item is dict[str, Any]:
            entry = st.dictionaries(
                st.sampled_from(["robot", "time", "mode", "other"]),
                st.one_of(st.integers(-2, 5), NUMBERS, st.sampled_from(["limp", "lock", "x"])),
                max_size=4,
            )
            flat = st.lists(st.one_of(entry, NUMBERS), max_size=3)
        else:
            flat = st.lists(st.one_of(NUMBERS, st.lists(NUMBERS, max_size=6)), max_size=4)
        return st.one_of(flat, st.lists(st.lists(NUMBERS, max_size=3), max_size=3), WRONG)
    # a gain: a number, a diagonal or a matrix
    return st.one_of(
        NUMBERS, st.lists(NUMBERS, max_size=4), st.lists(st.lists(NUMBERS, max_size=4)), WRONG
    )


def good_value(kind: Any, choices: tuple[str, ...], current: Any, meta: dict) -> st.SearchStrategy:
    """A plausible valid value: the current one scaled or jittered, or another allowed word."""
    if kind is str and choices:
        return st.sampled_from(choices)
    if current is None:
        return st.just(None)
    if isinstance(current, bool):
        return st.just(current)
    if isinstance(current, int):
        return st.integers(max(1, current - 1), current + 1)
    if isinstance(current, float):
        return st.floats(0.5, 1.5).map(lambda f: current * f)
    if isinstance(current, list) and all(isinstance(x, float) for x in current):
        positive = meta.get("positive") or meta.get("nonnegative")
        jitter = st.lists(st.floats(-0.1, 0.1), min_size=len(current), max_size=len(current))
        return jitter.map(
            lambda d: [abs(x + e) if positive else x + e for x, e in zip(current, d, strict=True)]
        )
    return st.just(current)


def field_meta(name: str) -> dict:
    """The metadata of field ``section.key``."""
    section, key = name.split(".")
    return {f.name: f.metadata for f in dataclasses.fields(SECTIONS[section])}[key]


FIELDS = sorted(fields())


# --- scenario mutations --------------------------------------------------------------------


@st.composite
def mutated_tables(draw: Any, tables: dict) -> tuple[dict, str]:
    """A scenario's TOML tables with one to three mutations; returns them and a key they touch."""
    data = json.loads(json.dumps(tables))  # a deep copy
    touched = ""
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["set", "set", "set", "delete", "unknown", "section", "top"]))
        name = draw(st.sampled_from(FIELDS))
        section, key = name.split(".")
        if kind == "set":
            info = field_info(name)
            data.setdefault(section, {})[key] = draw(bad_value(info.kind, info.choices))
        elif kind == "delete" and section in data:
            data[section].pop(key, None)
        elif kind == "unknown":
            data.setdefault(section, {})[draw(st.sampled_from(["kl", "periode", "x", ""]))] = 1
        elif kind == "section":
            if draw(st.booleans()):
                data.pop(section, None)
            else:
                data[draw(st.sampled_from(["simulations", "Robot", "extra"]))] = {"a": 1}
        else:
            data[draw(st.sampled_from(["name", "description", "other"]))] = draw(
                st.one_of(st.text(max_size=20), st.sampled_from(["../x", "/abs/y", ".."]), WRONG)
            )
        touched = key
    return data, touched


def damaged_text(draw: Any, text: str) -> bytes:
    """Bytes of a scenario or URDF text, damaged at the byte level."""
    data = text.encode()
    kind = draw(st.sampled_from(["truncate", "insert", "latin1", "binary", "bom", "nul"]))
    at = draw(st.integers(0, max(0, len(data) - 1)))
    if kind == "truncate":
        return data[:at]
    if kind == "insert":
        return data[:at] + draw(st.binary(min_size=1, max_size=8)) + data[at:]
    if kind == "latin1":
        return (
            text.replace("<robot ", "<!-- é --><robot ", 1)
            .replace("\n", "\n# é\n" if "<robot" not in text else "\n", 1)
            .encode("latin-1", "replace")
        )
    if kind == "binary":
        return draw(st.binary(max_size=64))
    if kind == "bom":
        return b"\xef\xbb\xbf" + data
    return data[:at] + b"\x00" + data[at:]


# --- URDF mutations ------------------------------------------------------------------------

NUMBER_TEXT = st.one_of(
    FINITE.map(repr),
    st.sampled_from(["nan", "inf", "-inf", "", "1 2", "a", "0 0 0", "1e400", "-1", "0", "1e300"]),
    st.lists(FINITE, min_size=1, max_size=4).map(lambda xs: " ".join(map(repr, xs))),
)
ATTRIBUTES = {
    "axis": ["xyz"],
    "origin": ["xyz", "rpy"],
    "limit": ["lower", "upper", "effort", "velocity"],
    "mass": ["value"],
    "inertia": ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"],
}


@st.composite
def mutated_urdf(draw: Any, text: str) -> tuple[bytes, str]:
    """A URDF with one to three structural or numeric mutations; returns the bytes and a frame."""
    robot = ET.fromstring(text)
    links = [link.get("name") for link in robot.iterfind("link")]
    for _ in range(draw(st.integers(1, 3))):
        joints = list(robot.iterfind("joint"))
        kinds = ["number", "number", "reparent", "remove", "duplicate", "type"]
        kind = draw(st.sampled_from(kinds))
        if kind == "number":
            tag = draw(st.sampled_from(sorted(ATTRIBUTES)))
            elements = list(robot.iter(tag))
            if elements:
                element = draw(st.sampled_from(elements))
                element.set(draw(st.sampled_from(ATTRIBUTES[tag])), draw(NUMBER_TEXT))
        elif kind == "reparent" and joints:
            joint = draw(st.sampled_from(joints))
            end = joint.find(draw(st.sampled_from(["parent", "child"])))
            if end is not None:
                end.set("link", draw(st.sampled_from([*links, "ghost"])))
        elif kind == "remove":
            parents = [e for e in robot.iter() if len(e)]
            parent = draw(st.sampled_from(parents))
            parent.remove(draw(st.sampled_from(list(parent))))
        elif kind == "duplicate":
            element = draw(st.sampled_from(list(robot)))
            robot.append(ET.fromstring(ET.tostring(element)))
        elif joints:
            joint = draw(st.sampled_from(joints))
            joint.set("type", draw(st.sampled_from(["prismatic", "floating", "planar", "fixed",
                                                    "continuous", "hinge", ""])))  # fmt: skip
    frame = draw(st.one_of(st.none(), st.sampled_from([*links, "universe", "root_joint", "nope"])))
    body = ET.tostring(robot, encoding="unicode")
    if draw(st.integers(0, 5)) == 0:
        return damaged_text(draw, body), frame
    return body.encode(), frame


# --- damaged records -----------------------------------------------------------------------

JSON_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(), FINITE, st.text(max_size=8)),
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=4),
                                                                         inner, max_size=3)),
    max_leaves=6,
)  # fmt: skip


@st.composite
def damaged_record(draw: Any, path: Path, urdf_mutation: Any) -> bytes:
    """The bytes of a damaged copy of the record at ``path`` (meta, channels, model or file)."""
    with np.load(path) as archive:
        meta = json.loads(str(archive["meta"]))
        channels = {name: archive[name] for name in archive.files if name != "meta"}
    kind = draw(st.sampled_from(["meta", "meta", "channel", "channel", "model", "file"]))
    if kind == "meta":
        key = draw(st.sampled_from(sorted(meta)))
        action = draw(st.sampled_from(["delete", "set", "replace", "text"]))
        if action == "delete":
            del meta[key]
        elif action == "set":
            meta[key] = draw(JSON_VALUES)
        elif action == "replace":
            meta = draw(JSON_VALUES)
    elif kind == "channel":
        name = draw(st.sampled_from(sorted(channels)))
        values = channels[name]
        actions = ["delete", "text", "rows", "scalar", "nan", "complex", "add"]
        action = draw(st.sampled_from(actions))
        if action == "delete":
            del channels[name]
        elif action == "text":
            channels[name] = np.array(["x"] * len(values))
        elif action == "rows":
            channels[name] = values[: draw(st.integers(0, max(0, len(values) - 1)))]
        elif action == "scalar":
            channels[name] = np.float64(1.0)
        elif action == "nan":
            channels[name] = np.full(values.shape, np.nan)
        elif action == "complex":
            channels[name] = values + 1j
        else:
            channels[draw(st.text(min_size=1, max_size=5))] = np.zeros(3)
    elif kind == "model":
        urdf, frame = draw(urdf_mutation(meta["model_urdf"]))
        meta["model_urdf"] = urdf.decode("utf-8", "replace")
        if frame is not None:
            meta["frame"] = frame
    import io

    stream = io.BytesIO()
    text = json.dumps(meta) if not (kind == "meta" and action == "text") else "{not json"
    np.savez(stream, meta=np.array(text), **channels)
    data = stream.getvalue()
    if kind == "file":
        action = draw(st.sampled_from(["truncate", "flip", "random", "npy", "empty"]))
        at = draw(st.integers(0, len(data) - 1))
        if action == "truncate":
            data = data[:at]
        elif action == "flip":
            data = data[:at] + bytes([data[at] ^ 0xFF]) + data[at + 1 :]
        elif action == "random":
            data = draw(st.binary(max_size=256))
        elif action == "npy":
            other = io.BytesIO()
            np.save(other, np.zeros(3))
            data = other.getvalue()
        else:
            data = b""
    return data
