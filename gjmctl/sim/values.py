"""The value language of ``--set FIELD=VALUES``: which fields may be set, how values are read.

A sweep (``gjmctl sweep --set``, :func:`gjmctl.sweep`) takes every value as a point
of its grid; ``gjmctl run --set`` and ``gjmctl design --set`` take one value a field.

Fields and values
    A field is ``section.key`` of the scenario schema, e.g. ``controller.kL``
    or ``initial.theta``. Values are parsed as data, never evaluated: a
    comma-separated list of numbers (``1e4,5e4,1e5``), of bracketed lists for
    vector fields, written as in TOML (``[0,0,0],[0.1, 0, 0]``), of bare words
    or TOML strings for string fields (``transpose,inverse``, ``"inverse"``),
    or the random form
    ``random:N[:seed=S][:low=A:high=B | :spread=D]``: N samples drawn with
    ``numpy.random.default_rng(S)`` (``S`` = 0 when omitted), each component
    uniform in [A, B] (default [−π, π], meant for angles), or, with
    ``spread``, uniform in ±D around the scenario's own value. A vector
    field's samples have the shape of its value in the scenario (for
    ``initial.theta_dot`` and ``target.theta`` when absent: that of
    ``initial.theta``).

Types
    A value keeps its field's type: numbers of an integer field (such as
    ``coop.robots``) are stored as ints, a non-whole number there is an
    error; every other number, in lists too, is stored as a float (so a
    point's id, which hashes its parameters, does not depend on whether
    ``1e4`` or ``10000`` was written).
"""

from __future__ import annotations

import json
import math
import re
import tomllib
import typing
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from gjmctl.exceptions import SweepError, UnknownNameError
from gjmctl.sim.spec import Scenario, field_info
from gjmctl.sim.spec import fields as spec_fields

RANDOM_KEYS = ("seed", "low", "high", "spread")
#: Most samples one ``random:N`` may ask for.
MAX_SAMPLES = 100_000
_RANDOM_FORM = "random:N[:seed=S][:low=A:high=B | :spread=D]"
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*")


class FieldKind(NamedTuple):
    """What a field accepts."""

    types: tuple[type, ...]
    """The accepted Python types (``int``, ``float``, ``list``, ``str``)."""
    description: str
    """The expected value in words, for messages."""
    choices: tuple[str, ...]
    """The valid words of a string field with a fixed set of them (else empty)."""

    @property
    def integer(self) -> bool:
        """Whether the field takes whole numbers only."""
        return int in self.types and float not in self.types


NUMBER = (int, float)


def fields() -> list[str]:
    """Every field a sweep can set, as ``section.key``: the scenario spec's fields."""
    return list(spec_fields())


def field_kind(field: str) -> FieldKind:
    """The Python types, description and choices of a ``section.key`` field of the spec.

    Raises:
        UnknownNameError: Not one of :func:`fields` (lists the valid ones).
    """
    try:
        info = field_info(field)
    except UnknownNameError:
        raise UnknownNameError("field", field, fields(), "the sweep") from None
    return FieldKind(_python_types(info.kind), info.description, info.choices)


def _python_types(kind: Any) -> tuple[type, ...]:
    """The types a sweep value of a field of declared type ``kind`` may have."""
    if kind is float:
        return NUMBER
    if kind in (int, str):
        return (kind,)
    if typing.get_origin(kind) is tuple:
        return (list,)
    return (*NUMBER, list)  # a gain: a number, a diagonal or a matrix


def axis_values(scenario: Scenario, field: str, spec: Sequence[Any] | str | float) -> list[Any]:
    """The checked values of one field: parsed from a string, or given as a list or one value.

    Raises:
        UnknownNameError: An unknown field (lists the valid ones).
        SweepError: A value cannot be parsed or has the wrong type for its field.
    """
    kind = field_kind(field)
    if isinstance(spec, str):
        values = parse_values(scenario, field, spec)
    elif isinstance(spec, (list, tuple)):
        values = [normalize(field, value) for value in spec]
    else:
        values = [normalize(field, spec)]
    if not values:
        raise SweepError(f"{field}: no values")
    for value in values:
        _check_value(field, kind, value)
    return values


def parse_values(scenario: Scenario, field: str, text: str) -> list[Any]:
    """Parse one ``--set`` value string (numbers, lists, words or ``random:``) as data.

    Raises:
        UnknownNameError: An unknown field (lists the valid ones).
        SweepError: The text is not one of the forms of the module docstring,
            or a number does not fit an integer field.
    """
    text = text.strip()
    if text.startswith("random:") or text == "random":
        return _random_values(scenario, field, text)
    tokens = _split_top_level(field, text)
    return [normalize(field, _parse_token(field, token)) for token in tokens]


def normalize(field: str, value: Any) -> Any:
    """Plain Python data of the field's type: ints for an integer field, else floats.

    Lists are normalized item by item (their numbers as floats); strings and
    booleans pass through (a boolean is then rejected by the type check).

    Raises:
        UnknownNameError: An unknown field.
        SweepError: A non-whole number for an integer field.
    """
    if field_kind(field).integer and _is_number(value):
        if not float(value).is_integer():
            raise SweepError(f"{field} = {value!r}: expected a whole number")
        return int(value)
    return _plain(value)


def _plain(value: Any) -> Any:
    """Plain Python data: numbers as floats, lists of them, strings."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(item) for item in list(value)]
    return value


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def _split_top_level(field: str, text: str) -> list[str]:
    tokens, depth, current = [], 0, []
    for character in text:
        if character == "[":
            depth += 1
        elif character == "]":
            depth -= 1
            if depth < 0:
                raise SweepError(f"{field}={text!r}: unbalanced ']'")
        if character == "," and depth == 0:
            tokens.append("".join(current).strip())
            current = []
        else:
            current.append(character)
    if depth != 0:
        raise SweepError(f"{field}={text!r}: unbalanced '['")
    tokens.append("".join(current).strip())
    if any(not token for token in tokens):
        raise SweepError(f"{field}={text!r}: empty value (two commas in a row, or a trailing one)")
    return tokens


def _parse_token(field: str, token: str) -> Any:
    if token.startswith("["):
        try:
            return json.loads(token)
        except json.JSONDecodeError as exc:
            return _toml_value(field, token, f"is not a list of numbers: {exc}")
    if token.startswith(('"', "'")):
        return _toml_value(field, token, "is not a TOML string")
    try:
        return float(token)
    except ValueError:
        pass
    if _WORD.fullmatch(token):
        return token
    raise SweepError(
        f"{field}: cannot read {token!r}; expected a number, a [list], a word or random:N:seed=S"
    )


def _toml_value(field: str, token: str, problem: str) -> Any:
    """A value written as in a TOML file (``[1_000, 2e3,]``, ``"inverse"``), else ``problem``."""
    try:
        return tomllib.loads(f"value = {token}")["value"]
    except tomllib.TOMLDecodeError:
        raise SweepError(f"{field}: {token!r} {problem}") from None


def _random_options(field: str, text: str) -> tuple[int, dict[str, float]]:
    """The sample count and the options of a ``random:`` form."""
    parts = text.split(":")
    if len(parts) < 2 or not parts[1].strip().isdecimal() or not 1 <= int(parts[1]) <= MAX_SAMPLES:
        raise SweepError(
            f"{field}={text!r}: expected {_RANDOM_FORM} with a sample count 1 ≤ N ≤ {MAX_SAMPLES}"
        )
    options: dict[str, float] = {}
    for part in parts[2:]:
        key, equals, value = part.partition("=")
        key = key.strip()
        if not equals or key not in RANDOM_KEYS:
            raise SweepError(
                f"{field}={text!r}: unknown option {part!r}; expected {_RANDOM_FORM} "
                f"(options: {', '.join(RANDOM_KEYS)})"
            )
        if key in options:
            raise SweepError(f"{field}={text!r}: option {key!r} given twice")
        try:
            options[key] = int(value) if key == "seed" else float(value)
        except ValueError as exc:
            kind = "an integer" if key == "seed" else "a number"
            raise SweepError(f"{field}={text!r}: {key}={value!r} is not {kind}") from exc
        if key == "seed" and options[key] < 0:
            raise SweepError(f"{field}={text!r}: seed={value!r}; expected an integer ≥ 0")
        if not math.isfinite(options[key]) or (key == "spread" and options[key] < 0):
            bound = "a finite number ≥ 0" if key == "spread" else "a finite number"
            raise SweepError(f"{field}={text!r}: {key}={value!r}; expected {bound}")
    if "spread" in options and ({"low", "high"} & set(options)):
        raise SweepError(f"{field}={text!r}: give either spread or low/high, not both")
    return int(parts[1]), options


def _random_values(scenario: Scenario, field: str, text: str) -> list[Any]:
    count, options = _random_options(field, text)
    kind = field_kind(field)
    types = set(kind.types)
    if not types & {int, float, list}:
        raise SweepError(f"{field}: random values apply to numeric fields only")
    if kind.integer:
        raise SweepError(f"{field}: random values are real numbers; {field} takes whole numbers")
    section, key = field.split(".", 1)
    current = scenario.section(section).get(key)
    if current is None and field in ("initial.theta_dot", "target.theta"):
        current = [0.0] * len(scenario.section("initial")["theta"])
    if current is None and "spread" in options:
        raise SweepError(f"{field}: spread needs a value of {field} in the scenario")
    if current is None and list in types and not types & {int, float}:
        raise SweepError(f"{field}: the scenario has no value to take the sample size from")
    shape = np.shape(current) if current is not None else ()
    rng = np.random.default_rng(int(options.get("seed", 0)))
    if "spread" in options:
        spread = options["spread"]
        samples = np.asarray(current, float) + rng.uniform(-spread, spread, (count, *shape))
    else:
        low, high = options.get("low", -math.pi), options.get("high", math.pi)
        if not low < high:
            raise SweepError(f"{field}={text!r}: needs low < high")
        samples = rng.uniform(low, high, (count, *shape))
    return [_plain(sample.tolist()) for sample in samples]


def _check_value(field: str, kind: FieldKind, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, kind.types):
        raise SweepError(f"{field} = {value!r} has the wrong type; expected {kind.description}")
    if isinstance(value, list) and not _numeric_list(value):
        raise SweepError(f"{field} = {value!r:.80}: expected {kind.description} (finite numbers)")
    if _is_number(value) and not math.isfinite(value):
        raise SweepError(f"{field} = {value!r}: expected {kind.description} (a finite number)")
    if kind.choices and value not in kind.choices:
        raise SweepError(f"{field} = {value!r}; valid values: {', '.join(kind.choices)}")


def _numeric_list(value: list) -> bool:
    return all(
        _numeric_list(item) if isinstance(item, list) else _is_number(item) and math.isfinite(item)
        for item in value
    )
