"""Section 6's argument on drives with a torque behind them (docs/experiments.md#drives).

Robot B (``planar_tracking_velocity``) and robots C (``coop_velocity``), each on ideal servos
and on drives of time constant T1/3 within the URDF's 1000 N·m, with the two-rate commands
at T1 and with the rates held over T: every number of the table in
docs/experiments.md#drives (tests/fixtures/servo_table.py prints it) measured afresh, to its
printed rounding plus 1 %. Then a team on drives whose robot 3 breaks down: its drives stop.
"""

from __future__ import annotations

import numpy as np
import pytest

import gjmctl
from tests.fixtures.servo_table import RUNS
from tests.test_docs_tables import agrees, table

pytestmark = pytest.mark.slow

#: The URDF effort limit of every joint of robots B and C [N·m].
EFFORT = 1000.0


def moving_error(record: gjmctl.RunRecord) -> float:
    """The largest ‖e_L‖ over 0–10 s, while the target moves [m]."""
    error = np.linalg.norm(record["position_error"], axis=1)
    return float(error[record["time"] <= 10.0].max())


def check_cell(measured: float, cell: str) -> None:
    """``measured`` [SI] agrees with a printed cell to its rounding plus 1 % (test_docs_tables)."""
    assert agrees(measured, cell.removesuffix(" s")), (measured, cell)


@pytest.mark.parametrize("scenario", ["planar_tracking_velocity", "coop_velocity"])
def test_the_drives_table_holds_and_rates_held_over_t_ask_more_torque(scenario) -> None:
    rows = table("| scenario | servos | largest drive torque")
    rows = [row for row in rows if row[0] == f"`{scenario}`"]
    assert [r[1] for r in rows] == list(RUNS)
    records = {}
    saturated = {}
    for _, servos, peaks, limit_time, moving, final in rows:
        record = gjmctl.run_scenario(scenario, **RUNS[servos])
        records[servos] = record
        assert record.complete
        check_cell(moving_error(record), moving)
        check_cell(float(np.linalg.norm(record["position_error"][-1])), final)
        torque = np.abs(np.asarray(record["torque_applied"], dtype=float))
        if peaks == "—":  # ideal servos have no torque to record
            assert np.isnan(torque).all()
            continue
        assert np.all(torque[:-1] <= EFFORT)  # the limit holds
        per_robot = np.nanmax(torque.reshape(len(torque), -1, 3), axis=(0, 2))
        for peak, cell in zip(per_robot, peaks.split(" / "), strict=True):
            check_cell(peak, cell)
        at_limit = np.nan_to_num(torque).max(axis=1) >= EFFORT - 1e-9
        saturated[servos] = at_limit.sum() * record.meta["period"]
        check_cell(saturated[servos], limit_time)  # seconds
    # held over T the drives sit at their limit more than 4 s longer
    assert saturated["drives, held over T"] > saturated["drives, two-rate at T1"] + 4.0
    ideal, two_rate, held = (moving_error(records[label]) for label in RUNS)
    # fed at T1 or held over T the drives track as the ideal servos do, to 0.3 %
    assert two_rate == pytest.approx(ideal, rel=3e-3) and held == pytest.approx(ideal, rel=3e-3)


def test_a_broken_robots_drives_give_no_torque_from_the_breakdown_on() -> None:
    record = gjmctl.run_scenario(
        "coop_velocity",
        simulation__servo="torque",
        simulation__duration=3.0,
        coop__faults=({"robot": 2, "time": 2.5, "mode": "limp"},),
    )
    assert record.complete
    # row i holds the period that starts at time[i]; the last row has no period after it
    start, torque = record["time"][:-1], np.asarray(record["torque_applied"])[:-1]
    broken = start >= 2.5 - 1e-9
    assert broken.sum() == 50
    assert np.all(torque[broken, 6:] == 0.0)  # robot 3 limp: its drives are off
    assert np.abs(torque[~broken, 6:]).max() > 50.0  # and worked before: 238 N·m
    assert np.abs(torque[broken, :6]).max() > 0.0  # robots 1 and 2 drive on
