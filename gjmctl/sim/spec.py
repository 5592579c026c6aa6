"""The typed scenario: one frozen dataclass per TOML section, validated once when parsed.

A scenario file (TOML) has the sections of :class:`Scenario`; each section's
keys are the fields of its dataclass below, with their units in the field
docstrings. :func:`parse_scenario` checks everything a scenario can get wrong
on its own — unknown sections and keys (the valid ones are listed), types and
sizes, allowed words, positive times, the controller keys that the chosen law
takes — and raises :class:`~gjmctl.exceptions.ScenarioError` naming the file
and the key. What needs a model to check (frame names, joint counts, grasps)
is checked when the scenario is built (:mod:`gjmctl.sim.build`).

Overrides (``run_scenario(..., simulation__duration=80.0)``, sweep points) are
applied to the spec with :meth:`Scenario.with_overrides`, which validates the
new values the same way; :meth:`Scenario.to_toml` writes the spec back as TOML
(with ``tomli-w``), the text every run record keeps for replay.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import tomli_w

from gjmctl.exceptions import ScenarioError, UnknownNameError
from gjmctl.models import bundled_dir
from gjmctl.sim.registry import LAWS, PLANTS
from gjmctl.sim.sections import (
    SECTIONS,
    TOP_LEVEL,
    ControllerSpec,
    CoopSpec,
    InitialSpec,
    RobotSpec,
    SimulationSpec,
    TargetSpec,
)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (see the module docstring).

    Attributes:
        name: Scenario name (the file stem unless ``name`` is given).
        text: The TOML text it was read from, or :meth:`to_toml` after overrides.
        path: The file, or ``None`` when built from text.
        robot, initial, target, controller, simulation: The sections.
        coop: The ``[coop]`` section of a cooperative scenario, else ``None``.
        description: Free text.
    """

    name: str
    text: str
    path: Path | None
    robot: RobotSpec
    initial: InitialSpec
    target: TargetSpec
    controller: ControllerSpec
    simulation: SimulationSpec
    coop: CoopSpec | None = None
    description: str | None = None

    @property
    def where(self) -> str:
        """The scenario's file (or name), for messages."""
        return str(self.path) if self.path is not None else self.name

    def resolve(self, relative: str) -> str:
        """A path written in the scenario, taken relative to the scenario's folder."""
        if self.path is None or Path(relative).is_absolute():
            return relative
        candidate = self.path.parent / relative
        return str(candidate) if candidate.exists() else relative

    def section(self, name: str) -> dict[str, Any]:
        """One section as its TOML table (keys left at ``None`` omitted; empty if absent)."""
        spec = getattr(self, name, None) if name in SECTIONS else None
        return {} if spec is None else _table(spec)

    def to_dict(self) -> dict[str, Any]:
        """The scenario as TOML-ready tables (keys left at their defaults are omitted)."""
        data: dict[str, Any] = {"name": self.name}
        if self.description is not None:
            data["description"] = self.description
        for section in SECTIONS:
            spec = getattr(self, section)
            if spec is not None:
                data[section] = _table(spec)
        return data

    def to_toml(self) -> str:
        """The scenario as TOML text; :func:`parse_scenario` reads it back to an equal spec."""
        return tomli_w.dumps(self.to_dict())

    def with_overrides(self, overrides: dict[str, Any]) -> Scenario:
        """A copy with ``{"section.key": value}`` replaced, validated like a file.

        Raises:
            ScenarioError: An unknown field or a bad value (named).
        """
        data = self.to_dict()
        for name, value in overrides.items():
            section, _, key = name.partition(".")
            if not key:
                section, key = "", section
            if section and section not in SECTIONS:
                raise ScenarioError(
                    f"{self.where}: override {name!r}: unknown section [{section}]; "
                    f"valid sections: {', '.join(SECTIONS)}"
                )
            table = data.setdefault(section, {}) if section else data
            table[key] = _plain(value)
        return from_dict(data, self.path, f"{self.where} (with overrides)")


def fields() -> dict[str, str]:
    """Every ``section.key`` a scenario (and so a sweep) can set -> what its value is."""
    return {
        f"{section}.{f.name}": f.metadata["doc"]
        for section, cls in SECTIONS.items()
        for f in dataclasses.fields(cls)
    }


class FieldInfo(NamedTuple):
    """What one scenario field ``section.key`` takes."""

    kind: Any
    """Its declared type: ``float``, ``int``, ``str``, a ``tuple[...]`` or ``Any`` (a gain)."""
    description: str
    """The expected value in words, for messages."""
    choices: tuple[str, ...]
    """The valid words of a string field with a fixed set of them (else empty)."""


def field_info(name: str) -> FieldInfo:
    """The declared type, description and choices of field ``section.key``.

    Raises:
        UnknownNameError: Not a scenario field (the valid ones are listed).
    """
    section, _, key = name.partition(".")
    cls = SECTIONS.get(section)
    specs = {f.name: f for f in dataclasses.fields(cls)} if cls is not None else {}
    if key not in specs:
        raise UnknownNameError("scenario field", name, fields())
    meta = specs[key].metadata
    return FieldInfo(
        _declared(typing.get_type_hints(cls)[key]), meta["doc"], tuple(meta["choices"])
    )


def field_type(name: str) -> Any:
    """The declared type of field ``section.key`` (e.g. ``int``, ``float``, ``str``).

    Raises:
        UnknownNameError: Not a scenario field (the valid ones are listed).
    """
    return field_info(name).kind


def bundled_scenarios() -> dict[str, Path]:
    """Bundled scenario name -> file."""
    return {path.stem: path for path in sorted(bundled_dir("scenarios").glob("*.toml"))}


def load_scenario(source: str | Path) -> Scenario:
    """Load and validate a scenario from a bundled name or a TOML file.

    Raises:
        UnknownNameError: Not a file and not a bundled scenario (lists them).
        ScenarioError: The file cannot be read, is not TOML, or fails validation.
    """
    bundled = bundled_scenarios()
    text_source = str(source)
    if text_source in bundled:
        path = bundled[text_source]
    else:
        path = Path(text_source)
        if not path.exists() and path.suffix != ".toml":
            raise UnknownNameError("scenario", text_source, bundled)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario {path}: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"scenario {path} is not UTF-8 text: {exc.reason}") from exc
    return parse_scenario(text, path)


def parse_scenario(text: str, path: Path | None = None) -> Scenario:
    """Validate scenario TOML text (``path`` is used in messages and for relative paths)."""
    where = str(path) if path is not None else "<scenario text>"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where} is not valid TOML: {exc}") from exc
    return from_dict(data, path, where, text)


def from_dict(
    data: dict[str, Any], path: Path | None, where: str, text: str | None = None
) -> Scenario:
    """Validate parsed TOML tables into a :class:`Scenario`.

    ``text`` is the TOML they were read from; without it, the spec's own
    :meth:`Scenario.to_toml` (what a record keeps after overrides).
    """
    sections: dict[str, Any] = {}
    for key, value in data.items():
        if key in SECTIONS:
            if not isinstance(value, dict):
                raise ScenarioError(f"{where}: {key} must be a [{key}] table")
            sections[key] = _section(where, key, value)
        elif key in TOP_LEVEL:
            if not isinstance(value, str):
                raise ScenarioError(f"{where}: top-level {key} = {value!r}; expected a string")
        elif isinstance(value, dict):
            raise ScenarioError(
                f"{where}: unknown section [{key}]; valid sections: {', '.join(SECTIONS)}"
            )
        else:
            raise ScenarioError(
                f"{where}: unknown key {key!r} at top level; valid keys: {', '.join(TOP_LEVEL)}"
            )
    for name in ("robot", "initial", "target", "controller", "simulation"):
        if name not in sections:
            raise ScenarioError(f"{where}: missing section [{name}]")
    _check_combinations(where, sections)
    name = data.get("name", path.stem if path is not None else "scenario")
    spec = Scenario(name, text or "", path, description=data.get("description"), **sections)
    return spec if text is not None else dataclasses.replace(spec, text=spec.to_toml())


def _check_combinations(where: str, sections: dict[str, Any]) -> None:
    """The rules that tie keys together (exactly one of two keys, the law's own gains)."""
    robot, target = sections["robot"], sections["target"]
    if (robot.model is None) == (robot.arm is None):
        raise ScenarioError(f"{where}: [robot] needs exactly one of 'model' or 'arm'")
    if (target.theta is None) == (target.position is None):
        raise ScenarioError(f"{where}: [target] needs exactly one of 'theta' or 'position'")
    controller, simulation = sections["controller"], sections["simulation"]
    if "coop" in sections:
        _check_cooperative(where, sections)
    accepted = LAWS[controller.law].gain_keys
    unknown = sorted(set(controller.gains()) - set(accepted))
    if unknown:
        raise ScenarioError(
            f"{where}: [controller] keys {unknown} do not apply to law = {controller.law!r}; "
            f"it takes: {', '.join(accepted)}"
        )
    if PLANTS[simulation.plant].needs_rate_period and simulation.rate_period is None:
        raise ScenarioError(
            f"{where}: [simulation] plant = {simulation.plant!r} needs rate_period (T1 in s)"
        )


def _check_cooperative(where: str, sections: dict[str, Any]) -> None:
    """What a ``[coop]`` scenario needs of the other sections."""
    simulation, controller = sections["simulation"], sections["controller"]
    if not PLANTS[simulation.plant].cooperative:
        valid = [repr(name) for name, entry in PLANTS.items() if entry.cooperative]
        raise ScenarioError(
            f"{where}: [simulation] plant = {simulation.plant!r}: a [coop] run "
            f"supports the {' and '.join(valid)} plants"
        )
    if not LAWS[controller.law].cooperative:
        valid = [entry.label(name) for name, entry in LAWS.items() if entry.cooperative]
        raise ScenarioError(
            f"{where}: [controller] law = {controller.law!r}: a [coop] run "
            f"takes {' or '.join(valid)}"
        )
    if sections["target"].theta is not None:
        raise ScenarioError(
            f"{where}: [target] of a [coop] scenario needs position (and rpy), not theta"
        )
    coop = sections["coop"]
    if sections["robot"].model is None:
        raise ScenarioError(f"{where}: [coop] needs [robot] model (every robot is a copy of it)")
    if coop.models is not None and len(coop.models) != coop.robots:
        raise ScenarioError(
            f"{where}: [coop] models names {len(coop.models)} models for robots = {coop.robots}"
        )


def _section(where: str, section: str, table: dict[str, Any]) -> Any:
    cls = SECTIONS[section]
    specs = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    values = {}
    for key, value in table.items():
        if key not in specs:
            raise ScenarioError(
                f"{where}: unknown key {key!r} in [{section}]; valid keys: {', '.join(specs)}"
            )
        label = f"[{section}] {key} = {value!r}"
        values[key] = _value(where, label, _declared(hints[key]), specs[key].metadata, value)
    for key, spec in specs.items():
        if key not in values and spec.default is dataclasses.MISSING:
            raise ScenarioError(f"{where}: [{section}] is missing {key!r} ({spec.metadata['doc']})")
    return cls(**values)


def _declared(hint: Any) -> Any:
    """``X | None`` -> ``X``: the type of a given value."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        members = [arg for arg in typing.get_args(hint) if arg is not type(None)]
        return members[0] if len(members) == 1 else hint
    return hint


def _value(where: str, label: str, kind: Any, meta: dict[str, Any], value: Any) -> Any:
    expected = meta["doc"]
    wrong = ScenarioError(f"{where}: {label} has the wrong type; expected {expected}")
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise wrong
        value = float(value)
        if math.isnan(value) or (meta["positive"] and not 0.0 < value < math.inf):
            raise ScenarioError(f"{where}: {label}; expected {expected} (positive and finite)")
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise wrong
        if not float(value).is_integer() or (meta["positive"] and value < 1):
            raise ScenarioError(f"{where}: {label}; expected {expected} (a whole number ≥ 1)")
        value = int(value)
    elif kind is str:
        if not isinstance(value, str):
            raise wrong
        if meta["choices"] and value not in meta["choices"]:
            raise ScenarioError(f"{where}: {label}; valid values: {', '.join(meta['choices'])}")
    elif typing.get_origin(kind) is tuple:
        value = _sequence(where, label, kind, meta, value, wrong)
    elif isinstance(value, bool) or not isinstance(value, int | float | list):
        raise wrong  # a gain: a number, a diagonal or a matrix
    return value


def _sequence(where: str, label: str, kind: Any, meta: dict, value: Any, wrong: Exception) -> Any:
    if not isinstance(value, list | tuple):
        raise wrong
    item = typing.get_args(kind)[0]
    if item is float:
        if not all(isinstance(x, int | float) and not isinstance(x, bool) for x in value):
            raise ScenarioError(f"{where}: {label}; expected {meta['doc']} (numbers)")
        if meta["size"] is not None and len(value) != meta["size"]:
            raise ScenarioError(
                f"{where}: {label}; expected {meta['doc']} ({meta['size']} numbers, "
                f"got {len(value)})"
            )
        return tuple(float(x) for x in value)
    if item is dict[str, Any] or typing.get_origin(item) is dict:
        if not all(isinstance(x, dict) for x in value):
            raise ScenarioError(f"{where}: {label}; expected {meta['doc']}")
        return tuple(dict(x) for x in value)
    if typing.get_origin(item) is tuple:
        return tuple(_sequence(where, label, item, {**meta, "size": None}, x, wrong) for x in value)
    return tuple(value)


def _table(spec: Any) -> dict[str, Any]:
    """A section dataclass as a TOML table, without the keys left at ``None``."""
    table = {}
    for f in dataclasses.fields(spec):
        value = getattr(spec, f.name)
        if value is not None and not (f.name == "faults" and value == ()):
            table[f.name] = _plain(value)
    return table


def _plain(value: Any) -> Any:
    """Tuples as lists and NumPy scalars as Python numbers, as TOML writers want them."""
    if isinstance(value, tuple | list):
        return [_plain(item) for item in value]
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if hasattr(value, "item") and not isinstance(value, str):
        return value.item()
    return value
