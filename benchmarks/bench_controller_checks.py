"""Cost of the loop's per-period checks (the 5 % rule).

The Python step calls every controller through :class:`gjmctl.sim.controller_checks.
ControllerGuard`, which checks what ``command()`` and ``damping_margin()`` return every
period; on both routes the loop asks :meth:`gjmctl.sim.interrupts.PeriodInterrupts.check`
after every period whether a Ctrl-C came. The rule: a check that runs every period costs
less than 5 % of a control period.

The run is ``sixdof_basic`` (robot A, 5 s simulated: 501 periods) with :class:`UsersLaw`,
law (18) whose ``command`` is a user's own, so it takes the Python step. :func:`test_rounds`
times, in interleaved rounds after a warm-up round, the order turned every round:

* ``checked``: the run as it is, CPU time per period;
* ``unchecked``: the same run with the guard replaced by one that passes the controllers
  through and checks nothing (:class:`Unchecked`) — the baseline, measured in the same run;
  ``run difference``: the round's checked − unchecked;
* ``guarded call`` and ``bare call``: one ``command()`` and one ``damping_margin()`` at a
  state of the run, through the guard and straight, in :data:`PAIRS` interleaved pairs of
  batches of :data:`CALLS` calls, each the fastest batch's time per call (the least disturbed
  by other work on the machine); ``checks``: their difference;
* ``compiled``: ``sixdof_basic`` itself (law (18), the compiled route), CPU time per period, and
  ``interrupt check``: one :meth:`~gjmctl.sim.interrupts.PeriodInterrupts.check`.

:func:`test_target` asserts the rule on the medians, from the calls (the run's difference is
printed too, but it is within the rounds' noise): ``checks`` / (the checked run's time per
period) < 5 %, and the interrupt check over a compiled period (the shortest) < 5 %.

Run: ``python -m pytest benchmarks/bench_controller_checks.py --benchmark-only -s``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import statistics
import time
import timeit
from collections.abc import Iterator
from typing import Any

import pytest

import gjmctl.sim.loop
from gjmctl.control import TransposeLaw
from gjmctl.sim import build, run
from gjmctl.sim.controller_checks import ControllerGuard
from gjmctl.sim.interrupts import PeriodInterrupts
from gjmctl.sim.spec import load_scenario

NAME = "sixdof_basic"
DURATION = 5.0  # [s] simulated
TARGET_SHARE = 0.05  # at most, of a control period
ROUNDS = 9
CALLS = 200
PAIRS = 25
SAMPLES: list[dict[str, float]] = []  # one per round: quantity -> s (a run) or s per call


class UsersLaw(TransposeLaw):
    """A user's law: law (18) again, but its ``command`` is its own (so it runs in Python)."""

    def command(self, state, target):
        return super().command(state, target)


class Unchecked:
    """A guard that checks nothing: the controllers as they are (the baseline)."""

    def __init__(self, controllers: Any) -> None:
        self.controllers = list(controllers)
        self.failure = None

    def check(self, step: int) -> None:
        """Nothing to check."""


def _setup() -> Any:
    scenario = load_scenario(NAME).with_overrides({"simulation.duration": DURATION})
    setup = build(scenario)
    law = UsersLaw(setup.robot, **scenario.controller.gains())
    return setup.with_controller(law)


SETUP = _setup()


@contextlib.contextmanager
def unchecked() -> Iterator[None]:
    """The loop with :class:`Unchecked` in place of the guard."""
    gjmctl.sim.loop.ControllerGuard = Unchecked
    try:
        yield
    finally:
        gjmctl.sim.loop.ControllerGuard = ControllerGuard


COMPILED = build(load_scenario(NAME).with_overrides({"simulation.duration": DURATION}))


def _timed_run(checks: bool, setup: Any = SETUP, route: str = "python") -> float:
    with contextlib.nullcontext() if checks else unchecked():
        start = time.process_time()  # this process's CPU: less moved by other work than the wall
        record = run(setup)
        elapsed = time.process_time() - start
    assert record.complete and record.meta["route"] == route, record.meta["route_reason"]
    return elapsed / record.steps


def _interrupt_check() -> float:
    interrupts = PeriodInterrupts()
    try:
        return timeit.timeit(interrupts.check, number=1000 * CALLS) / (1000 * CALLS)
    finally:
        interrupts.close()


def _calls() -> dict[str, Any]:
    """One period's controller calls at a state 1 s into the run, through the guard and bare."""
    system, law = SETUP.system, SETUP.controller
    record = run(dataclasses.replace(SETUP, duration=1.0))
    state = system.robot.dynamics.state(record["q"][-1], record["v"][-1])
    target = SETUP.trajectory.target(1.0)
    guarded = ControllerGuard([law]).controllers[0]

    def through(controller: Any) -> Any:
        return lambda: (
            controller.command(state, target),
            controller.damping_margin(state, SETUP.period),
        )

    return {"guarded call": through(guarded), "bare call": through(law)}


def one_round(calls: dict[str, Any]) -> None:
    """Both runs once, in an order turned every round, then the calls."""
    runs = {
        "checked": lambda: _timed_run(True),
        "unchecked": lambda: _timed_run(False),
        "compiled": lambda: _timed_run(True, COMPILED, "compiled"),
    }
    turn, order, times, names = len(SAMPLES) % len(runs), list(runs), {}, list(calls)
    for name in order[turn:] + order[:turn]:
        times[name] = runs[name]()
    batches: dict[str, list[float]] = {name: [] for name in calls}
    for pair in range(PAIRS):  # the two in turn, the order turned every pair
        for name in names[pair % 2 :] + names[: pair % 2]:
            batches[name].append(timeit.timeit(calls[name], number=CALLS) / CALLS)
    times.update({name: min(batch) for name, batch in batches.items()})  # the least disturbed
    times["checks"] = times["guarded call"] - times["bare call"]
    times["run difference"] = times["checked"] - times["unchecked"]
    times["interrupt check"] = _interrupt_check()
    SAMPLES.append(times)


def medians() -> dict[str, float]:
    """Each quantity's median over the timed rounds (the warm-up left out); {} before."""
    timed = SAMPLES[1:]
    if len(timed) < ROUNDS:
        return {}
    return {key: statistics.median(sample[key] for sample in timed) for key in timed[0]}


def shares(found: dict[str, float]) -> tuple[float, float, float]:
    """The controller checks' cost from the calls and from the runs, each as a share of a
    checked Python period, and the interrupt check's as a share of a compiled period."""
    period = found["checked"]
    calls = found["checks"] / period
    runs = found["run difference"] / period
    return calls, runs, found["interrupt check"] / found["compiled"]


@pytest.mark.benchmark(group="controller checks: one interleaved round")
def test_rounds(benchmark, capsys: pytest.CaptureFixture[str]) -> None:
    """The interleaved rounds; prints the medians and the checks' share of a period."""
    benchmark.pedantic(one_round, args=(_calls(),), rounds=ROUNDS, warmup_rounds=1)
    found = medians()
    if not found:
        return  # --benchmark-disable: one untimed round
    benchmark.extra_info.update(found)
    calls, runs, interrupt = shares(found)
    lines = [
        f"CPU per period, checked {found['checked'] * 1e6:.1f} µs, unchecked "
        f"{found['unchecked'] * 1e6:.1f} µs: difference {runs:+.2%} of a period",
        f"command() + damping_margin(): guarded {found['guarded call'] * 1e6:.2f} µs, bare "
        f"{found['bare call'] * 1e6:.2f} µs: the checks {found['checks'] * 1e6:.2f} µs, "
        f"{calls:.2%} of a period",
        f"interrupt check {found['interrupt check'] * 1e9:.0f} ns, compiled period "
        f"{found['compiled'] * 1e6:.1f} µs: {interrupt:.2%} of a period",
    ]
    with capsys.disabled():
        print(f"\nbench_controller_checks, medians of {ROUNDS} rounds:\n  " + "\n  ".join(lines))


@pytest.mark.benchmark(group="zz controller checks target")
def test_target(benchmark) -> None:
    """The checks cost under 5 % of a period (``benchmark``: for --benchmark-only)."""
    benchmark.pedantic(lambda: None, rounds=1, iterations=1)
    found = medians()
    if not found:
        pytest.skip("needs the timed rounds of test_rounds in this run")
    calls, _, interrupt = shares(found)
    assert calls < TARGET_SHARE, f"the controller checks take {calls:.2%} of a period"
    assert interrupt < TARGET_SHARE, f"the interrupt check takes {interrupt:.2%} of a period"
