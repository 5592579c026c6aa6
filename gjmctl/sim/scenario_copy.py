"""An editable copy of a scenario file (``gjmctl scenarios --copy NAME``).

The copy is the file's text as written, its comments kept, written atomically
(:func:`gjmctl.file_io.write_atomically`: never over a folder, a FIFO or a device).
A model path the scenario writes relative to its own folder (``[robot] model``,
``[coop] models``) is rewritten relative to the copy's folder, so that the copy
loads the same URDF; bundled model names (``model = "sixdof"``, what the bundled
scenarios use) and ``arm =`` need no path and are kept as they are.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any

import tomli_w

from gjmctl.descriptions import BUNDLED_MODELS
from gjmctl.exceptions import OutputError
from gjmctl.file_io import check_output, plain_file_name, write_atomically
from gjmctl.sim.spec import Scenario, load_scenario, parse_scenario


def copy_target(destination: str | os.PathLike | None, stem: str) -> Path:
    """Where a copy of scenario ``stem`` goes.

    Args:
        destination: A file; or a folder (an existing one, or a path ending in
            ``/``) to hold ``STEM.toml``; ``None``: ``STEM.toml`` in the working folder.
        stem: The scenario file's name without ``.toml``.
    """
    name = plain_file_name(stem, ".toml", "scenario")
    if destination is None:
        return Path(name)
    text = os.fspath(destination)
    if text.endswith(("/", os.sep)) or os.path.isdir(text):
        return Path(text) / name
    return Path(text)


def copy_scenario(source: str | Path, destination: str | os.PathLike | None = None) -> Path:
    """Write an editable copy of a scenario (module docstring); returns the file written.

    Args:
        source: A bundled scenario name or a TOML file.
        destination: As :func:`copy_target`.

    Raises:
        UnknownNameError: Not a bundled scenario nor a file (the closest are named).
        ScenarioError: The scenario does not load.
        OutputError: The copy cannot be written there (a folder, a FIFO, ..., or the
            scenario's own file).
    """
    scenario = load_scenario(source)
    stem = scenario.path.stem if scenario.path is not None else scenario.name
    target = copy_target(destination, stem)
    check_output(target, "scenario copy", f"{stem}.toml")
    if scenario.path is not None and _same_file(target, scenario.path):
        raise OutputError(f"the copy {target} would be the scenario itself; give another file")
    text = _moved_text(scenario, target)
    write_atomically(target, lambda stream: stream.write(text.encode()))
    return target


def _same_file(one: Path, other: Path) -> bool:
    try:
        return os.path.samefile(one, other)
    except OSError:  # one of them is missing
        return False


def _model_paths(scenario: Scenario) -> list[str]:
    """The model names and paths the scenario writes."""
    models = [scenario.robot.model] if scenario.robot.model is not None else []
    if scenario.coop is not None and scenario.coop.models:
        models.extend(scenario.coop.models)
    return list(dict.fromkeys(models))


def _moved_text(scenario: Scenario, target: Path) -> str:
    """The scenario's text, its relative model paths rewritten for a file at ``target``."""
    moved: dict[str, str] = {}
    folder = target.parent.resolve()
    for model in _model_paths(scenario):
        if model in BUNDLED_MODELS or Path(model).is_absolute():
            continue
        found = scenario.resolve(model)
        if found == model:  # not beside the scenario: read from the working folder, as before
            continue
        file = Path(found).resolve()
        try:
            moved[model] = Path(os.path.relpath(file, folder)).as_posix()
        except ValueError:  # another drive
            moved[model] = str(file)
    moved = {old: new for old, new in moved.items() if old != new}
    if not moved:
        return scenario.text
    text = scenario.text
    for old, new in moved.items():
        literal = tomli_w.dumps({"v": new}).split("=", 1)[1].strip()
        for quote in ('"', "'"):
            text = text.replace(f"{quote}{old}{quote}", literal)
    copy = parse_scenario(text, target)
    if _model_paths(copy) != [moved.get(model, model) for model in _model_paths(scenario)]:
        text = _rewritten(scenario.text, moved)  # a path written with escapes: no comments then
    return text


def _rewritten(text: str, moved: dict[str, str]) -> str:
    """The TOML written anew with the model paths of ``moved`` replaced."""
    data: dict[str, Any] = tomllib.loads(text)
    robot = data.get("robot", {})
    if robot.get("model") in moved:
        robot["model"] = moved[robot["model"]]
    coop = data.get("coop", {})
    if isinstance(coop.get("models"), list):
        coop["models"] = [moved.get(model, model) for model in coop["models"]]
    return tomli_w.dumps(data)
