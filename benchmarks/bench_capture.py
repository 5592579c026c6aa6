"""Speed of the capture runs on the compliant plant: ``dual_cage`` and ``sixdof_approach``.

Both run the loop's Python step (a capture's plant is not the held-torque one), whose plant
intervals run in the compiled ``ContactRK4`` (native/contact_rk4.cpp) where
``gjmctl._native`` is built. :func:`test_rounds` times, in interleaved rounds after a
warm-up round:

* each whole run (``run_scenario``, in memory);
* one plant interval of the cage, the box 4 cm into the left cup and tumbling (T = 5 ms at
  the run's steps), on the compiled loop and on the Python one
  (``CompliantScenePlant(..., native=False)``): what the compiled loop saves.

:func:`test_target` asserts the issue's target on the medians: every capture run takes no
longer than a fifth of its simulated time (at least 5× real time, one core).

Run: ``python -m pytest benchmarks/bench_capture.py --benchmark-only -s``.
"""

from __future__ import annotations

import time
import timeit

import numpy as np
import pytest

from benchmarks.rounds import round_medians
from gjmctl.capture.plant import CompliantScenePlant
from gjmctl.sim import run_scenario
from tests.test_capture_compiled import CAGE, CUP, _state

pytest.importorskip("gjmctl._native")

RUNS = {"dual_cage": 3.0, "sixdof_approach": 15.0}  # simulated [s]
TARGET_REAL_TIME_FACTOR = 5.0  # at least: a run in a fifth of its simulated time
ROUNDS = 5
INTERVAL_CALLS = 20

SAMPLES: list[dict[str, float]] = []  # one per round: quantity -> s (a run) or s per call


def _interval(native: bool):
    """One 5 ms interval of the cage through the contact, on the compiled or Python loop."""
    state = _state(CAGE, CUP, np.array([0.0, 0.0, 0.04]), np.array([0.1, 0.2, 0.0]),
                   np.array([0.1, 0.0, 0.0, 1.0, 0.0, 5.0]), np.zeros(12))  # fmt: skip
    plant = CompliantScenePlant(CAGE, 1e-3, 1e-9, native=native)
    torque = np.zeros(12)
    return lambda: plant.strike(state, torque, 0.005)


def one_round(compiled: object, python: object) -> None:
    """Each run once, in an order rotated every round, then the two intervals."""
    names, times = list(RUNS), {}
    turn = len(SAMPLES) % len(names)
    for name in names[turn:] + names[:turn]:
        start = time.perf_counter()
        run_scenario(name)
        times[name] = time.perf_counter() - start
    for key, call in (("interval compiled", compiled), ("interval python", python)):
        times[key] = timeit.timeit(call, number=INTERVAL_CALLS) / INTERVAL_CALLS
    SAMPLES.append(times)


def medians() -> dict[str, float]:
    """Each quantity's median over the timed rounds (the warm-up left out); {} before."""
    return round_medians(SAMPLES, ROUNDS)


@pytest.mark.benchmark(group="capture: one interleaved round")
def test_rounds(benchmark, capsys: pytest.CaptureFixture[str]) -> None:
    """The interleaved rounds; prints the medians, the real-time factors and the speed-up."""
    benchmark.pedantic(
        one_round, args=(_interval(True), _interval(False)), rounds=ROUNDS, warmup_rounds=1
    )
    found = medians()
    if not found:
        return  # --benchmark-disable: one untimed round
    benchmark.extra_info.update(found)
    lines = [
        f"{name}: {found[name]:.3f} s for {simulated:g} s simulated, "
        f"{simulated / found[name]:.1f}x real time"
        for name, simulated in RUNS.items()
    ]
    compiled, python = found["interval compiled"], found["interval python"]
    lines.append(
        f"one cage interval in contact: compiled {compiled * 1e3:.2f} ms, python "
        f"{python * 1e3:.2f} ms ({python / compiled:.1f}x)"
    )
    with capsys.disabled():
        print(f"\nbench_capture, medians of {ROUNDS} interleaved rounds:\n  " + "\n  ".join(lines))


@pytest.mark.benchmark(group="zz capture target")
def test_target(benchmark) -> None:
    """Each run's real-time factor on this run's medians (``benchmark``: for -only)."""
    benchmark.pedantic(lambda: None, rounds=1, iterations=1)
    found = medians()
    if not found:
        pytest.skip("needs the timed rounds of test_rounds in this run")
    for name, simulated in RUNS.items():
        factor = simulated / found[name]
        assert factor >= TARGET_REAL_TIME_FACTOR, f"{name}: {factor:.1f}x real time"
