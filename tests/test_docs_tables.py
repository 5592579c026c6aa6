"""The result tables of docs/experiments.md, parsed and compared with fresh runs.

Where a section's table is written by hand (rather than made by ``gjmctl.claims``), this
test reads it from the docs themselves — the rows, the units in the cells — and compares
every number with the same quantity of a fresh run of the bundled scenario. A printed
number must agree to half a unit of its last printed digit (its rounding) plus 1 % of
itself (the compiled plant's last bits and the order of sums on another machine). Tables:

* Experiment 3.1: ‖e_L‖, ‖e_A‖ and μ of ``sixdof_basic`` at 0, 10, 20, 40 and 80 s;
* Experiments 4.1 and 4.2: peak ‖e_L‖ over 0–10 s and 10–12 s and μ max of the five runs;
* Fig. 6's size: Case 1–3's peak ‖e_L‖ over 10–12 s for the path ending at 10.0–10.5 s.
* joint damping: the Panda's self-motion after 1 s, each plant, without and with D.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import numpy as np
import pytest

import gjmctl

DOCS = Path(__file__).resolve().parent.parent / "docs" / "experiments.md"
#: Units the tables print, in SI.
UNITS = {"m": 1.0, "mm": 1e-3, "µm": 1e-6, "": 1.0}
NUMBER = re.compile(
    r"^(?P<value>[-+]?\d+(?:\.(?P<decimals>\d+))?(?:e(?P<exponent>[-+]?\d+))?)\s*(?P<unit>mm|µm|m)?$"
)
#: The relative part of the tolerance (beyond the printed rounding).
RELATIVE = 0.01


def table(header: str) -> list[list[str]]:
    """The body rows of the docs' table whose header row starts with ``header``."""
    lines = DOCS.read_text(encoding="utf-8").splitlines()
    (start,) = [i for i, line in enumerate(lines) if line.startswith(header)]
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    assert rows, header
    return rows


def printed(cell: str) -> tuple[float, float]:
    """A printed quantity in SI and its rounding: half a unit of its last printed digit."""
    match = NUMBER.match(cell.replace("**", "").strip())
    assert match, cell
    exponent = int(match["exponent"] or 0) - len(match["decimals"] or "")
    scale = UNITS[match["unit"] or ""]
    return float(match["value"]) * scale, 0.5 * 10.0**exponent * scale


def agrees(measured: float, cell: str) -> bool:
    value, rounding = printed(cell)
    return abs(measured - value) <= rounding + RELATIVE * abs(value)


@functools.cache
def run(name: str, **overrides: float) -> gjmctl.RunRecord:
    return gjmctl.run_scenario(name, **overrides)


def at(record: gjmctl.RunRecord, time: float) -> int:
    return int(np.flatnonzero(np.isclose(record["time"], time, rtol=0.0, atol=1e-9))[0])


def peak_planar_error(record: gjmctl.RunRecord, start: float, end: float) -> float:
    time = record["time"]
    inside = (time >= start - 1e-9) & (time <= end + 1e-9)
    return float(np.linalg.norm(record["position_error"][inside, :2], axis=1).max())


def test_the_printed_numbers_are_read_with_their_rounding():
    assert printed("30.1 mm") == pytest.approx((0.0301, 5e-5))
    assert printed("9.7e-4") == pytest.approx((9.7e-4, 5e-6))
    assert printed("42 µm") == pytest.approx((42e-6, 0.5e-6))
    assert agrees(0.03012, "30.1 mm") and not agrees(0.0307, "30.1 mm")


def test_experiment_3_1s_table():
    record = run("sixdof_basic", simulation__duration=80.0)
    off = []
    for time, position, orientation, margin in table("| t [s] | ‖e_L‖ [m] | ‖e_A‖ | μ |"):
        k = at(record, float(time))
        measured = (
            np.linalg.norm(record["position_error"][k]),
            np.linalg.norm(record["orientation_error"][k]),
            record["damping_margin"][k],
        )
        off += [
            (time, cell, value)
            for value, cell in zip(measured, (position, orientation, margin), strict=True)
            if not agrees(float(value), cell)
        ]
    assert off == []


#: The robot B table's rows, by their first cell.
ROBOT_B_RUNS = {
    "Case 1": "planar_case1",
    "Case 2": "planar_case2",
    "Case 3": "planar_case3",
    "law (38)": "planar_tracking",
    "law (38) + velocity servos": "planar_tracking_velocity",
}


def test_experiments_4_1_and_4_2s_table():
    off = []
    rows = table("| run | peak ‖e_L‖ 0–10 s | peak ‖e_L‖ 10–12 s | μ max |")
    assert len(rows) == len(ROBOT_B_RUNS)
    for label, moving, target, margin in rows:
        (name,) = [
            run_name
            for key, run_name in ROBOT_B_RUNS.items()
            if label.startswith(key) and (key != "law (38)" or "servos" not in label)
        ]
        record = run(name)
        measured = (
            peak_planar_error(record, 0.0, 10.0),
            peak_planar_error(record, 10.0, 12.0),
            float(np.max(record["damping_margin"])),
        )
        off += [
            (label, cell, value)
            for value, cell in zip(measured, (moving, target, margin), strict=True)
            if not agrees(value, cell)
        ]
    assert off == []


def test_fig_6s_path_end_table():
    off = []
    for ends, *cases in table("| path ends at | Case 1 | Case 2 | Case 3 |"):
        end = float(ends.split()[0])
        for case, cell in enumerate(cases, start=1):
            record = run(f"planar_case{case}", target__duration=end)
            value = peak_planar_error(record, 10.0, 12.0)
            if not agrees(value, cell):
                off.append((ends, case, cell, value))
    assert off == []


def test_the_joint_damping_table():
    """‖(E − J*⁺J*) θ̇‖ after 1 s over its start, each plant, without and with D (the Panda)."""
    from gjmctl.sim.spec import parse_scenario
    from tests.test_joint_damping import self_motion_ratio, self_motion_scenario

    keys = {"no joint damping": "", "d = 0.5 N·m·s/rad on every joint": "joint_damping = 0.5"}
    off = []
    rows = table("| | held-torque plant | discrete model (7) |")
    assert [row[0] for row in rows] == list(keys)
    for label, *cells in rows:
        for plant, cell in zip(("torque", "discrete_model"), cells, strict=True):
            scenario = parse_scenario(self_motion_scenario(keys[label], plant=plant))
            value = self_motion_ratio(gjmctl.run_scenario(scenario))
            if not agrees(value, cell):
                off.append((label, plant, cell, value))
    assert off == []
