"""The checks :mod:`gjmctl.sim.spec` makes of a scenario's values, once, when it is read.

Every key is checked against its field in :mod:`gjmctl.sim.sections`: its
declared type (``float``, ``int``, ``str``, a tuple of them, or a gain:
a number, a list or a matrix), its allowed words, its length, and its sign
(``positive`` or ``nonnegative`` in the field's metadata). Every number is
finite and at most :data:`MAX_MAGNITUDE` in magnitude — TOML's ``nan`` and
``inf`` are refused everywhere. Then the rules that tie keys together (a
law's own gains, all it needs of them), and the sizes that keep a run bounded:

* at least one and at most :data:`MAX_STEPS` control periods;
* at most :data:`MAX_SUBSTEPS` integrator or servo steps per control period
  (``period / max_step``, ``period / rate_period``), and ``rate_period ≤ period``;
* at most :data:`~gjmctl.sim.coop_rules.MAX_ROBOTS` cooperating robots;
* ``dense_samples`` only on a single robot's held-torque plant, at most
  :data:`MAX_DENSE_SAMPLES`;
* ``[dispersion]`` spreads below 1, not on the discrete-model plant.

Each failure is a :class:`~gjmctl.exceptions.ScenarioError` naming the file
(or the override) and the ``[section] key``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from typing import Any

from gjmctl.control.two_rate import whole_substeps
from gjmctl.exceptions import GainError, ScenarioError, did_you_mean
from gjmctl.sim.coop_rules import check_cooperative
from gjmctl.sim.digital import check_digital
from gjmctl.sim.registry import LAWS, PLANTS
from gjmctl.sim.sections import SECTIONS

#: Most control periods in one run (a record of robot A then has ~0.3 GB).
MAX_STEPS = 1_000_000
#: Most integrator (or servo) steps per control period.
MAX_SUBSTEPS = 10_000
#: Most instants recorded inside one control period (``dense_samples``), and in a run.
MAX_DENSE_SAMPLES = 1000
MAX_DENSE_TOTAL = 10_000_000
#: Largest magnitude of any number in a scenario (beyond it, a typo: gains of 1e300 overflow).
MAX_MAGNITUDE = 1e15


def check_combinations(where: str, sections: dict[str, Any]) -> None:
    """The rules that tie keys together (exactly one of two keys, the law's own gains, sizes)."""
    robot, target = sections["robot"], sections["target"]
    if (robot.model is None) == (robot.arm is None):
        raise ScenarioError(f"{where}: [robot] needs exactly one of 'model' or 'arm'")
    for key in ("task", "package_dirs"):
        if robot.arm is not None and getattr(robot, key) is not None:
            raise ScenarioError(
                f"{where}: [robot] {key} applies to a 'model'; a mounted 'arm' is spatial and "
                "finds its meshes in example-robot-data"
            )
    posed = target.motion not in ("grasp", "cage")  # those two take the pose from the run
    if posed and (target.theta is None) == (target.position is None):
        raise ScenarioError(f"{where}: [target] needs exactly one of 'theta' or 'position'")
    simulation = sections["simulation"]
    if "coop" in sections:
        check_cooperative(where, sections)
    for name in ("controller", "approach"):
        if name in sections:
            check_law_keys(where, name, sections[name])
    if PLANTS[simulation.plant].needs_rate_period and simulation.rate_period is None:
        raise ScenarioError(
            f"{where}: [simulation] plant = {simulation.plant!r} needs rate_period (T1 in s)"
        )
    _check_sizes(where, simulation)
    _check_servo(where, simulation)
    _check_dense(where, simulation, "coop" in sections)
    check_digital(where, sections)
    if sections.get("dispersion") is not None:
        _check_dispersion(where, sections)


def check_law_keys(where: str, section: str, spec: Any) -> None:
    """The gains of ``[section]`` (``[controller]``, ``[approach]``) are its law's, all given.

    Raises:
        ScenarioError: A key the law does not take, or one it needs and lacks (named).
    """
    accepted = LAWS[spec.law].gain_keys
    unknown = sorted(set(spec.gains()) - set(accepted))
    if unknown:
        raise ScenarioError(
            f"{where}: [{section}] keys {unknown} do not apply to law = {spec.law!r}; "
            f"it takes: {', '.join(accepted)}"
        )
    missing = [key for key in LAWS[spec.law].required_keys if key not in spec.gains()]
    if missing:
        raise ScenarioError(
            f"{where}: [{section}] law = {spec.law!r} needs the keys {missing}; "
            f"it takes: {', '.join(accepted)}"
        )


def _check_servo(where: str, simulation: Any) -> None:
    """The torque servos' keys belong to ``servo = 'torque'``, and it to velocity servos."""
    if simulation.servo == "torque" and simulation.plant != "velocity_servo":
        raise ScenarioError(
            f"{where}: [simulation] servo = 'torque' needs plant = 'velocity_servo' "
            f"(plant = {simulation.plant!r} takes torques, not rate commands)"
        )
    for key in ("servo_torque_limit", "servo_sample_period"):
        if simulation.servo != "torque" and getattr(simulation, key) is not None:
            raise ScenarioError(f"{where}: [simulation] {key} needs servo = 'torque'")


def _check_dispersion(where: str, sections: dict[str, Any]) -> None:
    """Spreads below 1 (masses and second moments stay positive); plants the law cannot see into."""
    dispersion, simulation = sections["dispersion"], sections["simulation"]
    for key, value in dataclasses.asdict(dispersion).items():
        if key != "seed" and not value < 1.0:
            raise ScenarioError(
                f"{where}: [dispersion] {key} = {value!r}; a relative spread lies in [0, 1) "
                "(1 or more could make a mass or a second moment of mass zero or negative)"
            )
    if simulation.plant == "discrete_model":
        raise ScenarioError(
            f"{where}: [dispersion] needs plant = 'torque' or 'velocity_servo': the discrete "
            "model (7) evaluates the law on its own states, so the controller would see the "
            "dispersed model"
        )


def _check_dense(where: str, simulation: Any, cooperative: bool) -> None:
    """Dense output: a single robot on the held-torque plant, at most MAX_DENSE_SAMPLES."""
    samples = simulation.dense_samples
    if not samples:
        return
    if simulation.plant != "torque" or cooperative:
        raise ScenarioError(
            f"{where}: [simulation] dense_samples = {samples} records the held-torque plant "
            f"inside each period: it needs plant = 'torque' and one robot (no [coop]), "
            f"not plant = {simulation.plant!r}{' with [coop]' if cooperative else ''}"
        )
    if samples > MAX_DENSE_SAMPLES:
        raise ScenarioError(
            f"{where}: [simulation] dense_samples = {samples}; at most {MAX_DENSE_SAMPLES}"
        )
    total = samples * simulation.duration / simulation.period
    if total > MAX_DENSE_TOTAL:
        raise ScenarioError(
            f"{where}: [simulation] dense_samples = {samples} over {total / samples:.3g} periods "
            f"is {total:.3g} samples; at most {MAX_DENSE_TOTAL:.0e} in a run (fewer samples "
            "or a shorter run)"
        )


def _check_sizes(where: str, simulation: Any) -> None:
    """A run of at least one and at most MAX_STEPS periods, each of at most MAX_SUBSTEPS steps."""
    period, duration = simulation.period, simulation.duration
    steps = duration / period
    if round(steps) < 1:
        raise ScenarioError(
            f"{where}: [simulation] duration = {duration!r} is shorter than one period "
            f"(period = {period!r} s); a run needs at least one control period"
        )
    if steps > MAX_STEPS:
        raise ScenarioError(
            f"{where}: [simulation] duration = {duration!r} with period = {period!r} is "
            f"{steps:.3g} control periods; at most {MAX_STEPS} (shorten the run or lengthen "
            "the period)"
        )
    for key in ("rate_period", "max_step"):
        step = getattr(simulation, key)
        if step is None:
            continue
        if key == "rate_period" and step > period:
            raise ScenarioError(
                f"{where}: [simulation] rate_period = {step!r} is longer than period = "
                f"{period!r}; the servo period T1 divides T"
            )
        if key == "rate_period" and PLANTS[simulation.plant].needs_rate_period:
            try:
                whole_substeps(period, step)
            except GainError as exc:
                raise ScenarioError(f"{where}: [simulation] {exc}") from None
        if period / step > MAX_SUBSTEPS:
            raise ScenarioError(
                f"{where}: [simulation] {key} = {step!r} makes {period / step:.3g} steps per "
                f"period = {period!r}; at most {MAX_SUBSTEPS}"
            )


@functools.cache
def _fields(cls: type) -> tuple[dict[str, dataclasses.Field], dict[str, Any]]:
    """A section dataclass's fields and resolved type hints, made once per class.

    Kept speed trick: resolving the hints at each load is 6 % of a 1 s ``coop_velocity`` run.
    """
    return {f.name: f for f in dataclasses.fields(cls)}, typing.get_type_hints(cls)


def suggested(name: str, valid: Any) -> str:
    """`` did you mean 'x'?`` for an unknown scenario section or key (leading blank), or ``""``."""
    hint = did_you_mean(name, valid)
    return f" {hint}" if hint else ""


def section(where: str, name: str, table: dict[str, Any]) -> Any:
    """One section's table as its dataclass, every key checked (module docstring)."""
    cls = SECTIONS[name]
    specs, hints = _fields(cls)
    values = {}
    for key, value in table.items():
        if key not in specs:
            raise ScenarioError(
                f"{where}: unknown key {key!r} in [{name}];{suggested(key, specs)} "
                f"valid keys: {', '.join(specs)}"
            )
        label = f"[{name}] {key} = {_shown(value)}"
        values[key] = check_value(where, label, declared(hints[key]), specs[key].metadata, value)
    for key, spec in specs.items():
        if key not in values and spec.default is dataclasses.MISSING:
            raise ScenarioError(f"{where}: [{name}] is missing {key!r} ({spec.metadata['doc']})")
    return cls(**values)


def _shown(value: Any) -> str:
    """A value as written in a message: its repr, cut to 80 characters."""
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def declared(hint: Any) -> Any:
    """``X | None`` -> ``X``: the type of a given value."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        members = [arg for arg in typing.get_args(hint) if arg is not type(None)]
        return members[0] if len(members) == 1 else hint
    return hint


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _sign(meta: dict[str, Any], value: float) -> str | None:
    """What is wrong with a number of a field (its sign rule, its size), or ``None``."""
    if meta["positive"] and not 0.0 < value < math.inf:
        return "positive and finite"
    if meta.get("nonnegative") and not 0.0 <= value < math.inf:
        return "≥ 0 and finite"
    if not math.isfinite(value):
        return "finite"
    if abs(value) > MAX_MAGNITUDE:
        return f"at most {MAX_MAGNITUDE:g} in magnitude"
    return None


def check_value(where: str, label: str, kind: Any, meta: dict[str, Any], value: Any) -> Any:
    """One key's value, checked and converted to its field's type (module docstring).

    Raises:
        ScenarioError: Names ``where`` and ``label`` (``[section] key = value``).
    """
    expected = meta["doc"]
    wrong = ScenarioError(f"{where}: {label} has the wrong type; expected {expected}")
    if kind is float:
        if not _is_number(value):
            raise wrong
        value = float(value)
        wrong_sign = _sign(meta, value)
        if wrong_sign:
            raise ScenarioError(f"{where}: {label}; expected {expected} ({wrong_sign})")
    elif kind is int:
        if not _is_number(value):
            raise wrong
        if not abs(value) <= MAX_MAGNITUDE or not float(value).is_integer():
            raise ScenarioError(f"{where}: {label}; expected {expected} (a whole number)")
        if meta["positive"] and value < 1:
            raise ScenarioError(f"{where}: {label}; expected {expected} (a whole number ≥ 1)")
        if meta["nonnegative"] and value < 0:
            raise ScenarioError(f"{where}: {label}; expected {expected} (a whole number ≥ 0)")
        value = int(value)
    elif kind is str:
        if not isinstance(value, str):
            raise wrong
        if meta["choices"] and value not in meta["choices"]:
            raise ScenarioError(f"{where}: {label}; valid values: {', '.join(meta['choices'])}")
        if "\x00" in value:
            raise ScenarioError(f"{where}: {label}; expected {expected} (no NUL character)")
    elif typing.get_origin(kind) is tuple:
        value = _sequence(where, label, kind, meta, value, wrong)
    elif kind == float | tuple[float, ...] | None:  # one number, or a list of them
        one = tuple[float, ...] if isinstance(value, list | tuple) else float
        value = check_value(where, label, one, meta, value)
    else:  # a gain: a number, a diagonal or a matrix
        _gain(where, label, expected, value, wrong)
    return value


def _gain(where: str, label: str, expected: str, value: Any, wrong: Exception) -> None:
    """A number, a list of numbers or a list of lists of numbers, all finite."""
    rows = value if isinstance(value, list) else [value]
    entries = [x for row in rows for x in (row if isinstance(row, list) else [row])]
    if not entries or not all(_is_number(x) for x in entries):
        raise wrong
    if not all(abs(x) <= MAX_MAGNITUDE for x in entries):  # NaN fails too
        raise ScenarioError(
            f"{where}: {label}; expected {expected} (finite numbers, at most {MAX_MAGNITUDE:g})"
        )


def _sequence(where: str, label: str, kind: Any, meta: dict, value: Any, wrong: Exception) -> Any:
    if not isinstance(value, list | tuple):
        raise wrong
    item = typing.get_args(kind)[0]
    if item is float:
        if not all(_is_number(x) for x in value):
            raise ScenarioError(f"{where}: {label}; expected {meta['doc']} (numbers)")
        if meta["size"] is not None and len(value) != meta["size"]:
            raise ScenarioError(
                f"{where}: {label}; expected {meta['doc']} ({meta['size']} numbers, "
                f"got {len(value)})"
            )
        for x in value:
            wrong_sign = _sign(meta, float(x))
            if wrong_sign:
                raise ScenarioError(f"{where}: {label}; expected {meta['doc']} (each {wrong_sign})")
        return tuple(float(x) for x in value)
    if item is dict[str, Any] or typing.get_origin(item) is dict:
        if not all(isinstance(x, dict) for x in value):
            raise ScenarioError(f"{where}: {label}; expected {meta['doc']}")
        return tuple(dict(x) for x in value)
    if typing.get_origin(item) is tuple:
        return tuple(_sequence(where, label, item, {**meta, "size": None}, x, wrong) for x in value)
    if item is str:
        if not all(isinstance(x, str) and "\x00" not in x for x in value):
            raise ScenarioError(f"{where}: {label}; expected {meta['doc']} (strings)")
    return tuple(value)
