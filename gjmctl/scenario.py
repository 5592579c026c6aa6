"""Scenario files: the typed spec now lives in :mod:`gjmctl.sim.spec` (this module re-exports it).

``SCHEMA``, ``CHOICES`` and ``NUMBER`` describe the spec's fields in the
shape the sweep's value language reads until it asks the spec directly.
"""

from __future__ import annotations

import dataclasses
import typing

from gjmctl.exceptions import ScenarioError
from gjmctl.sim.spec import (
    SECTIONS,
    Scenario,
    _declared,
    bundled_scenarios,
    load_scenario,
    parse_scenario,
)

NUMBER = (int, float)


def _types(hint: typing.Any) -> tuple[type, ...]:
    kind = _declared(hint)
    if kind is float:
        return NUMBER
    if kind in (int, str):
        return (kind,)
    if typing.get_origin(kind) is tuple:
        return (list,)
    return (*NUMBER, list)


SCHEMA = {
    "": {"name": ((str,), False, "a string"), "description": ((str,), False, "a string")},
    **{
        section: {
            f.name: (
                _types(typing.get_type_hints(cls)[f.name]),
                f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING,
                f.metadata["doc"],
            )
            for f in dataclasses.fields(cls)
        }
        for section, cls in SECTIONS.items()
    },
}
CHOICES = {
    (section, f.name): f.metadata["choices"]
    for section, cls in SECTIONS.items()
    for f in dataclasses.fields(cls)
    if f.metadata["choices"]
}

__all__ = [
    "CHOICES",
    "NUMBER",
    "SCHEMA",
    "Scenario",
    "ScenarioError",
    "bundled_scenarios",
    "load_scenario",
    "parse_scenario",
]
