"""Records and results as a user explores them: θ, tables with units, short reprs, clear misses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import gjmctl
from gjmctl.exceptions import ControllerError, RunRecordError
from gjmctl.record import REPR_LIMIT
from gjmctl.sweep.table import SweepTable


@pytest.fixture(scope="module")
def basic() -> gjmctl.RunRecord:
    return gjmctl.run_scenario("sixdof_basic", simulation__duration=1.0)


@pytest.fixture(scope="module")
def coop() -> gjmctl.RunRecord:
    return gjmctl.run_scenario("coop_velocity", simulation__duration=0.2)


def test_theta_is_the_joints_of_q(basic, coop) -> None:
    """θ of one robot is q[:, 7:]; of the cooperative robots, each robot's joints in order."""
    np.testing.assert_array_equal(basic["theta"], basic["q"][:, 7:])
    assert basic.theta.shape == basic["theta_dot"].shape
    np.testing.assert_allclose(basic["theta"][0], [-0.5, -1.0, 2.0, 0.0, np.pi / 2 - 1.0, 0.0])
    assert coop.theta.shape == coop["theta_dot"].shape
    start, stop = coop.meta["robots"][1]["q_slice"]
    first = coop.meta["robots"][1]["theta_slice"][0]
    n = stop - start - 7
    np.testing.assert_array_equal(coop.theta[:, first : first + n], coop["q"][:, start + 7 : stop])
    assert "theta" in basic.names and "theta" not in basic.channels


def test_to_pandas_names_every_component_with_its_unit(basic, coop) -> None:
    pandas = pytest.importorskip("pandas")
    frame = basic.to_pandas()
    assert isinstance(frame, pandas.DataFrame) and len(frame) == basic.steps
    assert frame.columns[0] == "time [s]"
    for column in ("q[p.x] [m]", "q[quat.w]", "theta[joint1] [rad]", "frame_twist[wz] [rad/s]"):
        assert column in frame.columns, column
    np.testing.assert_array_equal(frame["theta[joint6] [rad]"], basic["theta"][:, 5])
    np.testing.assert_array_equal(
        frame["torque_command[joint3] [N·m]"], basic["torque_command"][:, 2]
    )
    width = sum(int(np.prod(values.shape[1:])) for values in basic.channels.values())
    # every component once, the derived θ and rotation trace added
    assert frame.shape[1] == width + basic.theta.shape[1] + 1
    np.testing.assert_array_equal(frame["rotation_trace"], basic["rotation_trace"])
    wide = coop.to_pandas()
    assert "estimated_wrench[0,5] [N·m]" in wide.columns and len(wide) == coop.steps


def test_reprs_stay_short_whatever_the_run(basic) -> None:
    long = gjmctl.run_scenario("sixdof_basic")  # 40 s, 4001 steps
    for record in (basic, long):
        text = repr(record)
        assert len(text) <= REPR_LIMIT and "sixdof_basic" in text and "complete" in text
    summary = gjmctl.summarize(long)
    assert len(repr(summary)) <= 2000
    assert str(summary) == "\n".join(line.strip() for line in summary.lines())
    assert "(≈ rad)" in str(summary) and "kg·m/s" in str(summary)
    rows = tuple({"id": i, "status": "done"} for i in range(10_000))
    table = SweepTable(Path("sweep"), ("controller.kL",), rows, 10_000)
    assert len(repr(table)) <= 2000 and "10000 of 10000 points" in repr(table)


def test_a_missing_channel_names_the_closest(basic) -> None:
    with pytest.raises(RunRecordError, match=r"no channel 'thetta'; did you mean 'theta'"):
        basic["thetta"]
    with pytest.raises(RunRecordError, match=r"it has: time, q, v"):
        basic["nothing_like_it"]


def test_summarize_takes_a_path_and_run_scenario_a_bar(tmp_path, capsys) -> None:
    path = tmp_path / "run.npz"
    record = gjmctl.run_scenario(
        "sixdof_basic", output=path, progress=True, simulation__duration=0.2
    )
    assert "sixdof_basic" in capsys.readouterr().err  # tqdm's bar
    assert str(gjmctl.summarize(path)) == str(gjmctl.summarize(record))
    assert gjmctl.summarize(str(path)).simulated_time == pytest.approx(0.2)


def test_any_object_with_command_runs() -> None:
    """README: any object with command(state, target) — no Controller base, no begin()."""

    class Zero:
        def command(self, state, target):
            return gjmctl.ControlOutput(np.zeros(state.theta.shape))

    record = gjmctl.run_scenario("sixdof_basic", controller=Zero(), simulation__duration=0.1)
    assert record.complete and record.meta["controller"] == "Zero"
    assert np.abs(record["torque_command"]).max() == 0.0


def test_a_run_stopped_in_its_first_period_keeps_that_period_and_an_empty_one_says_so() -> None:
    """A law that fails at k = 0: DivergenceError with a record of that one period (its state,
    NaN torques), not a KeyError; a record of no step reads as empty."""

    class Broken:
        def command(self, state, target):
            raise ControllerError("singular at the start")

    with pytest.raises(gjmctl.DivergenceError, match="singular at the start") as stopped:
        gjmctl.run_scenario("sixdof_basic", controller=Broken(), simulation__duration=0.1)
    record = stopped.value.record
    assert record.steps == 1 and not record.complete and "1 steps to t = 0 s" in repr(record)
    assert np.isnan(record["torque_command"]).all() and np.isfinite(record["q"]).all()
    empty = gjmctl.record.Recorder({"scenario_name": "x"}).record(False, "stopped")
    assert empty.steps == 0 and "empty" in repr(empty)
