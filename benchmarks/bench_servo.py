"""Speed of a single robot on velocity servos: ``planar_tracking_velocity``, three routes.

``planar_tracking_velocity`` (law (38) at T = 0.01 s, velocity servos, the
two-rate conversion (40) at T1 = 0.001 s, 15 s simulated) runs where
``gjmctl._native`` is built on the compiled control period
(:mod:`gjmctl.sim.compiled.single`: law, record row and the servo period in one
call a period; ``compiled``). The other two routes are what a user's own law inside
the two-rate converter runs (:class:`UsersLaw`, law (38) written again in Python): the
loop's Python step with the compiled servo period
(:class:`gjmctl.sim.compiled.single.CompiledServoPeriod`; ``servo period``, the route
``"auto"`` takes for it), and the Python step with the Python servo period
(:meth:`~gjmctl.control.TwoRateConverter.rate_command` and
:meth:`~gjmctl.servo_plant.VelocityServoPlant.advance` at each T1; ``python``, route ``"python"``).
The compiled servo period is kept where ``servo period`` saves at least 5 % of ``python``.
:func:`test_rounds` times, in interleaved rounds after a warm-up round:

* the whole run on each route (``run_scenario``, in memory);
* one compiled servo period from a state 3 s into the run (``period``: the
  n = 10 rate commands and plant steps of one T); the rest of a period, the
  law (38), the dynamics pass at kT, μ and the record row, is what the run's
  time per period has beyond it.

:func:`test_target` asserts the issue's target on the medians: the compiled
route at least 40× faster than real time (simulated / wall time, one core).

Run: ``python -m pytest benchmarks/bench_servo.py --benchmark-only -s``.
"""

from __future__ import annotations

import dataclasses
import statistics
import time
import timeit

import pytest

from gjmctl.control import TrackingLaw, TwoRateConverter
from gjmctl.sim import build, run, run_scenario
from gjmctl.sim.compiled.single import CompiledServoPeriod
from gjmctl.sim.spec import load_scenario

pytest.importorskip("gjmctl._native")

NAME = "planar_tracking_velocity"
SETUP = build(load_scenario(NAME))
TARGET_REAL_TIME_FACTOR = 40.0  # at least, the compiled route
#: None if the target is met, else the factor measured (the target test is then an xfail).
MISSED: str | None = None
ROUNDS = 5
PERIOD_CALLS = 200
WARMUP_TIME = 3.0  # [s] into the run: the state the servo period is timed from

SAMPLES: list[dict[str, float]] = []  # one per round: route -> s (a run) or s per call


class UsersLaw(TrackingLaw):
    """A user's law: law (38) again, but its ``command`` is its own (so it runs in Python)."""

    def command(self, state, target):
        return super().command(state, target)


def _period_call() -> object:
    """One compiled servo period from the state WARMUP_TIME into the run."""
    setup = SETUP
    compiled = setup.system.compiled_servo_period(setup)
    assert isinstance(compiled, CompiledServoPeriod)
    system, converter, state = setup.system, setup.controller, setup.initial
    for k in range(round(WARMUP_TIME / setup.period)):
        measured = system.measure(state)
        converter.command(measured, setup.trajectory.target(k * setup.period))
        state = compiled(state, measured)[0]
    measured = system.measure(state)
    return lambda: compiled(state, measured)


def _users_law_run(servos: bool) -> float:
    """The run with :class:`UsersLaw`, its servo periods compiled (route "auto") or not."""
    scenario = load_scenario(NAME)
    setup = build(scenario)
    law = UsersLaw.for_trajectory(setup.robot, setup.trajectory, **scenario.controller.gains())
    own = setup.with_controller(TwoRateConverter(law, setup.period, setup.rate_period))
    record = run(own if servos else dataclasses.replace(own, route="python"))
    assert record.meta["route"] == "python", record.meta["route_reason"]
    return float(record["time"][-1])


def one_round(period: object) -> None:
    """Each route's run once, in an order rotated every round, then the servo period."""
    runs = {
        "compiled": lambda: float(run_scenario(NAME)["time"][-1]),
        "servo period": lambda: _users_law_run(servos=True),
        "python": lambda: _users_law_run(servos=False),
    }
    turn, order, times = len(SAMPLES) % len(runs), list(runs), {}
    for route in order[turn:] + order[:turn]:
        start = time.perf_counter()
        times["simulated"] = runs[route]()
        times[route] = time.perf_counter() - start
    times["period"] = timeit.timeit(period, number=PERIOD_CALLS) / PERIOD_CALLS
    SAMPLES.append(times)


def medians() -> dict[str, float]:
    """Each quantity's median over the timed rounds (the warm-up left out); {} before."""
    timed = SAMPLES[1:]
    if len(timed) < ROUNDS:
        return {}
    return {key: statistics.median(sample[key] for sample in timed) for key in timed[0]}


@pytest.mark.benchmark(group="servo: one interleaved round")
def test_rounds(benchmark, capsys: pytest.CaptureFixture[str]) -> None:
    """The interleaved rounds; prints the medians, the real-time factors and the speed-ups."""
    benchmark.pedantic(one_round, args=(_period_call(),), rounds=ROUNDS, warmup_rounds=1)
    found = medians()
    if not found:
        return  # --benchmark-disable: one untimed round
    benchmark.extra_info.update(found)
    simulated = found["simulated"]
    routes = ("compiled", "servo period", "python")
    lines = [
        f"{route}: {found[route]:.3f} s for {simulated:g} s simulated, "
        f"{simulated / found[route]:.1f}x real time"
        for route in routes
    ]
    periods = simulated / SETUP.period
    per_period = (f"{route} {found[route] / periods * 1e6:.1f} µs" for route in routes)
    lines += [
        "run per period: " + ", ".join(per_period),
        f"compiled servo period alone: {found['period'] * 1e6:.1f} µs",
        f"run python / compiled: {found['python'] / found['compiled']:.2f}x, "
        f"servo period / compiled: {found['servo period'] / found['compiled']:.2f}x",
    ]
    with capsys.disabled():
        print(f"\nbench_servo, medians of {ROUNDS} interleaved rounds:\n  " + "\n  ".join(lines))


@pytest.mark.xfail(
    MISSED is not None, reason=f"missed: {MISSED} (docs/performance.md)", strict=False
)
@pytest.mark.benchmark(group="zz servo target")
def test_target(benchmark) -> None:
    """The compiled route's real-time factor on this run's medians (``benchmark``: for -only)."""
    benchmark.pedantic(lambda: None, rounds=1, iterations=1)
    found = medians()
    if not found:
        pytest.skip("needs the timed rounds of test_rounds in this run")
    factor = found["simulated"] / found["compiled"]
    assert factor >= TARGET_REAL_TIME_FACTOR, f"{NAME}: {factor:.1f}x real time"
