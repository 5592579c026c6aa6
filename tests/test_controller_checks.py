"""A controller's output checked at the loop's boundary, every period of the Python step.

What the user's ``command()`` (and ``damping_margin()``) returns is generated (hypothesis):
wrong types, scalars, lists, wrong shapes, complex, boolean and text entries, NaN and ±inf,
a bad W, and exceptions of any kind; also outputs that are fine but not float arrays (lists,
integers, float32), which must run as their float values. A bad one must end the run with a
ControllerError naming the controller, the period and what was wrong, the original exception
chained, and a saved record that holds every period up to the failing one (the first too).
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fuzz import PROFILE
from hypothesis import given, settings
from hypothesis import strategies as st

import gjmctl
import gjmctl.sim.loop
from gjmctl.control.base import ControlOutput
from gjmctl.exceptions import ControllerError, DivergenceError, GjmctlError
from gjmctl.record import load_run
from gjmctl.sim import build, load_scenario, run

#: sixdof_basic for 0.05 s: periods k = 0 … 5 on the Python step (a user's law).
SETUP = build(load_scenario("sixdof_basic").with_overrides({"simulation.duration": 0.05}))
JOINTS = SETUP.robot.n
PERIODS = round(SETUP.duration / SETUP.period) + 1
EXAMPLES = 150 * (10 if PROFILE == "long" else 1)
GENERATED = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None)


def good_torque(step: int) -> np.ndarray:
    """What the scripted controller commands before it goes wrong: small, different each k."""
    return np.linspace(-0.1, 0.1, JOINTS) * (step + 1)


GOOD = object()  # Scripted's command() keeps giving good torques


class Scripted(gjmctl.Controller):
    """Good torques until period ``bad_at``, then ``output`` (raised, if it is an exception).

    ``margin``: what ``damping_margin`` gives from ``bad_at`` on (raised, if an exception).
    """

    def __init__(self, bad_at: int, output: Any = GOOD, margin: Any = GOOD) -> None:
        self.bad_at, self.output, self.margin = bad_at, output, margin
        self.step = -1

    def begin(self) -> None:
        self.step = -1

    def command(self, state, target):
        self.step += 1
        return self._at(self.output, ControlOutput(good_torque(self.step), None, 1.0))

    def damping_margin(self, state, period, target=None):
        return self._at(self.margin, 0.5)

    def _at(self, bad: Any, good: Any) -> Any:
        if self.step < self.bad_at or bad is GOOD:
            return good
        if isinstance(bad, BaseException):
            raise bad
        return bad


def _run(controller: Any, folder: Path) -> tuple[BaseException | None, Any]:
    """Run it on the Python step with an output; (the exception, the record)."""
    output = folder / "run.npz"
    try:
        return None, run(SETUP.with_controller(controller), output)
    except DivergenceError as stopped:
        return stopped, stopped.record


def _assert_stopped_at(
    stopped: BaseException | None, record: Any, bad_at: int, what: str, commanded: bool = False
) -> None:
    """The run ended in period ``bad_at`` with a ControllerError saying ``what``; record kept.

    ``commanded``: the controller's command of that period was good (its μ was not).
    """
    assert isinstance(stopped, DivergenceError), stopped
    cause = stopped.__cause__
    assert isinstance(cause, ControllerError), repr(cause)
    message = str(cause)
    assert message.startswith(f"controller Scripted, period k = {bad_at}: "), message
    assert what in message and "\n" not in message, (what, message)
    assert message in str(stopped) and message in record.meta["status"]
    saved = load_run(record.path)  # the partial record is on disk, the failing period in it
    assert not saved.complete and saved.steps == bad_at + 1
    np.testing.assert_array_equal(saved["time"], SETUP.period * np.arange(bad_at + 1))
    for k in range(bad_at):
        np.testing.assert_array_equal(saved["torque_command"][k], good_torque(k))
    if commanded:
        np.testing.assert_array_equal(saved["torque_command"][bad_at], good_torque(bad_at))
    else:
        assert np.isnan(saved["torque_command"][bad_at]).all()
    assert (
        np.isnan(saved["damping_margin"][bad_at])
        and (saved["damping_margin"][:bad_at] == 0.5).all()
    )
    assert np.isfinite(saved["q"]).all() and np.isfinite(saved["v"]).all()


# --- generated bad outputs, each with the phrase its message must have --------------------------

finite = st.floats(-1e3, 1e3, allow_nan=False)
vectors = st.lists(finite, min_size=JOINTS, max_size=JOINTS)


class Unprintable:
    """An object whose ``repr`` raises (the message must not)."""

    def __repr__(self) -> str:
        raise RuntimeError("no repr")


def _not_an_output() -> st.SearchStrategy[tuple[Any, str]]:
    things = st.one_of(
        st.none(),
        st.builds(Unprintable),
        finite,
        st.text(max_size=5),
        vectors,  # a bare list of torques
        vectors.map(np.array),  # a bare array
        vectors.map(tuple),  # a plain tuple
        st.dictionaries(st.just("torque"), vectors),
    )
    return things.map(lambda thing: (thing, "not a gjmctl.ControlOutput"))


def _wrong_shape() -> st.SearchStrategy[tuple[Any, str]]:
    count = st.integers(0, 12).filter(lambda m: m != JOINTS)
    by_count = count.map(lambda m: (ControlOutput(np.zeros(m)), f"{m} torques for {JOINTS} joints"))
    shapes = st.lists(st.integers(1, JOINTS), min_size=2, max_size=3).map(tuple)
    by_shape = shapes.map(lambda s: (ControlOutput(np.zeros(s)), f"torques of shape {s}"))
    scalar = st.one_of(finite, finite.map(np.float64)).map(
        lambda x: (ControlOutput(x), f"the scalar torque {float(x)!r}")
    )
    return st.one_of(by_count, by_shape, scalar)


def _wrong_entries() -> st.SearchStrategy[tuple[Any, str]]:
    complex_ = st.tuples(vectors, finite).map(
        lambda v: (ControlOutput(np.array(v[0]) + 1j * v[1]), "complex torques")
    )
    boolean = st.lists(st.booleans(), min_size=JOINTS, max_size=JOINTS).map(
        lambda v: (ControlOutput(np.array(v)), "boolean torques")
    )
    text = st.lists(st.text(max_size=3), min_size=JOINTS, max_size=JOINTS).map(
        lambda v: (ControlOutput(v), "non-numeric")
    )
    holes = st.tuples(vectors, st.integers(0, JOINTS - 1)).map(
        lambda v: (ControlOutput([*v[0][: v[1]], None, *v[0][v[1] + 1 :]]), "non-numeric")
    )
    ragged = vectors.map(lambda v: (ControlOutput([v[:2], v[2:]]), "NumPy cannot read"))
    return st.one_of(complex_, boolean, text, holes, ragged)


def _not_finite() -> st.SearchStrategy[tuple[Any, str]]:
    def spoiled(case: tuple[list[float], int, float]) -> tuple[Any, str]:
        values, index, bad = case
        values = list(values)
        values[index] = bad
        first = next(i for i, x in enumerate(values) if not math.isfinite(x))
        return ControlOutput(np.array(values)), f"torque[{first}] = {values[first]}"

    bad = st.sampled_from([math.nan, math.inf, -math.inf])
    return st.tuples(vectors, st.integers(0, JOINTS - 1), bad).map(spoiled)


def _bad_lyapunov() -> st.SearchStrategy[tuple[Any, str]]:
    values = st.one_of(
        st.sampled_from([math.inf, -math.inf, 1j, "W", None, [1.0], np.ones(2)]),
        st.complex_numbers(allow_nan=False, allow_infinity=False).filter(lambda z: z.imag != 0),
    )
    return values.map(lambda w: (ControlOutput(np.zeros(JOINTS), None, w), "lyapunov = "))


def _raised() -> st.SearchStrategy[tuple[Any, str]]:
    kinds = st.sampled_from([RuntimeError, KeyError, ZeroDivisionError, TypeError, GjmctlError])
    return st.tuples(kinds, st.text("abcxyz ", min_size=1, max_size=12)).map(
        lambda c: (c[0](c[1]), f"command() raised {c[0].__name__}: ")
    )


bad_outputs = st.one_of(
    _not_an_output(), _wrong_shape(), _wrong_entries(), _not_finite(), _bad_lyapunov(), _raised()
)


def test_a_bad_output_ends_the_run_naming_controller_and_period_with_the_record_kept(tmp_path):
    @GENERATED
    @given(bad_outputs, st.integers(0, PERIODS - 1))
    def check(case, bad_at):
        output, what = case
        folder = Path(tempfile.mkdtemp(dir=tmp_path))
        stopped, record = _run(Scripted(bad_at, output), folder)
        _assert_stopped_at(stopped, record, bad_at, what)
        if isinstance(output, BaseException):  # the user's own exception, chained
            assert stopped.__cause__.__cause__ is output
        else:  # a value: nothing to chain
            assert stopped.__cause__.__cause__ is None
        assert [p.name for p in folder.iterdir()] == ["run.npz"]  # no temporary left

    check()


def test_a_bad_damping_margin_ends_the_run_too(tmp_path):
    margins = st.one_of(
        st.sampled_from([None, "0.5", [0.5], np.ones(2), 1j, math.inf, True]).map(
            lambda m: (m, "damping_margin() returned ")
        ),
        st.sampled_from([RuntimeError("μ"), np.linalg.LinAlgError("singular")]).map(
            lambda e: (e, f"damping_margin() raised {type(e).__name__}: ")
        ),
    )

    @settings(GENERATED, max_examples=max(EXAMPLES // 5, 20))
    @given(margins, st.integers(0, PERIODS - 1))
    def check(case, bad_at):
        margin, what = case
        stopped, record = _run(
            Scripted(bad_at, margin=margin), Path(tempfile.mkdtemp(dir=tmp_path))
        )
        _assert_stopped_at(stopped, record, bad_at, what, commanded=True)

    check()


# --- outputs that are fine, if not float arrays ---------------------------------------------------

real_vectors = st.one_of(
    vectors,  # a list
    vectors.map(tuple),
    st.lists(st.integers(-100, 100), min_size=JOINTS, max_size=JOINTS).map(np.array),
    vectors.map(lambda v: np.array(v, dtype=np.float32)),
)
real_numbers = st.one_of(
    finite, st.integers(-100, 100), finite.map(np.float32), finite.map(np.array), st.just(math.nan)
)


def test_an_output_that_is_fine_but_not_floats_runs_as_its_float_values(tmp_path):
    @settings(GENERATED, max_examples=max(EXAMPLES // 5, 20))
    @given(real_vectors, real_numbers, real_numbers)
    def check(torque, lyapunov, margin):
        class Loose(gjmctl.Controller):
            def command(self, state, target):
                return ControlOutput(torque, None, lyapunov)

            def damping_margin(self, state, period, target=None):
                return margin

        record = run(SETUP.with_controller(Loose()), Path(tempfile.mkdtemp(dir=tmp_path)) / "r.npz")
        assert record.complete and record.steps == PERIODS
        expected = np.asarray(torque, dtype=float)
        np.testing.assert_array_equal(record["torque_command"], np.tile(expected, (PERIODS, 1)))
        np.testing.assert_array_equal(record["lyapunov"], np.full(PERIODS, float(lyapunov)))
        np.testing.assert_array_equal(record["damping_margin"], np.full(PERIODS, float(margin)))

    check()


# --- the other places a controller runs -----------------------------------------------------------


def test_a_controller_failing_inside_the_implicit_plant_keeps_its_period(tmp_path):
    """The discrete model (7) evaluates the law inside its step: a failure there too."""
    setup = build(
        load_scenario("sixdof_basic").with_overrides(
            {"simulation.duration": 0.05, "simulation.plant": "discrete_model"}
        )
    )

    class FailsOnItsThirdCall(gjmctl.Controller):
        calls = 0

        def command(self, state, target):
            self.calls += 1
            if self.calls == 3:
                raise ArithmeticError("third")
            return ControlOutput(np.zeros(JOINTS))

    law = FailsOnItsThirdCall()
    with pytest.raises(DivergenceError, match=r"command\(\) raised ArithmeticError: third") as e:
        run(setup.with_controller(law), tmp_path / "run.npz")
    saved = load_run(tmp_path / "run.npz")
    assert saved.steps >= 1 and not saved.complete and law.calls == 3  # not called again
    assert e.value.__cause__.__cause__.args == ("third",)


def test_a_cooperative_law_failing_on_the_python_step_is_named_with_its_robot(tmp_path):
    setup = build(load_scenario("coop_basic").with_overrides({"simulation.duration": 0.05}))
    setup = dataclasses.replace(setup, route="python")
    failing = setup.controllers[1]
    calls = []

    def command(measurement, target):
        calls.append(1)
        if len(calls) == 3:
            raise np.linalg.LinAlgError("singular share")
        return type(failing).command(failing, measurement, target)

    object.__setattr__(failing, "command", command)  # this instance's command only
    with pytest.raises(DivergenceError) as stopped:
        run(setup, tmp_path / "coop.npz")
    message = str(stopped.value.__cause__)
    assert message.startswith("robot 1's controller DistributedLaw(") and message.endswith(
        "period k = 2: command() raised LinAlgError: singular share"
    )
    saved = load_run(tmp_path / "coop.npz")
    assert saved.steps == 3 and np.isnan(saved["gjm_determinant"][2, 1])
    joints = [branch.robot.n for branch in setup.system.tree.branches]
    first, last = joints[0], joints[0] + joints[1]  # robot 1's entries
    torque = saved["torque_command"]
    assert np.isnan(torque[2, first:last]).all() and np.isfinite(torque[:2]).all()
    assert np.isfinite(np.delete(torque[2], range(first, last))).all()


def test_begin_raising_is_a_controller_error_before_any_period(tmp_path):
    class NoStart(gjmctl.Controller):
        def begin(self):
            raise OSError("the rig is off")

        def command(self, state, target):
            raise AssertionError("never called")

    with pytest.raises(ControllerError, match=r"controller NoStart: begin\(\) raised OSError") as e:
        run(SETUP.with_controller(NoStart()), tmp_path / "run.npz")
    assert isinstance(e.value.__cause__, OSError)
    assert not (tmp_path / "run.npz").exists()  # no period ran: nothing to keep


class PassThrough:
    """A guard that checks nothing (the loop without the checks)."""

    def __init__(self, controllers: Any) -> None:
        self.controllers, self.failure = list(controllers), None

    def check(self, step: int) -> None:
        """Nothing to check."""


def _record_of(setup: Any) -> Any:
    """The run's record, also of a run that diverges (``singularity_inverse`` does at 0.02 s)."""
    try:
        return run(setup)
    except DivergenceError as diverged:
        return diverged.record


@pytest.mark.parametrize("name", ["sixdof_dispersed", "singularity_inverse", "coop_basic"])
def test_the_checks_change_no_number_of_a_bundled_law_on_the_python_step(name, monkeypatch):
    setup = build(load_scenario(name).with_overrides({"simulation.duration": 0.2}))
    setup = dataclasses.replace(setup, route="python")
    checked = _record_of(setup)
    monkeypatch.setattr(gjmctl.sim.loop, "ControllerGuard", PassThrough)
    unchecked = _record_of(setup)
    assert checked.meta["status"] == unchecked.meta["status"] and checked.steps > 1
    assert checked.channels.keys() == unchecked.channels.keys()
    for channel, values in checked.channels.items():
        np.testing.assert_array_equal(values, unchecked.channels[channel], err_msg=channel)
