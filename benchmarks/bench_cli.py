"""Command-line start-up: a whole ``gjmctl run sixdof_basic -q`` process against its floor.

The floor of a run from the command line is the Python process that imports Pinocchio
(``python -c "import pinocchio"``: the interpreter's start, NumPy and Pinocchio's
bindings) plus the run's own loop, the record's ``meta["wall_time"]``. Everything else a
``gjmctl run`` process spends — gjmctl's own modules and what they import, the argument
parser, the scenario's load and build (the URDF parsed, the Pinocchio model), the record
written and the summary printed — is its start-up cost. Target: the whole process within
1.3× of that floor.

:func:`test_cli_startup` runs :data:`RUNS` pairs of processes, one of each kind taking
turns (``gjmctl run`` first in even pairs, ``import pinocchio`` first in odd ones), so
that the machine's drifting speed moves both alike; each pair's ratio is
``t(gjmctl run) / (t(import pinocchio) + wall_time)``, and the median of the pairs'
ratios is asserted. The processes are started as the tests start the CLI,
``sys.executable -m gjmctl`` in the checkout's folder, each run writing a fresh record in
a temporary folder; a run that warns (say, without the compiled module) fails the test.

What the ratio depends on most is whether Python finds gjmctl's modules compiled to
byte code (``__pycache__``, as a regular install writes them and any checkout does on its
first run) or compiles their ≈ 12,000 lines on every start (a checkout run with
``PYTHONDONTWRITEBYTECODE=1`` and no ``__pycache__``): ≈ 0.1 s, a sixth of the floor. The
test tells which it measured (from the warm-up's byte code files) and asserts the target
for both; without byte code it is a known miss (:data:`MISSED_FROM_SOURCE`, an xfail).
docs/performance.md, "Command-line start-up", has the numbers and how to get either case.

Run: ``python -m pytest benchmarks/bench_cli.py --benchmark-only``.
"""

from __future__ import annotations

import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

import gjmctl

TARGET_RATIO = 1.3  # at most: the whole process over (import pinocchio + the run's loop)
#: None if the target is met with gjmctl's byte code compiled, else the ratios measured.
MISSED: str | None = None
#: The same, for gjmctl compiled from source on every start (module doc).
MISSED_FROM_SOURCE: str | None = (
    "median 1.32x (pairs 1.09-1.39x): compiling the 9,500 lines of the run's 56 gjmctl "
    "modules (sim, control, the model, the record, the command line) at every start; from "
    "their byte code the same run is 1.21x (docs/performance.md)"
)
RUNS = 10  # pairs of processes, alternated
SCENARIO = "sixdof_basic"
ROOT = Path(__file__).resolve().parent.parent  # the checkout: run from it, as the tests do


def _timed(arguments: list[str]) -> float:
    """Wall time [s] of one process ``sys.executable *arguments``, run in the checkout."""
    started = time.perf_counter()
    done = subprocess.run(
        [sys.executable, *arguments],
        cwd=ROOT,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    elapsed = time.perf_counter() - started
    assert "warning" not in done.stderr, done.stderr  # e.g. no compiled module: not the run
    return elapsed


def _pair(folder: Path, index: int) -> dict[str, float]:
    """One ``gjmctl run`` and one ``import pinocchio``, in the order ``index`` gives."""
    record = folder / f"run{index}.npz"
    times: dict[str, float] = {}
    for kind in ("run", "import") if index % 2 == 0 else ("import", "run"):
        if kind == "run":
            times[kind] = _timed(["-m", "gjmctl", "run", SCENARIO, "-q", "-o", str(record)])
        else:
            times[kind] = _timed(["-c", "import pinocchio"])
    times["wall_time"] = float(gjmctl.load_run(record).meta["wall_time"])
    times["ratio"] = times["run"] / (times["import"] + times["wall_time"])
    return times


def _pairs(runs: int) -> tuple[list[dict[str, float]], bool]:
    """The pairs, and whether gjmctl ran from byte code (its files there after the warm-up)."""
    with tempfile.TemporaryDirectory(prefix="bench_cli_") as folder:
        _pair(Path(folder), 0)  # warm-up: the OS's file cache, and byte code where written
        compiled = Path(importlib.util.cache_from_source(gjmctl.__file__)).is_file()
        return [_pair(Path(folder), index) for index in range(runs)], compiled


def _spread(values: list[float]) -> str:
    return f"median {statistics.median(values):.3f}, {min(values):.3f}-{max(values):.3f}"


@pytest.mark.benchmark(group="command-line start-up")
def test_cli_startup(benchmark, request, capsys) -> None:
    """Print and check the median ratio of :data:`RUNS` alternated pairs (module doc).

    The ``benchmark`` fixture is what makes ``--benchmark-only`` run this test; it times
    the pairs once, shown in their own group.
    """
    pairs, compiled = benchmark.pedantic(_pairs, args=(RUNS,), rounds=1, iterations=1)
    missed = MISSED if compiled else MISSED_FROM_SOURCE
    if missed is not None:
        request.applymarker(pytest.mark.xfail(reason=f"missed: {missed}", strict=False))
    ratios = [pair["ratio"] for pair in pairs]
    benchmark.extra_info.update(ratios=ratios, bytecode=compiled)
    ratio = statistics.median(ratios)
    with capsys.disabled():
        how = "from byte code" if compiled else "compiled from source at each start"
        print(f"\n{len(pairs)} alternated pairs, gjmctl {how}; seconds and ratios:")
        for kind in ("run", "import", "wall_time"):
            print(f"  {kind:<10} {_spread([pair[kind] for pair in pairs])}")
        print(f"  ratio      {_spread(ratios)} (target <= {TARGET_RATIO:g})")
    assert ratio <= TARGET_RATIO, f"gjmctl run takes {ratio:.3f}x import pinocchio + its loop"
