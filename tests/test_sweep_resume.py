"""A resumed sweep verifies before it trusts (gjmctl/sweep/resume.py).

A finished point's record is reopened; a point whose record was deleted, truncated or
corrupted, or whose row file was damaged, runs again — exactly those — and one warning
line names their files. The sweep is six points of a short planar3 scenario (1 s
simulated, about 0.1 s each) and a point that fails before its run starts (no record),
on one 2-worker cluster shared by the tests.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import short_planar_scenario

import gjmctl
from gjmctl.cli import main
from gjmctl.sweep import ResumeWarning, load_sweep, sweep
from gjmctl.sweep.cluster import local_cluster

SHORT = short_planar_scenario(1.0)
#: Six points that run, and kL = -1, which the law refuses before the run (no record).
GAINS = "2e4,3e4,4e4,5e4,6e4,7e4,-1"


@pytest.fixture(scope="module")
def cluster():
    with local_cluster(2) as local:
        yield local.scheduler_address


def _files(folder: Path) -> dict[str, int]:
    """Each file of the sweep's ``runs`` folder and its modification time [ns]."""
    return {path.name: path.stat().st_mtime_ns for path in (folder / "runs").iterdir()}


def _corrupt(record: Path) -> str:
    """Flip one bit in the middle of the data of the record's largest channel; its entry."""
    with zipfile.ZipFile(record) as archive:
        entry = max(archive.infolist(), key=lambda info: info.file_size)
    with record.open("r+b") as stream:
        stream.seek(entry.header_offset + 26)  # the local header's name and extra lengths
        name, extra = np.frombuffer(stream.read(4), dtype="<u2")
        stream.seek(entry.header_offset + 30 + int(name) + int(extra) + entry.file_size // 2)
        byte = stream.read(1)[0]
        stream.seek(-1, 1)
        stream.write(bytes([byte ^ 0x10]))
    return entry.filename


def test_resume_runs_again_exactly_the_points_whose_files_are_damaged(
    cluster, tmp_path: Path, capsys
) -> None:
    scenario, folder = tmp_path / "short.toml", tmp_path / "sweep"
    scenario.write_text(SHORT)
    argv = ["sweep", str(scenario), "--set", f"controller.kL={GAINS}", "--scheduler", cluster]
    argv += ["-q", "-o", str(folder)]
    assert main(argv) == 0
    first = {row["id"]: row for row in load_sweep(folder)}
    ran = [point for point, row in first.items() if row["record"]]
    assert len(first) == 7 and len(ran) == 6  # the refused gain has a row and no record
    deleted, truncated, corrupted, bad_row = ran[:4]
    runs = folder / "runs"
    (runs / f"{deleted}.npz").unlink()
    size = (runs / f"{truncated}.npz").stat().st_size
    with (runs / f"{truncated}.npz").open("r+b") as stream:
        stream.truncate(size // 2)
    entry = _corrupt(runs / f"{corrupted}.npz")
    row_text = (runs / f"{bad_row}.json").read_text()
    (runs / f"{bad_row}.json").write_text(row_text[: len(row_text) // 2])
    before = _files(folder)
    capsys.readouterr()

    assert main(argv) == 0
    captured = capsys.readouterr()
    (line,) = captured.err.splitlines()  # one line, and nothing else on stderr
    assert line == (
        f"gjmctl: warning: {folder}: 4 finished points run again: runs/{deleted}.npz is missing; "
        f"runs/{truncated}.npz is not a readable run record (.npz): BadZipFile: File is not a "
        f"zip file; runs/{corrupted}.npz is not a readable run record (.npz): BadZipFile: Bad "
        f"CRC-32 for file {entry!r}; runs/{bad_row}.json is not a readable row"
    )
    assert "7 points: 6 done, 1 failed" in captured.out
    after = _files(folder)
    changed = {name for name in after if after[name] != before.get(name)}
    damaged = (deleted, truncated, corrupted, bad_row)
    assert changed == {f"{point}.{kind}" for point in damaged for kind in ("npz", "json")}
    again = {row["id"]: row for row in load_sweep(folder)}
    for point in damaged:  # the same run as the first time (the same code on the same input)
        record = gjmctl.load_run(folder / again[point]["record"])
        assert record.complete
        for name in ("final_position_error", "peak_torque", "simulated_time"):
            assert again[point][name] == first[point][name], name
    assert all(again[point] == first[point] for point in first if point not in damaged)

    assert main(argv) == 0  # verified: nothing to run, nothing to say
    assert capsys.readouterr().err == "" and _files(folder) == after


def test_the_python_api_warns_once_naming_the_point(cluster, tmp_path: Path) -> None:
    sets = {"controller.kL": "2e4,3e4"}
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT)
    table = sweep(scenario, sets, tmp_path / "sweep", scheduler=cluster, progress=False)
    gone = table[1]["record"]
    (tmp_path / "sweep" / gone).unlink()
    with pytest.warns(ResumeWarning) as caught:
        again = sweep(scenario, sets, tmp_path / "sweep", scheduler=cluster, progress=False)
    assert [str(w.message) for w in caught] == [
        f"{tmp_path / 'sweep'}: 1 finished point run again: {gone} is missing"
    ]
    assert [row["status"] for row in again] == ["done", "done"]
    assert gjmctl.load_run(tmp_path / "sweep" / gone).complete
