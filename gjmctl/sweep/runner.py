"""Running a sweep: its points, their ids, one point on a worker, all of them on Dask.

Points and resuming
    The points are the Cartesian product over all fields, so ``--set
    controller.kL=1e4,5e4 --set initial.theta=random:100`` is 200 points. A
    point's id is the first 16 hex digits of the SHA-256 of its parameters
    and of the scenario text (canonical JSON), so it does not depend on the
    order of the fields. Each finished point leaves ``runs/<id>.npz`` (its run
    record, partial for a diverged run) and ``runs/<id>.json`` (its row); a
    re-run of the sweep skips every point whose row exists and whose record
    reopens, and runs the others again (:mod:`gjmctl.sweep.resume`), so an
    interrupted sweep resumes where it stopped.

Failures and lost workers
    A point whose simulation raises :class:`~gjmctl.GjmctlError` (a
    :class:`~gjmctl.DivergenceError`, a gain a law rejects, ...) gets status
    ``"failed"`` and the message, and the sweep goes on. When a worker dies,
    the Dask scheduler runs its points again on the other workers (up to
    ``distributed.scheduler.allowed-failures`` = 3 deaths per point); an
    unexpected exception inside a point is retried ``retries`` times. A point
    that still fails that way is in the table as ``"failed"`` but leaves no
    row file, so the next run of the sweep tries it again. Points run in
    process workers with one thread each, never in threads: the Pinocchio
    bindings hold the GIL.

Where records are saved
    A worker that sees the sweep directory (a local cluster, or a shared file
    system) saves its point's record and row there itself, and this process
    reads the row file when the task ends: nothing travels back through Dask.
    Otherwise the row and the record travel back and this process saves them.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import time
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from gjmctl.exceptions import DivergenceError, GjmctlError, SweepError
from gjmctl.file_io import read_text
from gjmctl.record import RunRecord
from gjmctl.sim import run_scenario
from gjmctl.sim.spec import Scenario, load_scenario
from gjmctl.sim.values import axis_values
from gjmctl.sweep.cluster import MAX_WORKERS, client, cpu_count
from gjmctl.sweep.metrics import SweepMetrics, metrics
from gjmctl.sweep.point import SweepPoint
from gjmctl.sweep.resume import finished_rows, resumed_scenario
from gjmctl.sweep.table import FORMAT, SweepTable, jsonable, read_row, write_table, write_text

#: Most points in one sweep.
MAX_POINTS = 1_000_000


def expand(scenario: Scenario, sets: Mapping[str, Sequence[Any] | str | float]) -> list[SweepPoint]:
    """The points of a sweep: the Cartesian product of every field's values.

    Args:
        scenario: The scenario the values apply to.
        sets: Field -> values: a string (parsed, see :mod:`gjmctl.sim.values`),
            a list of values, or a single value.

    Raises:
        UnknownNameError: A field is not in the scenario schema (lists the valid ones).
        SweepError: A value cannot be parsed or has the wrong type for its field.
    """
    if not sets:
        raise SweepError("a sweep needs at least one field to set, e.g. controller.kL=1e4,5e4")
    axes = {field: axis_values(scenario, field, spec) for field, spec in sets.items()}
    count = math.prod(len(values) for values in axes.values())
    if count > MAX_POINTS:
        sizes = " × ".join(str(len(values)) for values in axes.values())
        raise SweepError(f"a sweep of {sizes} = {count} points; at most {MAX_POINTS}")
    text_hash = hashlib.sha256(scenario.text.encode()).hexdigest()
    points: dict[str, SweepPoint] = {}
    for combination in itertools.product(*axes.values()):
        parameters = dict(zip(axes, combination, strict=True))
        point = SweepPoint(point_id(parameters, text_hash), parameters)
        points.setdefault(point.id, point)
    return list(points.values())


def point_id(parameters: Mapping[str, Any], scenario_hash: str = "") -> str:
    """Stable id of a point: SHA-256 of canonical JSON of its parameters and scenario (16 hex)."""
    canonical = json.dumps(
        {"parameters": dict(parameters), "scenario": scenario_hash},
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]


class PointResult(NamedTuple):
    """What a worker sends back for one point."""

    row: dict[str, Any]
    """The point's row of the results table."""
    record: RunRecord | None
    """Its run record, unless ``saved`` (``None`` also when the run never started)."""
    saved: bool
    """Whether the worker saved the record and the row in the sweep directory itself."""


def run_point(
    scenario: Scenario,
    point: SweepPoint,
    directory: str | None = None,
    session: str | None = None,
) -> PointResult:
    """Run one point (what a worker does) and return its row and run record.

    A :class:`~gjmctl.GjmctlError` (divergence included) makes the row
    ``"failed"`` with the message; the record is the partial one of a
    diverged run, ``None`` if the run never started. When ``directory``'s
    ``sweep.json`` names this ``session`` (the worker sees the sweep's own
    folder: same machine or a shared file system), the worker saves the
    record and the row there, so they need not travel back.
    """
    started = time.perf_counter()
    record: RunRecord | None
    try:
        record = run_scenario(scenario, **point.overrides)
        status, message = "done", ""
    except DivergenceError as exc:
        record, status, message = exc.record, "failed", str(exc)
    except GjmctlError as exc:
        record, status, message = None, "failed", str(exc)
    wall_time = time.perf_counter() - started
    row = _row(point, status, message, metrics(record)._asdict(), wall_time)
    row["record"] = f"runs/{point.id}.npz" if record is not None else ""
    if directory is None or not _same_session(Path(directory), session):
        return PointResult(row, record, False)
    _save_point(Path(directory), row, record)
    return PointResult(row, None, True)


def _same_session(directory: Path, session: str | None) -> bool:
    try:
        stored = json.loads(read_text(directory / "sweep.json", "sweep file", SweepError))
        return stored.get("session") == session
    except (SweepError, ValueError, AttributeError):
        return False


def _save_point(directory: Path, row: dict[str, Any], record: RunRecord | None) -> None:
    """The record first, then the row: a row file means the point is finished."""
    if record is not None:
        record.save(directory / row["record"])
    write_text(directory / "runs" / f"{row['id']}.json", json.dumps(jsonable(row), indent=1))


def _row(
    point: SweepPoint, status: str, message: str, values: Mapping[str, float], wall_time: float
) -> dict[str, Any]:
    return {
        "id": point.id,
        "status": status,
        **point.parameters,
        **values,
        "wall_time": wall_time,
        "message": message,
        "record": "",
    }


def sweep(
    scenario: str | Path | Scenario,
    sets: Mapping[str, Sequence[Any] | str | float],
    output_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    retries: int = 2,
) -> SweepTable:
    """Run a sweep over scenario fields on Dask and write its results table.

    Args:
        scenario: Bundled scenario name, TOML path or :class:`~gjmctl.Scenario`.
        sets: Field (``section.key``) -> values (see :mod:`gjmctl.sim.values`),
            e.g. ``{"controller.kL": "1e4,5e4,1e5", "initial.theta": "random:100:seed=1"}``.
        output_dir: The sweep directory (created; an existing one is resumed).
        workers: Process workers of the local cluster, 1 to
            :data:`~gjmctl.sweep.cluster.MAX_WORKERS` (default: the CPUs available, at
            most one per pending point).
        scheduler: Address of an existing Dask scheduler (e.g.
            ``tcp://10.0.0.5:8786``) to use instead of a local cluster. Its
            workers need gjmctl installed; records travel back to this process.
        progress: Show a tqdm progress bar.
        retries: Re-runs of a point whose task raised an unexpected exception.

    Returns:
        The results table (also in ``output_dir/results.csv`` and ``.json``).

    Raises:
        UnknownNameError: An unknown field (the valid ones are listed).
        SweepError: Bad values, ``workers`` with ``scheduler``, an unusable
            directory or an unreachable scheduler.
    """
    scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    scenario = resumed_scenario(Path(output_dir), scenario)
    points = expand(scenario, sets)
    if workers is not None and scheduler is not None:
        raise SweepError("workers applies to the local cluster; with a scheduler, it has its own")
    for key, value, least, most in (
        ("workers", workers, 1, MAX_WORKERS),
        ("retries", retries, 0, math.inf),
    ):
        if value is not None and (
            isinstance(value, bool) or not isinstance(value, int) or not least <= value <= most
        ):
            limits = f"from {least} to {most}" if most < math.inf else f"at least {least}"
            raise SweepError(f"{key} = {value!r}; expected a whole number {limits}")
    directory = Path(output_dir)
    runs = directory / "runs"
    try:
        runs.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepError(f"cannot create sweep directory {directory}: {exc.strerror}") from exc
    parameters = tuple(points[0].parameters)
    session = uuid.uuid4().hex
    write_text(
        directory / "sweep.json",
        json.dumps(
            {
                "format": FORMAT,
                "session": session,
                "scenario_name": scenario.name,
                "scenario_text": scenario.text,
                "sets": {field: jsonable(value) for field, value in sets.items()},
                "parameters": list(parameters),
                "points": [point.id for point in points],
            },
            indent=1,
        ),
    )
    rows = finished_rows(directory, points)
    pending = [point for point in points if point.id not in rows]
    try:
        if pending:
            _run_pending(
                scenario, pending, rows, (directory, session), workers, scheduler, progress, retries
            )
    finally:
        table = SweepTable(
            directory, parameters, tuple(rows[p.id] for p in points if p.id in rows), len(points)
        )
        write_table(table)
    return table


def _run_pending(
    scenario: Scenario,
    pending: list[SweepPoint],
    rows: dict[str, dict[str, Any]],
    where: tuple[Path, str],
    workers: int | None,
    scheduler: str | None,
    progress: bool,
    retries: int,
) -> None:
    from dask.distributed import as_completed
    from tqdm import tqdm

    directory, session = where
    done = len(rows)
    total = done + len(pending)
    failed = sum(row["status"] != "done" for row in rows.values())
    workers = workers or max(1, min(cpu_count(), len(pending)))
    count = len(pending)
    with (
        client(workers, scheduler) as connected,
        tqdm(
            total=total, initial=done, desc=scenario.name, unit="point", disable=not progress
        ) as bar,
    ):
        tasks = connected.map(  # one graph for all points, not one submission each
            run_point,
            [scenario] * count,
            pending,
            [str(directory.resolve())] * count,
            [session] * count,
            key=[f"gjmctl-point-{point.id}" for point in pending],
            retries=retries,
        )
        futures = dict(zip(tasks, pending, strict=True))
        for future in as_completed(futures):
            point = futures.pop(future)
            rows[point.id] = finished_row(directory, point, future)
            failed += rows[point.id]["status"] != "done"
            bar.set_postfix(failed=failed, refresh=False)
            bar.update(1)
            future.release()


def finished_row(directory: Path, point: SweepPoint, future: Any) -> dict[str, Any]:
    """The row of a point whose task has ended, its record saved in ``directory``.

    A worker that saved the point itself (:func:`run_point`) has written its row
    file, which is read here instead of fetching the same row through the
    scheduler. Otherwise the task's :class:`PointResult` is fetched and saved
    here; a task that raised makes a ``"failed"`` row that leaves no row file
    (the next run of the sweep retries the point).

    Args:
        directory: The sweep directory.
        point: The task's point.
        future: Its ended Dask future (``status`` and ``result()``).

    Returns:
        The point's row.
    """
    if future.status == "finished":
        row = read_row(directory / "runs" / f"{point.id}.json")
        if row is not None:
            return row
    try:
        row, record, saved = future.result()
    except Exception as exc:  # the cluster's, or a bug in a point: keep the row only
        message = f"{type(exc).__name__}: {exc} (not saved: re-run the sweep to retry)"
        nan = dict.fromkeys(SweepMetrics._fields, math.nan)
        return _row(point, "failed", message, nan, math.nan)
    if not saved:
        _save_point(directory, row, record)
    return row
