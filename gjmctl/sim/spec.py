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
import tomllib
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import tomli_w

from gjmctl.descriptions import bundled_dir
from gjmctl.exceptions import ScenarioError, UnknownNameError
from gjmctl.file_io import read_text
from gjmctl.sim.capture_section import check_capture
from gjmctl.sim.scenario_rules import check_combinations, check_value, declared, suggested
from gjmctl.sim.scenario_rules import section as check_section
from gjmctl.sim.sections import (
    SECTIONS,
    TOP_LEVEL,
    ApproachSpec,
    CaptureSpec,
    ControllerSpec,
    CoopSpec,
    DigitalSpec,
    DispersionSpec,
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
        capture: The ``[capture]`` section of a capture run, else ``None``.
        approach: The ``[approach]`` section of a capture run with an approach, else ``None``.
        digital: The ``[digital]`` section (delay, noise, limits), else ``None``.
        dispersion: The ``[dispersion]`` section (the plant's inertias), else ``None``.
        description: Free text.
        overrides: The ``section.key`` fields replaced by :meth:`with_overrides`
            (named in messages, so a bad value is not blamed on the file).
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
    capture: CaptureSpec | None = None
    approach: ApproachSpec | None = None
    digital: DigitalSpec | None = None
    dispersion: DispersionSpec | None = None
    description: str | None = None
    overrides: tuple[str, ...] = field(default=(), compare=False)

    @property
    def where(self) -> str:
        """The scenario's file (or name), and the fields overridden since, for messages."""
        where = str(self.path) if self.path is not None else self.name
        return f"{where} with overrides {', '.join(self.overrides)}" if self.overrides else where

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
            part, _, key = str(name).partition(".")
            if not key:
                part, key = "", part
            if part and part not in SECTIONS:
                raise ScenarioError(
                    f"{self.where}: override {name!r}: unknown section [{part}];"
                    f"{suggested(part, SECTIONS)} valid sections: {', '.join(SECTIONS)}"
                )
            table = data.setdefault(part, {}) if part else data
            table[key] = _plain(value)
            _check_override(self.where, part, key, table[key])
        names = tuple(dict.fromkeys((*self.overrides, *map(str, overrides))))
        where = f"{self.path if self.path is not None else self.name} with overrides"
        scenario = from_dict(data, self.path, f"{where} {', '.join(names)}")
        return dataclasses.replace(scenario, overrides=names)


def _check_override(where: str, part: str, key: str, value: Any) -> None:
    """One override's value, checked alone so that its message names the override."""
    cls = SECTIONS.get(part)
    specs = {f.name: f for f in dataclasses.fields(cls)} if cls is not None else {}
    if key in specs:
        hint = declared(typing.get_type_hints(cls)[key])
        check_value(
            where, f"override {part}.{key} = {value!r:.80}", hint, specs[key].metadata, value
        )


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
        UnknownNameError: Not a scenario field: an unknown section (the sections are
            listed), an unknown key of a section (its fields are listed), or no
            ``section.`` at all (every field is listed); the closest ones are named.
    """
    section, dot, key = name.partition(".")
    cls = SECTIONS.get(section)
    if dot and cls is None:
        raise UnknownNameError("scenario section", section, SECTIONS, where=f"field {name!r}")
    specs = {f.name: f for f in dataclasses.fields(cls)} if cls is not None else {}
    if key not in specs:
        if not dot:
            raise UnknownNameError("scenario field", name, fields(), hint="a field is SECTION.KEY")
        raise UnknownNameError("scenario field", name, [f"{section}.{k}" for k in specs])
    meta = specs[key].metadata
    return FieldInfo(declared(typing.get_type_hints(cls)[key]), meta["doc"], tuple(meta["choices"]))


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
        if not _exists(path) and path.suffix != ".toml":
            raise UnknownNameError(
                "scenario", text_source, bundled, hint="gjmctl scenarios lists all"
            )
    return parse_scenario(read_text(path, "scenario", ScenarioError), path)


def _exists(path: Path) -> bool:
    """Whether something is at ``path`` (``False`` for a path no file can have)."""
    try:
        return path.exists()
    except (OSError, ValueError):  # a NUL character, a name too long
        return False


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
            sections[key] = check_section(where, key, value)
        elif key in TOP_LEVEL:
            if not isinstance(value, str):
                raise ScenarioError(f"{where}: top-level {key} = {value!r:.80}; expected a string")
        elif isinstance(value, dict):
            raise ScenarioError(
                f"{where}: unknown section [{key}];{suggested(key, SECTIONS)} "
                f"valid sections: {', '.join(SECTIONS)}"
            )
        else:
            raise ScenarioError(
                f"{where}: unknown key {key!r} at top level;{suggested(key, TOP_LEVEL)} "
                f"valid keys: {', '.join(TOP_LEVEL)}"
            )
    for name in ("robot", "initial", "target", "controller", "simulation"):
        if name not in sections:
            raise ScenarioError(f"{where}: missing section [{name}]")
    check_combinations(where, sections)
    check_capture(where, sections)
    name = data.get("name", path.stem if path is not None else "scenario")
    spec = Scenario(name, text or "", path, description=data.get("description"), **sections)
    return spec if text is not None else dataclasses.replace(spec, text=spec.to_toml())


def _table(spec: Any) -> dict[str, Any]:
    """A section dataclass as a TOML table, without the keys left at ``None``."""
    table = {}
    for f in dataclasses.fields(spec):
        value = getattr(spec, f.name)
        if value is not None and not (f.name == "faults" and value == ()):
            table[f.name] = _plain(value)
    return table


def _plain(value: Any) -> Any:
    """Tuples and NumPy arrays as lists, NumPy scalars as Python numbers (for TOML writers)."""
    if isinstance(value, tuple | list):
        return [_plain(item) for item in value]
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if hasattr(value, "tolist") and not isinstance(value, str):  # a NumPy array or scalar
        return _plain(value.tolist())
    return value
