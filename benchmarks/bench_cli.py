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
ratios is asserted. The processes are started as the tests start the CLI, with
``sys.executable -m gjmctl`` and this checkout first on ``PYTHONPATH``, each writing a
fresh record in a temporary folder.

Run: ``python -m pytest benchmarks/bench_cli.py --benchmark-only``.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

import gjmctl

TARGET_RATIO = 1.3  # at most: the whole process over (import pinocchio + the run's loop)
#: None if the target is met, else the ratios measured (test_cli_startup is then an xfail).
MISSED: str | None = None
RUNS = 10  # pairs of processes, alternated
SCENARIO = "sixdof_basic"
ROOT = Path(__file__).resolve().parent.parent  # this checkout: its gjmctl is the one run


def _environment() -> dict[str, str]:
    path = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), path]))}


def _timed(arguments: list[str], folder: Path) -> float:
    """Wall time [s] of one process ``sys.executable *arguments``, run in ``folder``."""
    started = time.perf_counter()
    subprocess.run(
        [sys.executable, *arguments],
        cwd=folder,
        env=_environment(),
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    return time.perf_counter() - started


def _pair(folder: Path, index: int) -> dict[str, float]:
    """One ``gjmctl run`` and one ``import pinocchio``, in the order ``index`` gives."""
    record = folder / f"run{index}.npz"
    times: dict[str, float] = {}
    for kind in ("run", "import") if index % 2 == 0 else ("import", "run"):
        if kind == "run":
            arguments = ["-m", "gjmctl", "run", SCENARIO, "-q", "-o", str(record)]
        else:
            arguments = ["-c", "import pinocchio"]
        times[kind] = _timed(arguments, folder)
    times["wall_time"] = float(gjmctl.load_run(record).meta["wall_time"])
    times["ratio"] = times["run"] / (times["import"] + times["wall_time"])
    return times


def _pairs(runs: int) -> list[dict[str, float]]:
    with tempfile.TemporaryDirectory(prefix="bench_cli_") as folder:
        _pair(Path(folder), 0)  # warm-up: the byte-code caches and the OS's file cache
        return [_pair(Path(folder), index) for index in range(runs)]


def _spread(values: list[float]) -> str:
    return f"median {statistics.median(values):.3f}, {min(values):.3f}-{max(values):.3f}"


@pytest.mark.xfail(MISSED is not None, reason=f"missed: {MISSED}", strict=False)
@pytest.mark.benchmark(group="command-line start-up")
def test_cli_startup(benchmark, capsys) -> None:
    """Print and check the median ratio of :data:`RUNS` alternated pairs (module doc).

    The ``benchmark`` fixture is what makes ``--benchmark-only`` run this test; it times
    the pairs once, shown in their own group.
    """
    pairs = benchmark.pedantic(_pairs, args=(RUNS,), rounds=1, iterations=1)
    ratios = [pair["ratio"] for pair in pairs]
    benchmark.extra_info["ratios"] = ratios
    ratio = statistics.median(ratios)
    with capsys.disabled():
        print(f"\n{len(pairs)} alternated pairs, seconds and ratios:")
        for kind in ("run", "import", "wall_time"):
            print(f"  {kind:<10} {_spread([pair[kind] for pair in pairs])}")
        print(f"  ratio      {_spread(ratios)} (target <= {TARGET_RATIO:g})")
    assert ratio <= TARGET_RATIO, f"gjmctl run takes {ratio:.3f}x import pinocchio + its loop"
