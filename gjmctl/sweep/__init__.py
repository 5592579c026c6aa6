"""Sweeps: many independent runs of one scenario, on Dask distributed.

:func:`sweep` expands a grid over scenario fields, runs every point as its own
simulation (:func:`gjmctl.run_scenario` with ``section__key``
overrides) on Dask process workers, and writes a results table with one row
per point. ``gjmctl sweep`` is the same from the command line.

One module per concern:

* :mod:`gjmctl.sim.values` (below this package: ``gjmctl run --set`` reads it
  too) — the fields a sweep may set and the value language (numbers, lists,
  words, ``random:``), each field keeping its type;
* :mod:`gjmctl.sweep.metrics` — the headline numbers of a point's record;
* :mod:`gjmctl.sweep.runner` — points and their ids, one point on a worker,
  the Dask orchestration, resuming and failures;
* :mod:`gjmctl.sweep.resume` — resuming: the finished points whose records reopen,
  the others run again (:class:`~gjmctl.sweep.resume.ResumeWarning` says which);
* :mod:`gjmctl.sweep.cluster` — the Dask cluster a sweep runs on (a local one
  of process workers with its settings, or an existing scheduler);
* :mod:`gjmctl.sweep.table` — the results table (also as a pandas DataFrame)
  and the files of a sweep folder.

The package is callable as its function: ``gjmctl.sweep(...)`` is
:func:`gjmctl.sweep.sweep(...) <gjmctl.sweep.runner.sweep>`, in whichever order the
package and the function are reached (``gjmctl`` loads the package on first use).
"""

import inspect
import sys
import types
from typing import Any

from gjmctl.exceptions import SweepError
from gjmctl.sim.values import RANDOM_KEYS, FieldKind, field_kind, fields, parse_values
from gjmctl.sweep.metrics import (
    METRICS,
    SETTLING_ABSOLUTE,
    SETTLING_RELATIVE,
    SweepMetrics,
    metrics,
    settling_time,
)
from gjmctl.sweep.point import SweepPoint
from gjmctl.sweep.resume import ResumeWarning
from gjmctl.sweep.runner import PointResult, expand, point_id, run_point, sweep
from gjmctl.sweep.table import FORMAT, STATUSES, SweepTable, load_sweep

__all__ = [
    "FORMAT",
    "METRICS",
    "RANDOM_KEYS",
    "SETTLING_ABSOLUTE",
    "SETTLING_RELATIVE",
    "STATUSES",
    "FieldKind",
    "PointResult",
    "ResumeWarning",
    "SweepError",
    "SweepMetrics",
    "SweepPoint",
    "SweepTable",
    "expand",
    "field_kind",
    "fields",
    "load_sweep",
    "metrics",
    "parse_values",
    "point_id",
    "run_point",
    "settling_time",
    "sweep",
]


class _CallableSweep(types.ModuleType):
    """This package, callable as :func:`~gjmctl.sweep.runner.sweep` (module doc)."""

    def __call__(self, *args: Any, **kwargs: Any) -> SweepTable:
        """:func:`~gjmctl.sweep.runner.sweep` with these arguments."""
        return sweep(*args, **kwargs)


__signature__ = inspect.signature(sweep)  # inspect.signature(gjmctl.sweep): the function's
sys.modules[__name__].__class__ = _CallableSweep
