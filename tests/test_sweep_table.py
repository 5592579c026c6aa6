"""Sweep tables and folders (gjmctl/sweep/table.py): pandas, folders written before the split.

``fixtures/legacy/sweep_v1`` was written by ``gjmctl sweep sixdof_fast_wrist
--set controller.kL=1e4,2e4,4e4 --set simulation.duration=0.3 --workers 1``
before the package was split (main 38ae9c2): kL = 1e4 diverged (failed), the
other two are done, and all three left a row file and a (partial or whole)
record. It was written again by the same commit with the scenario's
description reworded (it no longer cites a file outside this repository), so
it still differs from today's bundled text in words only. The tests work on a
copy of it.
"""

from __future__ import annotations

import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

import gjmctl
from gjmctl.exceptions import MissingDependencyError
from gjmctl.sim.spec import load_scenario
from gjmctl.sweep import METRICS, SweepTable, load_sweep, metrics, sweep

LEGACY = Path(__file__).parent / "fixtures" / "legacy" / "sweep_v1"
LEGACY_SETS = {"controller.kL": "1e4,2e4,4e4", "simulation.duration": "0.3"}
#: kL = 1e4 (diverged), 2e4, 4e4, in grid order.
LEGACY_IDS = ("e62ae5de10e8a9e6", "e2a9cfec7379629c", "ec150ebf33ab3eec")
#: A re-run point against the row main wrote (same code path, reordered arithmetic allowed).
RTOL = 1e-9
#: The rerun point's overrides (kL = 2e4), as a fresh run.
FRESH = {"controller__kL": 2e4, "simulation__duration": 0.3}


@pytest.fixture
def legacy(tmp_path: Path) -> Path:
    """A copy of the legacy sweep folder (the fixture itself is never written)."""
    return Path(shutil.copytree(LEGACY, tmp_path / "sweep_v1"))


def _mtimes(directory: Path) -> dict[str, int]:
    return {path.name: path.stat().st_mtime_ns for path in (directory / "runs").iterdir()}


def test_legacy_folder_loads(legacy: Path) -> None:
    table = load_sweep(legacy)
    assert table.points == len(table) == 3
    assert table.parameters == ("controller.kL", "simulation.duration")
    assert table.columns == (
        "id",
        "status",
        "controller.kL",
        "simulation.duration",
        *METRICS,
        "message",
        "record",
    )
    assert tuple(table.column("id")) == LEGACY_IDS
    assert table.column("status") == ["failed", "done", "done"]
    assert table.column("controller.kL") == [1e4, 2e4, 4e4]
    assert "diverged" in table[0]["message"]
    assert all(math.isnan(value) for value in table.column("settling_time"))  # JSON null
    for index, row in enumerate(table):
        record = table.record(index)
        assert record.complete == (row["status"] == "done")
        again = metrics(record)._asdict()
        for name in ("final_position_error", "peak_torque", "simulated_time"):
            assert again[name] == row[name], name


def test_legacy_folder_plots(legacy: Path, tmp_path: Path) -> None:
    figure = gjmctl.plot_sweep(legacy, "controller.kL", "final_position_error", tmp_path / "kL.png")
    assert (tmp_path / "kL.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (axes,) = figure.axes
    assert axes.get_title() == "sweep_v1: 2 done, 1 failed (not shown)"
    xs, ys = axes.lines[0].get_data()
    np.testing.assert_array_equal(xs, [2e4, 4e4])
    np.testing.assert_array_equal(ys, load_sweep(legacy).column("final_position_error")[1:])


def test_legacy_folder_resumes(legacy: Path, tmp_path: Path) -> None:
    # Today's bundled scenario: its description was reworded since the folder was written
    # (ids hash the text), so resuming maps it to the text sweep.json keeps.
    scenario = "sixdof_fast_wrist"
    stored = json.loads((legacy / "sweep.json").read_text())["scenario_text"]
    assert load_scenario(scenario).text != stored
    before = load_sweep(legacy)
    files = _mtimes(legacy)
    resumed = sweep(scenario, LEGACY_SETS, legacy, workers=1, progress=False)
    assert _mtimes(legacy) == files  # every point has its row: nothing ran
    assert resumed.rows == before.rows
    assert json.loads((legacy / "sweep.json").read_text())["points"] == list(LEGACY_IDS)

    gone = LEGACY_IDS[1]
    (legacy / "runs" / f"{gone}.json").unlink()
    rerun = sweep(scenario, LEGACY_SETS, legacy, workers=1, progress=False)
    after = _mtimes(legacy)
    changed = {name for name in files if after.get(name) != files[name]}
    assert changed == {f"{gone}.json", f"{gone}.npz"}  # exactly that point ran again
    assert [row["id"] for row in rerun] == list(LEGACY_IDS)
    old, new = before[1], rerun[1]
    assert new["controller.kL"] == old["controller.kL"] == 2e4
    # The rerun point is today's run of that point (same code path as a fresh run) ...
    try:
        fresh_run, status, message = gjmctl.run_scenario(scenario, **FRESH), "done", ""
    except gjmctl.DivergenceError as error:
        fresh_run, status, message = error.record, "failed", str(error)
    fresh = metrics(fresh_run)
    assert (new["status"], new["message"]) == (status, message)
    assert new["simulated_time"] == fresh.simulated_time
    for name in ("final_position_error", "final_orientation_error"):
        assert math.isclose(new[name], getattr(fresh, name), rel_tol=RTOL), name
    # ... and not the old plant's row: the point is past the sampled-data limit (μ = 2.05),
    # its oscillation grows; the old plant (classical RK4, fixed 2.5 ms steps) ran it to
    # 0.3 s, today's error-controlled plant diverges at 0.20 s, as fixed steps 16 times
    # finer do (the old row is the old integrator's error, docs/experiments.md#plant-step).
    assert (old["status"], old["simulated_time"]) == ("done", 0.3)
    assert status == "failed" and "diverged at t = 0.200 s" in message
    assert rerun[0] == before[0] and rerun[2] == before[2]


def test_to_pandas(legacy: Path) -> None:
    table = load_sweep(legacy)
    frame = table.to_pandas()
    assert list(frame.columns) == list(table.columns)
    assert len(frame) == 3
    assert list(frame["id"]) == list(LEGACY_IDS)
    assert frame["controller.kL"].dtype == np.float64
    assert frame["settling_time"].dtype == np.float64 and frame["settling_time"].isna().all()
    assert frame.loc[frame["status"] == "done", "controller.kL"].tolist() == [2e4, 4e4]
    np.testing.assert_array_equal(
        frame["final_position_error"], table.column("final_position_error")
    )


def test_to_pandas_keeps_parameter_types(tmp_path: Path) -> None:
    rows = tuple(
        {
            "id": f"{robots}",
            "status": "done",
            "coop.robots": robots,
            "initial.theta": [0.1 * robots, 0.0],
            "controller.law": "transpose",
            **dict.fromkeys(METRICS, 1.0),
            "settling_time": math.nan,
            "message": "",
            "record": "",
        }
        for robots in (2, 3)
    )
    table = SweepTable(tmp_path, ("coop.robots", "initial.theta", "controller.law"), rows, 2)
    frame = table.to_pandas()
    assert frame["coop.robots"].dtype == np.int64
    assert frame["initial.theta"].tolist() == [[0.2, 0.0], [0.30000000000000004, 0.0]]
    assert frame["controller.law"].tolist() == ["transpose", "transpose"]
    assert all(frame[name].dtype == np.float64 for name in METRICS)
    empty = SweepTable(tmp_path, ("coop.robots",), (), 2).to_pandas()
    assert list(empty.columns) == ["id", "status", "coop.robots", *METRICS, "message", "record"]
    assert len(empty) == 0


def test_to_pandas_without_pandas(legacy: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas raises ImportError
    with pytest.raises(MissingDependencyError, match=r"pip install pandas.*gjmctl\[pandas\]"):
        load_sweep(legacy).to_pandas()
    assert issubclass(MissingDependencyError, gjmctl.GjmctlError)


def test_resuming_maps_only_a_reworded_scenario(legacy: Path) -> None:
    from gjmctl.sweep.resume import resumed_scenario

    stored = json.loads((legacy / "sweep.json").read_text())["scenario_text"]
    reworded = load_scenario("sixdof_fast_wrist")
    assert resumed_scenario(legacy, reworded).text == stored
    changed = reworded.with_overrides({"simulation.period": 0.005})
    assert resumed_scenario(legacy, changed) is changed  # another spec: new ids, new runs
