"""The sweep results table and its files.

Files in ``SWEEP_DIR``
    ``sweep.json`` (scenario, fields, point ids), ``results.csv`` and
    ``results.json`` (the table, written atomically at the end, also after
    an interruption), ``runs/<id>.npz`` (a point's run record, partial for a
    diverged run) and ``runs/<id>.json`` (its row). JSON has no NaN: a
    metric that is NaN is stored as ``null`` and read back as NaN.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gjmctl.exceptions import MissingDependencyError, SweepError, UnknownNameError
from gjmctl.file_io import read_text, write_atomically
from gjmctl.record import RunRecord, load_run
from gjmctl.sweep.metrics import METRIC_UNITS, METRICS

if TYPE_CHECKING:
    import pandas

FORMAT = "gjmctl-sweep-1"
STATUSES = ("done", "failed")


@dataclass(frozen=True)
class SweepTable:
    """The results of a sweep: one row (a dict) per finished point, in grid order.

    A row has ``id``, ``status`` (``"done"`` or ``"failed"``), one entry per
    swept field, the :data:`~gjmctl.sweep.METRICS` (floats, NaN when
    unknown), ``message`` (why it failed, else empty) and ``record`` (the run
    record's path relative to :attr:`directory`, empty if none).

    Attributes:
        directory: The sweep directory.
        parameters: The swept fields, in order.
        rows: The rows.
        points: Number of points in the grid (more than ``len(rows)`` while
            points are pending).
    """

    directory: Path
    parameters: tuple[str, ...]
    rows: tuple[dict[str, Any], ...]
    points: int

    def __len__(self) -> int:
        return len(self.rows)

    def __repr__(self) -> str:
        """One line, whatever the number of rows: folder, points, statuses, parameters."""
        done = sum(row.get("status") == "done" for row in self.rows)
        text = (
            f"SweepTable({str(self.directory)!r}, {len(self.rows)} of {self.points} points, "
            f"{done} done, {len(self.rows) - done} failed, parameters: "
            f"{', '.join(self.parameters)}; .to_pandas() for the table)"
        )
        return text if len(text) <= 2000 else text[:1996] + " …)"

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return iter(self.rows)

    def __getitem__(self, index: int) -> dict[str, Any]:
        return self.rows[index]

    @property
    def columns(self) -> tuple[str, ...]:
        """Column names, in table order."""
        return ("id", "status", *self.parameters, *METRICS, "message", "record")

    def column(self, name: str) -> list[Any]:
        """One column's values, row by row.

        Raises:
            UnknownNameError: Not one of :attr:`columns`.
        """
        if name not in self.columns:
            raise UnknownNameError("column", name, self.columns, "the sweep table")
        return [row[name] for row in self.rows]

    def record(self, index: int) -> RunRecord:
        """Load the run record of a row."""
        return load_run(self.directory / self.rows[index]["record"])

    def to_pandas(self) -> pandas.DataFrame:
        """The table as a pandas DataFrame: one row per point, the :attr:`columns` in order.

        A parameter column keeps its field's type (int64 for an integer
        field such as ``coop.robots``, float64 for a number, Python lists for
        a vector field), the metrics are float64 with NaN where unknown.

        Raises:
            MissingDependencyError: pandas is not installed.
        """
        try:
            import pandas
        except ImportError as exc:
            raise MissingDependencyError(
                "SweepTable.to_pandas needs pandas: pip install pandas (or gjmctl[pandas])"
            ) from exc
        frame = pandas.DataFrame(list(self.rows), columns=list(self.columns))
        return frame.astype(dict.fromkeys(METRICS, "float64"))


def load_sweep(directory: str | Path) -> SweepTable:
    """Load the results table a sweep wrote.

    Raises:
        SweepError: ``directory`` has no readable ``results.json``.
    """
    directory = Path(directory)
    path = directory / "results.json"
    if not os.path.lexists(path):
        raise SweepError(f"{directory} is not a sweep directory: it has no results.json")
    try:
        data = json.loads(read_text(path, "sweep file", SweepError))
    except json.JSONDecodeError as exc:
        raise SweepError(f"cannot read {path}: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise SweepError(f"{path} is not a gjmctl sweep table (format {FORMAT!r})")
    try:
        rows = tuple(_from_json(row) for row in data["rows"])
        parameters = tuple(str(name) for name in data["parameters"])
        return SweepTable(directory, parameters, rows, int(data["points"]))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise SweepError(f"{path} is not a gjmctl sweep table: {exc!r}") from exc


def write_table(table: SweepTable) -> None:
    """Write ``results.json`` and ``results.csv`` of a table, each atomically."""
    write_text(
        table.directory / "results.json",
        json.dumps(
            {
                "format": FORMAT,
                "parameters": list(table.parameters),
                "points": table.points,
                "rows": [jsonable(row) for row in table.rows],
            },
            indent=1,
        ),
    )
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(  # the metrics' units in their header: "settling_time [s]"
        f"{name} [{METRIC_UNITS[name]}]" if METRIC_UNITS.get(name) else name
        for name in table.columns
    )
    for row in table.rows:
        writer.writerow([_csv_cell(row.get(column, "")) for column in table.columns])
    write_text(table.directory / "results.csv", buffer.getvalue())


def read_row(path: Path) -> dict[str, Any] | None:
    """A point's row file, or ``None`` when it is missing, unreadable or not a row."""
    try:
        row = json.loads(read_text(path, "sweep file", SweepError))
    except (SweepError, json.JSONDecodeError):
        return None
    if not isinstance(row, dict) or row.get("status") not in STATUSES:
        return None
    return _from_json(row)


def write_text(path: Path, text: str) -> None:
    """Write a UTF-8 text file atomically (:func:`gjmctl.file_io.write_atomically`)."""
    write_atomically(path, lambda stream: stream.write(text.encode()))


def jsonable(value: Any) -> Any:
    """JSON-ready data: NaN and infinities as ``None`` (standard JSON has none)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: jsonable(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(item) for item in value]
    return value


def _csv_cell(value: Any) -> str:
    if isinstance(value, list):
        return json.dumps(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else str(value))
    return str(value)


def _from_json(row: dict[str, Any]) -> dict[str, Any]:
    return {
        key: math.nan if key in METRICS and value is None else value for key, value in row.items()
    }
