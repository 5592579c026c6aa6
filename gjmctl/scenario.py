"""Scenario files (TOML): robot, initial state, target or trajectory, controller, plant.

A scenario is validated when it is loaded: an unknown section or key, a value
of the wrong type or a missing required key raises :class:`ScenarioError`
naming the file, the key and what was expected (the valid keys for an
unknown one). Gains are validated by the controllers themselves. The bundled
scenarios are in ``scenarios/``; ``gjmctl scenarios`` lists them.

Sections and keys (units in brackets; ``[]`` = list of numbers):

``[robot]``
    ``model`` (bundled name or URDF path, relative to the scenario file) or
    ``arm`` (example-robot-data arm) with ``base_mass`` [kg],
    ``base_inertia`` [kg·m²] (3 principal moments), ``base_size`` [m];
    ``frame`` (optional controlled frame).
``[initial]``
    ``theta`` [rad], ``theta_dot`` [rad/s] (default 0), ``base_position`` [m],
    ``base_rpy`` [rad] (default identity).
``[target]``
    Either ``theta`` [rad] (the target is the controlled-frame pose at these
    angles with the base at its initial pose) or ``position`` [m] and ``rpy``
    [rad]. With ``motion = "straight_line"`` the controlled point moves from
    its initial position to the target along a straight line with
    ``profile`` (``minimum_jerk`` or ``trapezoidal``) over ``duration`` [s]
    starting at ``start_time`` [s]; the orientation is held
    (``orientation = "hold"``) or slerped to the target (``"slerp"``).
    ``motion = "stationary"`` (default) jumps to the target at t = 0.
``[controller]``
    ``law``: ``transpose`` (18), ``tracking`` (38) or ``inverse``; gains
    ``kL``, ``kA`` (scalars), ``KL``, ``KA`` (scalar, diagonal list or
    matrix), saturations ``eL_max`` [m], ``eA_max`` [-]; for ``tracking``
    ``alphaL``, ``alphaA``, ``gammaL``, ``gammaA``; for ``inverse``
    ``Kp``, ``Kd``, ``damping``.
``[simulation]``
    ``period`` T [s], ``duration`` [s], ``plant``: ``torque`` (held-torque,
    the plant of record), ``velocity_servo`` (two-rate (40), needs
    ``rate_period`` T1 [s]) or ``discrete_model`` (7); ``max_step`` [s] of
    the integrator; ``servo_time_constant`` [s] (0 = ideal servo).
``[coop]`` (optional: a cooperative run, :mod:`gjmctl.coop.simulate`)
    ``robots`` M copies of ``[robot] model`` hold a disc of
    ``object_diameter`` [m], ``object_mass`` [kg], ``object_izz`` [kg·m²]
    (``object_thickness`` [m]) whose CoM starts at ``object_position`` [m],
    ``object_rpy`` [rad]; robot h grasps the rim at ``grasp_angles[h]``
    [rad] (default 2πh/M) and starts at ``thetas[h]`` [rad] (default
    ``[initial] theta``); ``shares`` A_h (default 1/M, must sum to 1);
    ``damping`` ``"gjm"`` (Jʰθ̇ʰ) or ``"measured"``; ``faults`` a list of
    ``{robot = h, time = t, mode = "limp" | "lock"}`` (h from 0, t [s]).
    With ``[simulation] plant = "velocity_servo"`` (and ``rate_period``)
    each robot runs the two-rate model (47)(48) with the disturbance
    observer (50) of time constant ``observer_time_constant`` [s] (default
    1.0); ``object_wrench`` (6 numbers [F; τ], world axes, about the object
    CoM [N, N·m]) applies a constant external wrench to the object (tests).
    The controlled point is the object CoM; ``[target]`` needs ``position``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tomllib

from gjmctl.exceptions import ScenarioError, UnknownNameError
from gjmctl.models import bundled_dir

NUMBER = (int, float)
#: section -> key -> (accepted types, required, description of the expected value).
SCHEMA: dict[str, dict[str, tuple[tuple[type, ...], bool, str]]] = {
    "": {
        "name": ((str,), False, "a string"),
        "description": ((str,), False, "a string"),
    },
    "robot": {
        "model": ((str,), False, "a bundled model name or URDF path"),
        "arm": ((str,), False, "an example-robot-data arm name"),
        "frame": ((str,), False, "a frame name"),
        "base_mass": (NUMBER, False, "a mass in kg"),
        "base_inertia": ((list,), False, "three principal moments in kg·m²"),
        "base_size": ((list,), False, "three box edges in m"),
    },
    "initial": {
        "theta": ((list,), True, "a list of joint angles in rad"),
        "theta_dot": ((list,), False, "a list of joint rates in rad/s"),
        "base_position": ((list,), False, "a position [x, y, z] in m"),
        "base_rpy": ((list,), False, "roll, pitch, yaw in rad"),
    },
    "target": {
        "theta": ((list,), False, "joint angles in rad whose frame pose is the target"),
        "position": ((list,), False, "a position [x, y, z] in m"),
        "rpy": ((list,), False, "roll, pitch, yaw in rad"),
        "motion": ((str,), False, '"stationary" or "straight_line"'),
        "profile": ((str,), False, '"minimum_jerk" or "trapezoidal"'),
        "orientation": ((str,), False, '"hold" or "slerp"'),
        "start_time": (NUMBER, False, "a time in s"),
        "duration": (NUMBER, False, "a duration in s"),
    },
    "controller": {
        "law": ((str,), True, '"transpose", "tracking" or "inverse"'),
        "kL": (NUMBER, False, "a positive number"),
        "kA": (NUMBER, False, "a positive number"),
        "KL": ((*NUMBER, list), False, "a number, a diagonal or a matrix"),
        "KA": ((*NUMBER, list), False, "a number, a diagonal or a matrix"),
        "eL_max": (NUMBER, False, "a positive length in m"),
        "eA_max": (NUMBER, False, "a positive number"),
        "alphaL": (NUMBER, False, "a number ≥ 0"),
        "alphaA": (NUMBER, False, "a number ≥ 0"),
        "gammaL": (NUMBER, False, "a number in [0, 1)"),
        "gammaA": (NUMBER, False, "a number in [0, 1)"),
        "Kp": (NUMBER, False, "a positive number [1/s²]"),
        "Kd": (NUMBER, False, "a positive number [1/s]"),
        "damping": (NUMBER, False, "a damping λ ≥ 0 for least squares"),
    },
    "simulation": {
        "period": (NUMBER, True, "the control period T in s"),
        "duration": (NUMBER, True, "the run length in s"),
        "plant": ((str,), False, '"torque", "velocity_servo" or "discrete_model"'),
        "rate_period": (NUMBER, False, "the servo period T1 in s"),
        "max_step": (NUMBER, False, "the integrator's largest step in s"),
        "servo_time_constant": (NUMBER, False, "a time constant in s (0 = ideal)"),
    },
    "coop": {
        "robots": ((int,), True, "the number of robots M (copies of [robot] model)"),
        "object_diameter": (NUMBER, True, "the disc diameter in m"),
        "object_mass": (NUMBER, True, "the object mass in kg"),
        "object_izz": (NUMBER, True, "the object Izz in kg·m²"),
        "object_thickness": (NUMBER, False, "the disc thickness in m"),
        "object_position": ((list,), False, "the object CoM position [x, y, z] in m"),
        "object_rpy": ((list,), False, "the object roll, pitch, yaw in rad"),
        "grasp_angles": ((list,), False, "one rim angle per robot in rad"),
        "shares": ((list,), False, "one share A_h per robot (numbers summing to 1)"),
        "thetas": ((list,), False, "one list of joint angles per robot in rad"),
        "damping": ((str,), False, '"gjm" or "measured"'),
        "faults": ((list,), False, "inline tables {robot = h, time = t, mode = 'limp'}"),
        "observer_time_constant": (NUMBER, False, "the observer time constant Tf in s"),
        "object_wrench": ((list,), False, "an external wrench [F; τ] on the object in N, N·m"),
    },
}
REQUIRED_SECTIONS = ("robot", "initial", "target", "controller", "simulation")
CHOICES = {
    ("target", "motion"): ("stationary", "straight_line"),
    ("target", "profile"): ("minimum_jerk", "trapezoidal"),
    ("target", "orientation"): ("hold", "slerp"),
    ("controller", "law"): ("transpose", "tracking", "inverse"),
    ("simulation", "plant"): ("torque", "velocity_servo", "discrete_model"),
    ("coop", "damping"): ("gjm", "measured"),
}


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes:
        name: Scenario name (file stem unless given).
        text: The TOML text it was read from (recorded with every run).
        path: The file, or ``None`` when built from text.
        data: The parsed tables, by section.
    """

    name: str
    text: str
    path: Path | None
    data: dict[str, Any]

    def section(self, name: str) -> dict[str, Any]:
        """One section's table (empty if absent)."""
        return self.data.get(name, {})

    def resolve(self, relative: str) -> str:
        """A path written in the scenario, taken relative to the scenario's folder."""
        if self.path is None or Path(relative).is_absolute():
            return relative
        candidate = self.path.parent / relative
        return str(candidate) if candidate.exists() else relative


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
        text = path.read_text()
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario {path}: {exc.strerror}") from exc
    return parse_scenario(text, path)


def parse_scenario(text: str, path: Path | None = None) -> Scenario:
    """Validate scenario TOML text (``path`` is used in messages and for relative paths)."""
    where = str(path) if path is not None else "<scenario text>"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where} is not valid TOML: {exc}") from exc
    sections = [name for name in SCHEMA if name]
    for key, value in data.items():
        if isinstance(value, dict):
            if key not in SCHEMA or not key:
                raise ScenarioError(
                    f"{where}: unknown section [{key}]; valid sections: {', '.join(sections)}"
                )
            _check_table(where, key, value)
        else:
            _check_table(where, "", {key: value})
    for name in REQUIRED_SECTIONS:
        if name not in data:
            raise ScenarioError(f"{where}: missing section [{name}]")
    robot = data["robot"]
    if ("model" in robot) == ("arm" in robot):
        raise ScenarioError(f"{where}: [robot] needs exactly one of 'model' or 'arm'")
    target = data["target"]
    if ("theta" in target) == ("position" in target):
        raise ScenarioError(f"{where}: [target] needs exactly one of 'theta' or 'position'")
    name = data.get("name", path.stem if path is not None else "scenario")
    return Scenario(name, text, path, data)


def _check_table(where: str, section: str, table: dict[str, Any]) -> None:
    schema = SCHEMA[section]
    label = f"[{section}]" if section else "top level"
    for key, value in table.items():
        if key not in schema:
            raise ScenarioError(
                f"{where}: unknown key {key!r} in {label}; valid keys: {', '.join(schema)}"
            )
        types, _, expected = schema[key]
        if isinstance(value, bool) or not isinstance(value, types):
            raise ScenarioError(
                f"{where}: {label} {key} = {value!r} has the wrong type; expected {expected}"
            )
        choices = CHOICES.get((section, key))
        if choices and value not in choices:
            raise ScenarioError(
                f"{where}: {label} {key} = {value!r}; valid values: {', '.join(choices)}"
            )
    for key, (_, required, expected) in schema.items():
        if required and key not in table:
            raise ScenarioError(f"{where}: {label} is missing {key!r} ({expected})")
