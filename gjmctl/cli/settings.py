"""``--set SECTION.KEY=VALUE``: scenario fields set on the command line.

``gjmctl run`` and ``gjmctl design`` take one value a field (:func:`load_with_settings`);
``gjmctl sweep`` takes several, the axes of its grid. All three read the text of a
value with the one value language of :mod:`gjmctl.sim.values` (numbers, TOML lists and
strings, bare words, ``random:``), and the scenario checks every value as it checks the
file (:meth:`gjmctl.sim.spec.Scenario.with_overrides`); the record keeps the scenario
with its values set (``meta["scenario_text"]``, which replays the run) and the fields set
(``meta["scenario_overrides"]``).

Nothing here imports the simulation until a command runs (``gjmctl run`` loads no sweep
module: :mod:`gjmctl.sim.values` sits below the sweep package).
"""

from __future__ import annotations

import argparse
import shlex
from collections.abc import Sequence
from typing import TYPE_CHECKING

from gjmctl.exceptions import ScenarioError

if TYPE_CHECKING:
    from gjmctl.sim.spec import Scenario

#: The form of one ``--set`` of ``gjmctl run`` and ``gjmctl design``, for messages.
ONE_VALUE = "SECTION.KEY=VALUE"


def add_set_argument(parser: argparse.ArgumentParser) -> None:
    """``--set SECTION.KEY=VALUE`` (repeatable), one value a field."""
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar=ONE_VALUE,
        help="set a scenario field, checked as in the file, e.g. simulation.duration=2 or "
        "'initial.theta=[0.1, 0.2, 0.3]' (repeat for several fields)",
    )


def split_settings(items: Sequence[str], form: str, example: str) -> dict[str, str]:
    """``["controller.kL=1e4,5e4", ...]`` as ``{"controller.kL": "1e4,5e4"}``, the text unread.

    Args:
        items: The ``--set`` arguments, in order.
        form: Their form for messages (``FIELD=VALUES``, :data:`ONE_VALUE`).
        example: An example for messages, e.g. ``simulation.duration=2``.

    Raises:
        ScenarioError: An item without ``=`` or a field, or a field given twice.
    """
    settings: dict[str, str] = {}
    for item in items:
        field, equals, text = item.partition("=")
        field = field.strip()
        if not equals or not field:
            raise ScenarioError(f"--set {item!r}: expected {form}, e.g. {example}")
        if field in settings:
            several = "put all its values in one" if "VALUES" in form else "give it once"
            raise ScenarioError(f"--set {field} is given twice; {several}")
        settings[field] = text
    return settings


def load_with_settings(source: str, items: Sequence[str], command: str) -> Scenario:
    """The scenario ``source`` (bundled name or TOML file) with its ``--set`` values.

    Args:
        source: The scenario argument.
        items: The ``--set SECTION.KEY=VALUE`` arguments.
        command: The subcommand (``run``, ``design``), named in messages.

    Raises:
        UnknownNameError: An unknown scenario, section or field (the closest are named).
        ScenarioError: An item not of the form ``SECTION.KEY=VALUE``, several values
            for one field (a sweep's job: the line says how), or a value the scenario
            does not take (named with the field and what it expects).
        SweepError: A value that cannot be read (an unbalanced ``[``, ...).
    """
    from gjmctl.sim.spec import field_info, load_scenario

    scenario = load_scenario(source)
    settings = split_settings(items, ONE_VALUE, "simulation.duration=2")
    if not settings:
        return scenario
    from gjmctl.sim.values import parse_values

    overrides = {}
    for field, text in settings.items():
        field_info(field)  # an unknown section or key: did you mean
        values = parse_values(scenario, field, text)
        if len(values) != 1:
            setting = shlex.quote(f"{field}={text}")
            raise ScenarioError(
                f"--set {setting}: {len(values)} values; gjmctl {command} takes one value "
                f"a field (a run per value: gjmctl sweep {shlex.quote(source)} --set {setting} "
                "-o DIR)"
            )
        overrides[field] = values[0]
    return scenario.with_overrides(overrides)
