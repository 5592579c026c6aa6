"""Real-time factors of the cooperative runs (simulated time / wall time, one core).

Two bundled scenarios, shortened, each run by ``gjmctl.run_scenario`` (scenario
loaded, system built, run in memory, as a user runs it):

* ``coop_velocity`` over 1 s: three planar robots on velocity servos, the
  share models (47)(48) and observers (50) at T1 = 0.001 s, law (38) at
  T = 0.01 s;
* ``coop_tracking`` over 3 s: the same robots on the held-torque plant,
  law (38) with each robot's distributed GJM (46).

:func:`test_rounds` times both in interleaved rounds (the order rotated each
round, a warm-up round left out) and prints the medians; :func:`test_target`
asserts each target on them. Missed targets are ``xfail(strict=False)`` with
the value measured when they were last looked at (docs/performance.md); both are
met since the compiled cooperative period (gjmctl.sim.coop_period): 21.7x and
72.8x on a loaded machine, against 10.2-10.7x and 17.6-19.0x before it.

Run: ``python -m pytest benchmarks/bench_coop_runs.py --benchmark-only -s``.
"""

from __future__ import annotations

import statistics
import time

import pytest

from gjmctl.sim import run_scenario

ROUNDS = 5
#: scenario: simulated duration [s] of the timed run
RUNS = {"coop_velocity": 1.0, "coop_tracking": 3.0}
#: scenario: (real-time factor at least, None if met, else the factor measured: an xfail)
TARGETS = {"coop_velocity": (15.0, None), "coop_tracking": (40.0, None)}

SAMPLES: list[dict[str, float]] = []  # one per round: scenario -> wall time [s]


def _xfail(name: str) -> list[pytest.MarkDecorator]:
    measured = TARGETS[name][1]
    reason = f"missed: {measured} measured (docs/performance.md, targets)"
    return [] if measured is None else [pytest.mark.xfail(strict=False, reason=reason)]


def one_round() -> None:
    """Each run once, in an order rotated every round."""
    order, times = list(RUNS), {}
    turn = len(SAMPLES) % len(order)
    for name in order[turn:] + order[:turn]:
        start = time.perf_counter()
        record = run_scenario(name, simulation__duration=RUNS[name])
        times[name] = time.perf_counter() - start
        assert record.complete, record.meta["status"]
    SAMPLES.append(times)


def factors() -> dict[str, float]:
    """Each run's real-time factor from its median wall time (warm-up left out); {} before."""
    timed = SAMPLES[1:]
    if len(timed) < ROUNDS:
        return {}
    return {name: RUNS[name] / statistics.median(s[name] for s in timed) for name in RUNS}


@pytest.mark.benchmark(group="coop runs: one interleaved round")
def test_rounds(benchmark, capsys: pytest.CaptureFixture[str]) -> None:
    benchmark.pedantic(one_round, rounds=ROUNDS, warmup_rounds=1)
    found = factors()
    if not found:
        return  # --benchmark-disable: one untimed round
    benchmark.extra_info.update(found)
    lines = [
        f"{name} {RUNS[name]:g} s simulated: {found[name]:.1f}x real time "
        f"(target >= {TARGETS[name][0]:g}x)"
        for name in RUNS
    ]
    with capsys.disabled():
        heading = f"\nbench_coop_runs, medians of {ROUNDS} interleaved rounds:\n  "
        print(heading + "\n  ".join(lines))


@pytest.mark.parametrize("name", [pytest.param(name, marks=_xfail(name)) for name in TARGETS])
@pytest.mark.benchmark(group="zz coop runs targets")
def test_target(benchmark, name: str) -> None:
    """One run's real-time factor target on this run's medians."""
    benchmark.pedantic(lambda: None, rounds=1, iterations=1)
    found = factors()
    if name not in found:
        pytest.skip("needs the timed rounds of test_rounds in this run")
    assert found[name] >= TARGETS[name][0], f"{name}: {found[name]:.1f}x"
