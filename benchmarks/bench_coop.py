"""Speed of the cooperative controllers against the number of robots M.

For each M in :data:`COUNTS`, a generated ring of M ``planar3_arm`` robots
around the 3.0 m, 100 kg disc of experiment 5.3.1
(:func:`benchmarks.ring.ring_of_robots`), at one zero-momentum state
with random non-zero joint rates (seed :data:`SEED`). Two benchmark groups:

* ``coop step``: one control step of all M distributed controllers, what
  :func:`gjmctl.coop.simulate.simulate_coop` pays per control period minus
  the plant: the measured tree state from the plant's ``q, v``
  (``system.state_from_qv``, once per step: the sensors' read-out that every
  robot's measurement comes from), then for each robot h its measurement
  (:func:`gjmctl.coop.control.measure`: object pose and twist, its own
  joints) and its :meth:`DistributedLaw.command` (law (18) with its
  distributed GJM Jʰ (46), computed inside the command from robot h's branch
  model and its share). The record-only damping margin is not included.
* ``coop J_c``: the centralized GJM J_c (42) of the whole tree,
  ``system.state_from_qv(q, v).centralized_gjm`` from a fresh state.

The last test, :func:`test_scaling`, fits ``log t = a + b log M`` by least
squares to the pytest-benchmark medians of *this* run, prints both exponents
b and asserts b ≤ :data:`TARGET_EXPONENT` for the distributed step (the
centralized exponent is reported, no target). It also prints the same fits
from interleaved ``timeit`` rounds (every M taking turns), a cross-check less
exposed to the machine's load drifting between benchmarks.

Run: ``python -m pytest benchmarks/bench_coop.py --benchmark-only``
(see docs/performance.md).
"""

from __future__ import annotations

import statistics
import timeit
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from benchmarks.ring import ring_of_robots
from gjmctl.control import TransposeLaw
from gjmctl.control.base import Target
from gjmctl.coop import CooperativeSystem
from gjmctl.coop.control import DistributedLaw, RobotOutput, measure
from gjmctl.coop.distributed import centralized_gjm_from_parts, distributed_gjm

SEED = 20241213
COUNTS = (1, 2, 4, 8, 16)
TARGET_EXPONENT = 1.1  # at most, distributed step
#: Gains of coop_singular (law (18) on every robot).
GAINS = {"kL": 3e4, "kA": 3e4, "KL": [2e3, 2e3], "KA": 2e3}
#: A stationary target 0.5 m from the start along +y, object turned by 0.1 rad.
TARGET = Target(
    pin.rpy.rpyToMatrix(0.0, 0.0, 0.1), np.array([0.0, 0.5, 0.0]), np.zeros(3), np.zeros(3)
)


class Case:
    """One ring of M robots at one state, with its M controllers."""

    def __init__(self, count: int, rng: np.random.Generator) -> None:
        ring = ring_of_robots(count)
        self.count = count
        self.system: CooperativeSystem = ring.system
        rates = [rng.uniform(-0.3, 0.3, branch.n) for branch in self.system.branches]
        state = self.system.state(ring.object_pose, ring.thetas, rates)
        self.q = state.q.copy()
        self.v = state.v.copy()
        law = TransposeLaw(self.system.robots[0], **GAINS)
        self.controllers = [DistributedLaw(self.system, h, law) for h in range(count)]

    def step(self) -> list[RobotOutput]:
        """One control step of all M distributed controllers (no plant)."""
        measured = self.system.state_from_qv(self.q, self.v)
        return [law.command(measure(measured, h), TARGET) for h, law in enumerate(self.controllers)]

    def centralized(self) -> np.ndarray:
        """J_c (42) of the whole tree from a fresh state."""
        return self.system.state_from_qv(self.q, self.v).centralized_gjm


_rng = np.random.default_rng(SEED)
CASES = {count: Case(count, _rng) for count in COUNTS}
ROUTES: dict[str, Callable[[Case], object]] = {
    "distributed": Case.step,
    "centralized": Case.centralized,
}

#: pytest-benchmark fixtures of this run, by (route, M); filled by the benchmarks.
RESULTS: dict[tuple[str, int], object] = {}


def check_cases() -> None:
    """The timed calls compute what they claim (else the timings mean nothing)."""
    for count, case in CASES.items():
        measured = case.system.state_from_qv(case.q, case.v)
        assert np.abs(measured.theta_dot_c).min() > 0.0
        np.testing.assert_allclose(np.abs(measured.tree.momentum.linear).max(), 0.0, atol=1e-9)
        outputs = case.step()
        assert len(outputs) == count
        for h, output in enumerate(outputs):
            assert output.torque.shape == (case.system.branch(h).n,)
            assert np.all(np.isfinite(output.torque)) and np.abs(output.torque).max() > 0.0
            expected = distributed_gjm(
                case.system, h, measured.object_pose, measured.thetas[h], 1.0 / count
            )
            np.testing.assert_allclose(output.gjm.gjm, expected.gjm, rtol=1e-12, atol=1e-12)
        centralized = case.centralized()
        assert centralized.shape == (len(case.system.rows), case.system.n)
        np.testing.assert_allclose(
            centralized_gjm_from_parts(measured), centralized, rtol=1e-9, atol=1e-9
        )


def test_cases() -> None:
    check_cases()


# --- the benchmarks -----------------------------------------------------------------------------


@pytest.mark.parametrize("count", COUNTS)
@pytest.mark.benchmark(group="coop step (M distributed controllers)")
def test_distributed_step(benchmark, count: int) -> None:
    benchmark.extra_info["robots"] = count
    case = CASES[count]
    benchmark(case.step)
    RESULTS["distributed", count] = benchmark


@pytest.mark.parametrize("count", COUNTS)
@pytest.mark.benchmark(group="coop J_c (centralized GJM, whole tree)")
def test_centralized_gjm(benchmark, count: int) -> None:
    benchmark.extra_info["robots"] = count
    case = CASES[count]
    benchmark(case.centralized)
    RESULTS["centralized", count] = benchmark


# --- the exponents, from this run ---------------------------------------------------------------


def fit_exponent(counts: tuple[int, ...], seconds: list[float]) -> float:
    """Least-squares slope b of ``log t = a + b log M``."""
    slope, _ = np.polyfit(np.log(np.asarray(counts, dtype=float)), np.log(seconds), 1)
    return float(slope)


def _median_seconds(fixture: object) -> float | None:
    stats = getattr(fixture, "stats", None)
    return None if stats is None else stats.stats.median


def _interleaved_medians(rounds: int = 15, budget: int = 64) -> dict[tuple[str, int], float]:
    """Median time per call of every route and M, timed in interleaved rounds [s]."""
    keys = [(route, count) for route in ROUTES for count in COUNTS]
    timers = {
        (route, count): timeit.Timer(lambda r=route, c=count: ROUTES[r](CASES[c]))
        for route, count in keys
    }
    samples: dict[tuple[str, int], list[float]] = {key: [] for key in keys}
    for _ in range(rounds):
        for key, timer in timers.items():
            route, count = key
            calls = max(2, budget // count) if route == "distributed" else budget
            samples[key].append(timer.timeit(calls) / calls)
    return {key: statistics.median(values) for key, values in samples.items()}


def _report(title: str, medians: dict[tuple[str, int], float]) -> tuple[list[str], float]:
    lines = [title]
    exponents = {}
    for route in ROUTES:
        times = [medians[route, count] for count in COUNTS]
        exponents[route] = fit_exponent(COUNTS, times)
        cells = ", ".join(
            f"M={count} {t * 1e6:.0f} µs" for count, t in zip(COUNTS, times, strict=True)
        )
        lines.append(f"  {route:11s} {cells}  |  exponent b = {exponents[route]:.3f}")
    per_robot = ", ".join(f"{medians['distributed', count] / count * 1e6:.0f}" for count in COUNTS)
    lines.append(f"  distributed per robot [µs]: {per_robot}")
    lines.append(
        f"  distributed exponent {exponents['distributed']:.3f} (target <= {TARGET_EXPONENT:g}), "
        f"centralized exponent {exponents['centralized']:.3f} (no target)"
    )
    return lines, exponents["distributed"]


@pytest.mark.benchmark(group="zz scaling cross-check (interleaved timeit, one round)")
def test_scaling(benchmark, capsys: pytest.CaptureFixture[str]) -> None:
    """Print the fitted exponents and check the distributed one (the module's final test).

    The ``benchmark`` fixture is what makes ``--benchmark-only`` run this test;
    it times the interleaved cross-check once, which is shown in its own group.
    """
    check_cases()
    cross_check = benchmark.pedantic(_interleaved_medians, rounds=1, iterations=1)
    keys = [(route, count) for route in ROUTES for count in COUNTS]
    medians = {key: _median_seconds(RESULTS.get(key)) for key in keys}
    with capsys.disabled():
        print()
        print("\n".join(_report("cross-check, interleaved timeit medians:", cross_check)[0]))
        if None in medians.values():
            print("pytest-benchmark medians: not all benchmarks ran in this session")
        else:
            lines, _ = _report("pytest-benchmark medians (primary):", medians)
            print("\n".join(lines))
    if None in medians.values():
        pytest.skip("the exponents need every benchmark of this module timed in the same run")
    _, exponent = _report("", medians)
    assert exponent <= TARGET_EXPONENT, (
        f"distributed step grows as M^{exponent:.3f} (target <= {TARGET_EXPONENT:g})"
    )
