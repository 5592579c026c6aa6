"""Sweeps: many independent runs of one scenario, on Dask distributed.

:func:`sweep` expands a grid over scenario fields, runs every point as its own
simulation (:func:`gjmctl.simulate.run_scenario` with ``section__key``
overrides) on Dask process workers, and writes a results table with one row
per point. ``gjmctl sweep`` is the same from the command line.

Fields and values
    A field is ``section.key`` of :data:`gjmctl.scenario.SCHEMA`, e.g.
    ``controller.kL`` or ``initial.theta``. Values are parsed as data, never
    evaluated: a comma-separated list of numbers (``1e4,5e4,1e5``), of
    bracketed lists for vector fields (``[0,0,0],[0.1,0,0]``), of bare words
    for string fields (``transpose,inverse``), or the random form
    ``random:N[:seed=S][:low=A:high=B | :spread=D]``: N samples drawn with
    ``numpy.random.default_rng(S)`` (``S`` = 0 when omitted), each component
    uniform in [A, B] (default [−π, π], meant for angles), or, with
    ``spread``, uniform in ±D around the scenario's own value. A vector
    field's samples have the shape of its value in the scenario (for
    ``initial.theta_dot`` and ``target.theta`` when absent: that of
    ``initial.theta``). The points are the Cartesian product over all fields,
    so ``--set controller.kL=1e4,5e4 --set initial.theta=random:100`` is 200
    points. Numbers are stored as floats.

Points and resuming
    A point's id is the first 16 hex digits of the SHA-256 of its parameters
    and of the scenario text (canonical JSON), so it does not depend on the
    order of the fields. Each finished point leaves ``runs/<id>.npz`` (its run
    record, partial for a diverged run) and ``runs/<id>.json`` (its row); a
    re-run of the sweep skips every point whose row exists, so an interrupted
    sweep resumes where it stopped.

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
    system) saves its point's record and row there itself; otherwise the
    record travels back and this process saves it.

Files in ``SWEEP_DIR``
    ``sweep.json`` (scenario, fields, point ids), ``results.csv`` and
    ``results.json`` (the table, written atomically at the end, also after
    an interruption), ``runs/<id>.npz`` and ``runs/<id>.json``.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import logging
import math
import os
import re
import time
import uuid
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from gjmctl.exceptions import GjmctlError, UnknownNameError
from gjmctl.files import write_atomically
from gjmctl.record import RunRecord, load_run, summarize
from gjmctl.scenario import CHOICES, NUMBER, SCHEMA, Scenario, load_scenario
from gjmctl.simulate import DivergenceError, run_scenario

if TYPE_CHECKING:
    pass

FORMAT = "gjmctl-sweep-1"
#: Settling band: ‖e_L‖ ≤ max(SETTLING_RELATIVE · ‖e_L(0)‖, SETTLING_ABSOLUTE).
SETTLING_RELATIVE = 0.01
SETTLING_ABSOLUTE = 1e-3  # [m]
#: Metric columns of the results table, in order.
METRICS = (
    "final_position_error",
    "final_orientation_error",
    "settling_time",
    "peak_torque",
    "momentum_drift",
    "peak_damping_margin",
    "simulated_time",
    "wall_time",
)
STATUSES = ("done", "failed")
RANDOM_KEYS = ("seed", "low", "high", "spread")


class SweepError(GjmctlError):
    """A sweep's fields, values, directory or cluster are not usable."""


class SweepMetrics(NamedTuple):
    """The headline numbers of one point (NaN where the record has none)."""

    final_position_error: float
    """‖e_L‖ at the last recorded step [m]."""
    final_orientation_error: float
    """‖e_A‖ at the last recorded step [-]."""
    settling_time: float
    """See :func:`settling_time` [s]."""
    peak_torque: float
    """max over joints and steps of |τ_i(k)| [N·m]."""
    momentum_drift: float
    """max_k of the largest |P| or |L| component [kg·m/s, kg·m²/s]."""
    peak_damping_margin: float
    """max_k μ(k) [-]."""
    simulated_time: float
    """Last recorded time [s]."""


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep.

    Attributes:
        id: Stable hash of the parameters and the scenario text (16 hex digits).
        parameters: Field (``section.key``) -> value, in the order of the fields.
    """

    id: str
    parameters: dict[str, Any]

    @property
    def overrides(self) -> dict[str, Any]:
        """The parameters as :func:`~gjmctl.simulate.run_scenario` keywords."""
        return {field.replace(".", "__", 1): value for field, value in self.parameters.items()}


@dataclass(frozen=True)
class SweepTable:
    """The results of a sweep: one row (a dict) per finished point, in grid order.

    A row has ``id``, ``status`` (``"done"`` or ``"failed"``), one entry per
    swept field, the :data:`METRICS` (floats, NaN when unknown), ``message``
    (why it failed, else empty) and ``record`` (the run record's path relative
    to :attr:`directory`, empty if none).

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


# --- fields and values --------------------------------------------------------------------------


def fields() -> list[str]:
    """Every field a sweep can set, as ``section.key``."""
    return [f"{section}.{key}" for section, keys in SCHEMA.items() if section for key in keys]


def expand(scenario: Scenario, sets: Mapping[str, Sequence[Any] | str | float]) -> list[SweepPoint]:
    """The points of a sweep: the Cartesian product of every field's values.

    Args:
        scenario: The scenario the values apply to.
        sets: Field -> values: a string (parsed, see the module docstring),
            a list of values, or a single value.

    Raises:
        UnknownNameError: A field is not in :data:`gjmctl.scenario.SCHEMA`
            (lists the valid ones).
        SweepError: A value cannot be parsed or has the wrong type for its field.
    """
    if not sets:
        raise SweepError("a sweep needs at least one field to set, e.g. controller.kL=1e4,5e4")
    valid = fields()
    axes: dict[str, list[Any]] = {}
    for field, spec in sets.items():
        if field not in valid:
            raise UnknownNameError("field", field, valid, "the sweep")
        if isinstance(spec, str):
            values = parse_values(scenario, field, spec)
        elif isinstance(spec, (list, tuple)):
            values = [_normalize(value) for value in spec]
        else:
            values = [_normalize(spec)]
        if not values:
            raise SweepError(f"{field}: no values")
        for value in values:
            _check_value(field, value)
        axes[field] = values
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


def parse_values(scenario: Scenario, field: str, text: str) -> list[Any]:
    """Parse one ``--set`` value string (numbers, lists, words or ``random:``) as data.

    Raises:
        SweepError: The text is not one of the forms of the module docstring.
    """
    text = text.strip()
    if text.startswith("random:") or text == "random":
        return _random_values(scenario, field, text)
    tokens = _split_top_level(field, text)
    return [_parse_token(field, token) for token in tokens]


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


_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*")


def _parse_token(field: str, token: str) -> Any:
    if token.startswith("["):
        try:
            return _normalize(json.loads(token))
        except json.JSONDecodeError as exc:
            raise SweepError(f"{field}: {token!r} is not a list of numbers: {exc}") from exc
    try:
        return float(token)
    except ValueError:
        pass
    if _WORD.fullmatch(token):
        return token
    raise SweepError(
        f"{field}: cannot read {token!r}; expected a number, a [list], a word or random:N:seed=S"
    )


def _random_values(scenario: Scenario, field: str, text: str) -> list[Any]:
    form = "random:N[:seed=S][:low=A:high=B | :spread=D]"
    parts = text.split(":")
    if len(parts) < 2 or not parts[1].strip().isdigit() or int(parts[1]) < 1:
        raise SweepError(f"{field}={text!r}: expected {form} with a sample count N ≥ 1")
    count = int(parts[1])
    options: dict[str, float] = {}
    for part in parts[2:]:
        key, equals, value = part.partition("=")
        key = key.strip()
        if not equals or key not in RANDOM_KEYS:
            raise SweepError(
                f"{field}={text!r}: unknown option {part!r}; expected {form} "
                f"(options: {', '.join(RANDOM_KEYS)})"
            )
        if key in options:
            raise SweepError(f"{field}={text!r}: option {key!r} given twice")
        try:
            options[key] = int(value) if key == "seed" else float(value)
        except ValueError as exc:
            kind = "an integer" if key == "seed" else "a number"
            raise SweepError(f"{field}={text!r}: {key}={value!r} is not {kind}") from exc
    if "spread" in options and ({"low", "high"} & set(options)):
        raise SweepError(f"{field}={text!r}: give either spread or low/high, not both")
    section, key = field.split(".", 1)
    types = SCHEMA[section][key][0]
    if not set(types) & {int, float, list}:
        raise SweepError(f"{field}: random values apply to numeric fields only")
    current = scenario.section(section).get(key)
    if current is None and field in ("initial.theta_dot", "target.theta"):
        current = [0.0] * len(scenario.section("initial")["theta"])
    if current is None and "spread" in options:
        raise SweepError(f"{field}: spread needs a value of {field} in the scenario")
    if current is None and list in types and not set(types) & {int, float}:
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
    return [_normalize(sample.tolist()) for sample in samples]


def _normalize(value: Any) -> Any:
    """Plain Python data: numbers as floats, lists of them, strings."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_normalize(item) for item in list(value)]
    return value


def _check_value(field: str, value: Any) -> None:
    section, key = field.split(".", 1)
    types, _, expected = SCHEMA[section][key]
    if isinstance(value, bool) or not isinstance(value, types):
        raise SweepError(f"{field} = {value!r} has the wrong type; expected {expected}")
    if isinstance(value, list) and not _numeric_list(value):
        raise SweepError(f"{field} = {value!r}: expected {expected}")
    choices = CHOICES.get((section, key))
    if choices and value not in choices:
        raise SweepError(f"{field} = {value!r}; valid values: {', '.join(choices)}")


def _numeric_list(value: list) -> bool:
    return all(
        _numeric_list(item) if isinstance(item, list) else isinstance(item, NUMBER)
        for item in value
    )


# --- metrics ------------------------------------------------------------------------------------


def settling_time(
    record: RunRecord,
    relative: float = SETTLING_RELATIVE,
    absolute: float = SETTLING_ABSOLUTE,
) -> float:
    """The first time after which the position error stays in its settling band.

    The band is ‖e_L(k)‖ ≤ max(relative · ‖e_L(0)‖, absolute) (1 % of the
    initial error, but never tighter than 1 mm). The settling time is the time
    kT of the first step k from which every later recorded step is in the band:
    0 if the run starts in it and stays, NaN if the last step is outside it or
    the run is incomplete (diverged).

    Returns:
        Settling time [s].
    """
    if not record.complete or record.steps == 0:
        return math.nan
    error = np.linalg.norm(record["position_error"], axis=1)
    band = max(relative * float(error[0]), absolute)
    outside = np.flatnonzero(~(error <= band))
    if outside.size == 0:
        return float(record["time"][0])
    last = int(outside[-1])
    if last == len(error) - 1:
        return math.nan
    return float(record["time"][last + 1])


def metrics(record: RunRecord | None) -> SweepMetrics:
    """The headline numbers of a point's record (all NaN without a record)."""
    if record is None or record.steps == 0:
        return SweepMetrics(*([math.nan] * len(SweepMetrics._fields)))
    summary = summarize(record)
    torque = summary.peak_torque
    return SweepMetrics(
        final_position_error=summary.final_position_error,
        final_orientation_error=summary.final_orientation_error,
        settling_time=settling_time(record),
        peak_torque=float(np.nanmax(torque)) if np.isfinite(torque).any() else math.nan,
        momentum_drift=summary.momentum_drift,
        peak_damping_margin=summary.peak_damping_margin,
        simulated_time=summary.simulated_time,
    )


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
        return json.loads((directory / "sweep.json").read_text()).get("session") == session
    except (OSError, ValueError, AttributeError):
        return False


def _save_point(directory: Path, row: dict[str, Any], record: RunRecord | None) -> None:
    """The record first, then the row: a row file means the point is finished."""
    if record is not None:
        record.save(directory / row["record"])
    _write_atomically(
        directory / "runs" / f"{row['id']}.json", json.dumps(_jsonable(row), indent=1)
    )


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


# --- the sweep ----------------------------------------------------------------------------------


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
        sets: Field (``section.key``) -> values (see the module docstring),
            e.g. ``{"controller.kL": "1e4,5e4,1e5", "initial.theta": "random:100:seed=1"}``.
        output_dir: The sweep directory (created; an existing one is resumed).
        workers: Process workers of the local cluster (default: the CPUs
            available, at most one per pending point).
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
    points = expand(scenario, sets)
    if workers is not None and scheduler is not None:
        raise SweepError("workers applies to the local cluster; with a scheduler, it has its own")
    if workers is not None and workers < 1:
        raise SweepError(f"workers = {workers}; expected at least 1")
    directory = Path(output_dir)
    runs = directory / "runs"
    try:
        runs.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepError(f"cannot create sweep directory {directory}: {exc.strerror}") from exc
    parameters = tuple(points[0].parameters)
    session = uuid.uuid4().hex
    _write_atomically(
        directory / "sweep.json",
        json.dumps(
            {
                "format": FORMAT,
                "session": session,
                "scenario_name": scenario.name,
                "scenario_text": scenario.text,
                "sets": {field: _jsonable(value) for field, value in sets.items()},
                "parameters": list(parameters),
                "points": [point.id for point in points],
            },
            indent=1,
        ),
    )
    rows: dict[str, dict[str, Any]] = {}
    for point in points:
        row = _read_row(runs / f"{point.id}.json")
        if row is not None:
            rows[point.id] = row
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
        _write_table(table)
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
    folder = str(directory.resolve())
    done = len(rows)
    total = done + len(pending)
    failed = sum(row["status"] != "done" for row in rows.values())
    workers = workers or max(1, min(_cpu_count(), len(pending)))
    with (
        _client(workers, scheduler) as client,
        tqdm(
            total=total, initial=done, desc=scenario.name, unit="point", disable=not progress
        ) as bar,
    ):
        futures = {
            client.submit(
                run_point,
                scenario,
                point,
                folder,
                session,
                key=f"gjmctl-point-{point.id}",
                retries=retries,
            ): point
            for point in pending
        }
        for future in as_completed(futures):
            point = futures.pop(future)
            try:
                row, record, saved = future.result()
            except Exception as exc:  # the cluster's, or a bug in a point: keep the row only
                message = f"{type(exc).__name__}: {exc} (not saved: re-run the sweep to retry)"
                nan = dict.fromkeys(SweepMetrics._fields, math.nan)
                rows[point.id] = _row(point, "failed", message, nan, math.nan)
            else:
                if not saved:
                    _save_point(directory, row, record)
                rows[point.id] = row
            failed += rows[point.id]["status"] != "done"
            bar.set_postfix(failed=failed, refresh=False)
            bar.update(1)
            future.release()


@contextmanager
def _client(workers: int, scheduler: str | None) -> Iterator[Any]:
    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"cannot connect to the Dask scheduler at {scheduler}: {exc}") from exc
        with client:
            yield client
        return
    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address="127.0.0.1:0",  # no fixed port, local only
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


# --- files --------------------------------------------------------------------------------------


def load_sweep(directory: str | Path) -> SweepTable:
    """Load the results table a sweep wrote.

    Raises:
        SweepError: ``directory`` has no readable ``results.json``.
    """
    directory = Path(directory)
    path = directory / "results.json"
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError as exc:
        raise SweepError(f"{directory} is not a sweep directory: it has no results.json") from exc
    except (OSError, json.JSONDecodeError) as exc:
        raise SweepError(f"cannot read {path}: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise SweepError(f"{path} is not a gjmctl sweep table (format {FORMAT!r})")
    rows = tuple(_from_json(row) for row in data["rows"])
    return SweepTable(directory, tuple(data["parameters"]), rows, int(data["points"]))


def _write_table(table: SweepTable) -> None:
    _write_atomically(
        table.directory / "results.json",
        json.dumps(
            {
                "format": FORMAT,
                "parameters": list(table.parameters),
                "points": table.points,
                "rows": [_jsonable(row) for row in table.rows],
            },
            indent=1,
        ),
    )
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(table.columns)
    for row in table.rows:
        writer.writerow([_csv_cell(row.get(column, "")) for column in table.columns])
    _write_atomically(table.directory / "results.csv", buffer.getvalue())


def _csv_cell(value: Any) -> str:
    if isinstance(value, list):
        return json.dumps(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else str(value))
    return str(value)


def _read_row(path: Path) -> dict[str, Any] | None:
    try:
        row = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    if not isinstance(row, dict) or row.get("status") not in STATUSES:
        return None
    return _from_json(row)


def _jsonable(value: Any) -> Any:
    """JSON-ready data: NaN and infinities as ``None`` (standard JSON has none)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: _jsonable(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(item) for item in value]
    return value


def _from_json(row: dict[str, Any]) -> dict[str, Any]:
    return {
        key: math.nan if key in METRICS and value is None else value for key, value in row.items()
    }


def _write_atomically(path: Path, text: str) -> None:
    write_atomically(path, lambda stream: stream.write(text.encode()))
