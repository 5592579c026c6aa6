"""Running sweeps (gjmctl/sweep/runner.py): same results as single runs, resuming, failures,
lost workers, the command line.

Every sweep here runs a SHORT planar3 scenario (stationary target, 2 s
simulated, about 0.1 s of wall time a point) or a LONGER one (8 s, about
0.5 s a point) where a worker or the sweep must be killed mid-run. Sweeps
share one 2-worker Dask cluster (``cluster``) except the one that checks the
embedded default cluster and the one that kills a worker.
"""

from __future__ import annotations

import json
import logging
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import short_planar_scenario

import gjmctl
from gjmctl.cli import main
from gjmctl.sweep import SweepError, expand, metrics, run_point, sweep
from gjmctl.sweep import cluster as sweep_cluster
from gjmctl.sweep.cluster import CLUSTER_CONFIG, LOOP_TRIES, connect, local_cluster
from gjmctl.sweep.runner import finished_row

SHORT = short_planar_scenario(2.0, plant="torque")
LONGER = SHORT.replace("duration = 2.0", "duration = 8.0").replace('"short"', '"longer"')
#: Worker and single runs execute the same code on the same binaries; the
#: records agree bit for bit in practice, this leaves room for BLAS threading.
RTOL = 1e-12


@pytest.fixture(scope="module")
def scenario_files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("scenarios")
    (folder / "short.toml").write_text(SHORT)
    (folder / "longer.toml").write_text(LONGER)
    return {"short": folder / "short.toml", "longer": folder / "longer.toml"}


@pytest.fixture(scope="module")
def cluster():
    with local_cluster(2) as local:  # the sweep's own local cluster
        yield local.scheduler_address


def _mtimes(directory: Path) -> dict[str, int]:
    return {path.name: path.stat().st_mtime_ns for path in (directory / "runs").iterdir()}


# --- same results as one by one -----------------------------------------------------------------


def test_eight_points_match_single_runs(scenario_files, tmp_path: Path) -> None:
    sets = {
        "controller.kL": "4e4,8e4",
        "controller.kA": [4e4, 8e4],
        "initial.theta": "random:2:seed=3:spread=0.1",
    }
    table = sweep(scenario_files["short"], sets, tmp_path, workers=2, progress=False)
    assert len(table) == table.points == 8
    assert table.parameters == ("controller.kL", "controller.kA", "initial.theta")
    scenario = gjmctl.load_scenario(scenario_files["short"])
    points = expand(scenario, sets)
    assert [row["id"] for row in table] == [point.id for point in points]
    for row, point in zip(table, points, strict=True):
        assert row["status"] == "done", row["message"]
        single = gjmctl.run_scenario(scenario, **point.overrides)
        expected = metrics(single)._asdict()
        for name, value in expected.items():
            assert math.isclose(row[name], value, rel_tol=RTOL), name
        swept = gjmctl.load_run(tmp_path / row["record"])
        for channel, values in single.channels.items():
            np.testing.assert_allclose(swept[channel], values, rtol=RTOL, atol=0, err_msg=channel)
        assert row["wall_time"] > 0
        assert row["settling_time"] < 2.0
    loaded = gjmctl.load_sweep(tmp_path)
    assert [row["id"] for row in loaded] == [row["id"] for row in table]
    lines = (tmp_path / "results.csv").read_text().splitlines()
    assert len(lines) == 9
    assert lines[0].split(",")[:3] == ["id", "status", "controller.kL"]


# --- rows back from the workers ---------------------------------------------------------------


class _EndedTask:
    """An ended Dask future: its ``status`` and its result or exception, counting fetches."""

    def __init__(self, status: str, result: object = None) -> None:
        self.status, self._result, self.fetches = status, result, 0

    def result(self) -> object:
        self.fetches += 1
        if isinstance(self._result, BaseException):
            raise self._result
        return self._result


def test_a_row_the_worker_saved_is_read_not_fetched(scenario_files, tmp_path: Path) -> None:
    scenario = gjmctl.load_scenario(scenario_files["short"])
    (point,) = expand(scenario, {"controller.kL": "5e4"})
    (tmp_path / "sweep.json").write_text(json.dumps({"session": "mine"}))
    saved = run_point(scenario, point, str(tmp_path), "mine")  # what the worker did
    assert saved.saved and saved.record is None
    task = _EndedTask("finished", saved)
    row = finished_row(tmp_path, point, task)
    assert task.fetches == 0
    assert json.dumps(row) == json.dumps(saved.row)  # the same row, key order and floats


def test_a_row_without_a_row_file_is_fetched_and_saved(scenario_files, tmp_path: Path) -> None:
    scenario = gjmctl.load_scenario(scenario_files["short"])
    (point,) = expand(scenario, {"controller.kL": "5e4"})
    remote = run_point(scenario, point)  # a worker that does not see the folder
    task = _EndedTask("finished", remote)
    row = finished_row(tmp_path, point, task)
    assert task.fetches == 1 and row == remote.row
    assert json.loads((tmp_path / "runs" / f"{point.id}.json").read_text()) == row
    loaded = gjmctl.load_run(tmp_path / row["record"])
    for channel, values in remote.record.channels.items():
        np.testing.assert_array_equal(loaded[channel], values, err_msg=channel)


def test_a_task_that_raised_is_failed_without_a_row_file(scenario_files, tmp_path: Path) -> None:
    scenario = gjmctl.load_scenario(scenario_files["short"])
    (point,) = expand(scenario, {"controller.kL": "5e4"})
    row = finished_row(tmp_path, point, _EndedTask("error", MemoryError("worker out of memory")))
    assert row["status"] == "failed" and "MemoryError: worker out of memory" in row["message"]
    assert math.isnan(row["final_position_error"]) and not (tmp_path / "runs").exists()


def test_local_cluster_settings_reach_the_workers(cluster) -> None:
    from dask.distributed import Client

    def settings() -> dict[str, object]:
        import dask

        return {key: dask.config.get(key) for key in CLUSTER_CONFIG}

    with Client(cluster) as client:
        assert list(client.run(settings).values()) == [CLUSTER_CONFIG] * 2
    assert settings() != CLUSTER_CONFIG  # set for the cluster only, not left in this process


def test_workers_stop_their_heartbeats_before_the_cluster_closes(monkeypatch) -> None:
    from dask.distributed import Client

    def beating(dask_worker) -> bool:
        return dask_worker.periodic_callbacks["heartbeat"].is_running()

    with local_cluster(2, quiet=logging.CRITICAL) as local, Client(local) as observer:
        assert list(observer.run(beating).values()) == [True, True]
        sweep_cluster.stop_heartbeats(observer)
        assert list(observer.run(beating).values()) == [False, False]
    stopped: list[object] = []
    monkeypatch.setattr(sweep_cluster, "stop_heartbeats", stopped.append)
    with sweep_cluster.client(1, None) as connected:  # a sweep's own cluster stops them as it ends
        assert stopped == []
    assert stopped == [connected]


# --- resuming -----------------------------------------------------------------------------------


def test_resume_skips_done_points(scenario_files, cluster, tmp_path: Path) -> None:
    first = sweep(
        scenario_files["short"], {"controller.kL": "4e4,6e4"}, tmp_path, scheduler=cluster
    )
    before = _mtimes(tmp_path)
    assert len(before) == 4  # two records, two rows
    second = sweep(
        scenario_files["short"],
        {"controller.kL": "4e4,6e4,8e4,1e5"},
        tmp_path,
        scheduler=cluster,
        progress=False,
    )
    assert [row["status"] for row in second] == ["done"] * 4
    after = _mtimes(tmp_path)
    assert {name: after[name] for name in before} == before  # not re-run
    assert len(after) == 8
    assert second.rows[:2] == first.rows  # the same rows, wall times included


def test_killed_sweep_resumes(scenario_files, cluster, tmp_path: Path) -> None:
    arguments = ["sweep", str(scenario_files["longer"]), "--set", "controller.kL=2e4,3e4,4e4,5e4"]
    arguments += ["--set", "controller.kA=4e4,6e4", "--scheduler", cluster, "-q", "-o"]
    command = [sys.executable, "-m", "gjmctl", *arguments, str(tmp_path)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    runs = tmp_path / "runs"
    while not (runs.exists() and any(runs.glob("*.json"))):
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.01)
    process.send_signal(signal.SIGKILL)
    process.wait()
    before = _mtimes(tmp_path)
    rows_before = {name for name in before if name.endswith(".json")}
    assert 1 <= len(rows_before) < 8
    table = sweep(
        scenario_files["longer"],
        {"controller.kL": "2e4,3e4,4e4,5e4", "controller.kA": "4e4,6e4"},
        tmp_path,
        scheduler=cluster,
        progress=False,
    )
    assert [row["status"] for row in table] == ["done"] * 8
    after = _mtimes(tmp_path)
    assert {name: after[name] for name in rows_before} == {
        name: before[name] for name in rows_before
    }


# --- failures -----------------------------------------------------------------------------------


def test_diverging_point_is_failed_and_others_complete(
    scenario_files, cluster, tmp_path: Path
) -> None:
    table = sweep(
        scenario_files["short"],
        {"controller.kL": "5e4,1e9,1e5"},
        tmp_path,
        scheduler=cluster,
        progress=False,
    )
    assert [row["status"] for row in table] == ["done", "failed", "done"]
    failed = table[1]
    assert "diverged" in failed["message"]
    assert math.isnan(failed["settling_time"])
    assert not table.record(1).complete  # the partial record is kept
    assert (tmp_path / "runs" / f"{failed['id']}.json").exists()  # not retried on resume
    assert all(row["message"] == "" for row in (table[0], table[2]))


def test_gain_rejected_by_the_law_is_failed(scenario_files, cluster, tmp_path: Path) -> None:
    table = sweep(
        scenario_files["short"],
        {"controller.kL": [5e4, -1.0]},
        tmp_path,
        scheduler=cluster,
        progress=False,
    )
    assert [row["status"] for row in table] == ["done", "failed"]
    assert "kL" in table[1]["message"]
    assert table[1]["record"] == ""


def test_killed_worker_loses_no_point(scenario_files, tmp_path: Path) -> None:
    from dask.distributed import Client

    killed: dict[str, object] = {}
    with local_cluster(2, quiet=logging.CRITICAL) as local, Client(local) as observer:
        pids = observer.run(os.getpid)

        def kill_a_busy_worker() -> None:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                busy = {
                    address: keys
                    for address, keys in observer.processing().items()
                    if keys and address in pids
                }
                if busy and any((tmp_path / "runs").glob("*.json")):
                    address, keys = next(iter(busy.items()))
                    os.kill(pids[address], signal.SIGKILL)
                    killed.update(address=address, keys=list(keys))
                    return
                time.sleep(0.01)

        killer = threading.Thread(target=kill_a_busy_worker)
        killer.start()
        table = sweep(
            scenario_files["longer"],
            {"controller.kL": "2e4,3e4,4e4,5e4", "controller.kA": "4e4,6e4"},
            tmp_path,
            scheduler=local.scheduler_address,
            progress=False,
        )
        killer.join()
    assert killed, "no worker was killed mid-sweep"
    assert [row["status"] for row in table] == ["done"] * 8
    assert len(list((tmp_path / "runs").glob("*.npz"))) == 8
    lost = {key.removeprefix("gjmctl-point-") for key in killed["keys"]}
    assert lost <= {row["id"] for row in table}


# --- command line -------------------------------------------------------------------------------


def test_cli_sweep_and_plot(scenario_files, cluster, tmp_path: Path, capsys) -> None:
    directory = tmp_path / "sweep"
    status = main(
        [
            *("sweep", str(scenario_files["short"]), "--set", "controller.kL=5e4,1e9"),
            *("--scheduler", cluster, "-q", "-o", str(directory)),
        ]
    )
    assert status == 0
    out = capsys.readouterr().out
    assert "2 points: 1 done, 1 failed" in out and "diverged" in out
    rows = json.loads((directory / "results.json").read_text())["rows"]
    assert [row["status"] for row in rows] == ["done", "failed"]
    figure = tmp_path / "kL.png"
    status = main(
        [
            *("sweep-plot", str(directory), "--x", "controller.kL"),
            *("--y", "final_position_error", "-o", str(figure)),
        ]
    )
    assert status == 0
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--set", "controller.kL"], "expected FIELD=VALUES"),
        (["--set", "controller.kL=1", "--set", "controller.kL=2"], "given twice"),
        (["--set", "nothing.here=1"], "unknown field"),
        (["--set", "controller.kL=1", "--workers", "0"], "valid: whole numbers from 1 to"),
        (["--set", "controller.kL=1", "--scheduler", "nonsense"], "cannot connect"),
        (["--set", "controller.kL=1", "--workers", "2", "--scheduler", "x"], "own"),
    ],
)
def test_cli_mistakes(scenario_files, tmp_path: Path, capsys, arguments, message) -> None:
    status = main(["sweep", str(scenario_files["short"]), *arguments, "-o", str(tmp_path)])
    assert status == 2
    assert message in capsys.readouterr().err


class _LateLoops:
    """A client type whose event-loop thread misses Dask's 10 s ``late`` times, then connects."""

    def __init__(self, late: int) -> None:
        self.late, self.calls = late, []

    def __call__(self, scheduler: str, timeout: str) -> str:
        self.calls.append((scheduler, timeout))
        if len(self.calls) <= self.late:
            raise AssertionError  # as distributed.utils.LoopRunner._start_unlocked
        return "connected"


def test_a_client_whose_loop_thread_starts_late_is_tried_again() -> None:
    late = _LateLoops(LOOP_TRIES - 1)
    assert connect(late, "tcp://127.0.0.1:1") == "connected"
    assert late.calls == [("tcp://127.0.0.1:1", "10s")] * LOOP_TRIES
    never = _LateLoops(LOOP_TRIES)
    with pytest.raises(SweepError, match=f"did not start within 10 s, {LOOP_TRIES} times"):
        connect(never, "tcp://127.0.0.1:1")
    assert len(never.calls) == LOOP_TRIES


def test_plot_needs_numeric_columns(scenario_files, cluster, tmp_path: Path) -> None:
    table = sweep(
        scenario_files["short"],
        {"initial.theta": "[-0.8, 1.5, 0.8]"},
        tmp_path,
        scheduler=cluster,
        progress=False,
    )
    with pytest.raises(SweepError, match="not a number"):
        gjmctl.plot_sweep(table, "initial.theta", "settling_time")
    with pytest.raises(gjmctl.UnknownNameError, match="settling_time"):
        gjmctl.plot_sweep(tmp_path, "id", "settle")


def test_record_travels_back_without_a_shared_folder(scenario_files, tmp_path: Path) -> None:
    scenario = gjmctl.load_scenario(scenario_files["short"])
    (point,) = expand(scenario, {"controller.kL": "5e4"})
    elsewhere = run_point(scenario, point)  # no folder: as on a remote worker
    assert not elsewhere.saved and elsewhere.record.complete
    (tmp_path / "sweep.json").write_text(json.dumps({"session": "another"}))
    stale = run_point(scenario, point, str(tmp_path), "mine")
    assert not stale.saved and not (tmp_path / "runs").exists()
