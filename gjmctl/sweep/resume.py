"""Resuming a sweep: which finished points to trust, and the scenario text their ids hash.

A point is finished when its row file ``runs/<id>.json`` holds a row. A sweep run again
in the same folder trusts a finished point only after reopening its record
(``runs/<id>.npz``, with :func:`gjmctl.load_run`: a regular file, a zip whose every
entry matches its CRC-32, a record's meta and channels; a point that failed before its
run started has none): a point whose record is missing or damaged, or whose row file
is there but damaged, is run again, and one :class:`ResumeWarning` says which
(:func:`finished_rows`). Reopening reads every record once: about 10 ms for a 3.8 MB
record (the 4000 periods of ``sixdof_basic``).

Point ids hash the scenario text; :func:`resumed_scenario` keeps an earlier sweep's
text where only its words differ, so that its points keep their ids.
"""

from __future__ import annotations

import dataclasses
import json
import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from gjmctl.exceptions import GjmctlError, RunRecordError, SweepError
from gjmctl.file_io import read_text
from gjmctl.record import load_run
from gjmctl.sim.spec import Scenario, parse_scenario
from gjmctl.sweep.point import SweepPoint
from gjmctl.sweep.table import read_row

#: Damaged files a :class:`ResumeWarning` names; it counts the others.
NAMED = 5


class ResumeWarning(UserWarning):
    """Finished points of a resumed sweep are run again: their files were missing or damaged."""


def finished_rows(directory: Path, points: Sequence[SweepPoint]) -> dict[str, dict[str, Any]]:
    """The rows of the points finished in ``directory`` whose records reopen (module doc).

    Args:
        directory: The sweep folder.
        points: The sweep's points.

    Returns:
        Point id -> its row, for the points not to run again.

    Warns:
        ResumeWarning: One, naming the files of the finished points run again.
    """
    rows: dict[str, dict[str, Any]] = {}
    damaged: list[str] = []
    for point in points:
        path = directory / "runs" / f"{point.id}.json"
        row = read_row(path)
        if row is None:
            if os.path.lexists(path):  # a row file, not a row: the point is not finished
                damaged.append(f"runs/{path.name} is not a readable row")
            continue
        problem = _record_problem(directory, row)
        if problem is None:
            rows[point.id] = row
        else:
            damaged.append(problem)
    if damaged:
        more = len(damaged) - NAMED
        named = "; ".join(damaged[:NAMED]) + (f"; and {more} more" if more > 0 else "")
        warnings.warn(
            f"{directory}: {len(damaged)} finished point{'s' if len(damaged) > 1 else ''} "
            f"run again: {named}",
            ResumeWarning,
            stacklevel=3,
        )
    return rows


def _record_problem(directory: Path, row: dict[str, Any]) -> str | None:
    """What is wrong with a finished point's record, or ``None`` (none needed, or it reopens)."""
    name = row.get("record")
    if not name:
        return None
    path = directory / name
    if not os.path.lexists(path):
        return f"{name} is missing"
    try:
        load_run(path)
    except RunRecordError as exc:
        return str(exc).replace(str(path), name)
    return None


def resumed_scenario(directory: Path, scenario: Scenario) -> Scenario:
    """The scenario with the text of an earlier sweep in ``directory`` when only words differ.

    Point ids hash the scenario text. When the folder holds a sweep of a
    scenario whose text differs from ``scenario``'s only in comments and its
    ``description`` (the same spec otherwise), that sweep's text is kept, so
    its points keep their ids and resume instead of running again.
    """
    try:
        stored = json.loads(read_text(directory / "sweep.json", "sweep file", SweepError))
        text = stored["scenario_text"]
        earlier = parse_scenario(text, scenario.path)
    except (ValueError, KeyError, TypeError, GjmctlError):
        return scenario
    if text == scenario.text:
        return scenario
    same = {**earlier.to_dict(), "description": None} == {**scenario.to_dict(), "description": None}
    return dataclasses.replace(scenario, text=text) if same else scenario
