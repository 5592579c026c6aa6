"""Output safety: nothing but a regular file is replaced, a refused output costs no run, and a
finished run whose final write fails is kept in the temporary folder (exit 1).

Non-regular files are FIFOs made with ``os.mkfifo`` in ``tmp_path``; no test touches a device
node. The tests run as root too, where permission bits do not stop a write: an unwritable
output is made by a path whose parent is a file, or a folder where the file should be.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

import pytest

from gjmctl.cli import main
from gjmctl.exceptions import OutputError, RecordWriteError
from gjmctl.file_io import check_output, plain_file_name, write_atomically
from gjmctl.record import load_run
from gjmctl.sim import build, load_scenario, run

SHORT = {"simulation.duration": 0.05}


@pytest.fixture
def setup():
    return build(load_scenario("planar_case1").with_overrides(SHORT))


@pytest.fixture
def temporary(tmp_path, monkeypatch) -> Path:
    """The temporary folder gjmctl falls back to, inside tmp_path."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*") if p.name.endswith(".tmp"))


def test_a_fifo_at_the_output_path_is_refused_before_the_run_and_left_as_it_is(tmp_path, setup):
    fifo = tmp_path / "run.npz"
    os.mkfifo(fifo)
    steps = []
    with pytest.raises(OutputError, match=r"run\.npz is a FIFO \(named pipe\), not a regular"):
        run(setup, fifo, progress=lambda step, _: steps.append(step))
    assert steps == []  # refused before the first period
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert _leftovers(tmp_path) == []


def test_the_cli_refuses_a_fifo_with_one_line_and_status_2(tmp_path, capsys):
    fifo = tmp_path / "out.npz"
    os.mkfifo(fifo)
    assert main(["run", "planar_case1", "-q", "-o", str(fifo)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("gjmctl: error: run record") and "FIFO" in err and "\n" not in err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


@pytest.mark.parametrize("kind", ["folder", "parent is a file"])
def test_an_unwritable_output_is_refused_before_the_run_starts(tmp_path, setup, kind):
    if kind == "folder":
        output = tmp_path / "run.npz"
        output.mkdir()
        expected = "is a folder"
    else:
        (tmp_path / "plain").write_text("x")
        output = tmp_path / "plain" / "sub" / "run.npz"
        expected = "is a file, not a folder"
    steps = []
    with pytest.raises(OutputError, match=expected):
        run(setup, output, progress=lambda step, _: steps.append(step))
    assert steps == []


def test_write_atomically_never_replaces_a_non_regular_file_and_leaves_no_temporary(tmp_path):
    fifo = tmp_path / "figure.png"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="never replaces one"):
        write_atomically(fifo, lambda stream: stream.write(b"data"))
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and _leftovers(tmp_path) == []


def test_a_symbolic_link_is_followed_and_kept(tmp_path):
    target = tmp_path / "real.txt"
    target.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    write_atomically(link, lambda stream: stream.write(b"new"))
    assert link.is_symlink() and target.read_text() == "new"


def test_a_failed_final_write_keeps_the_record_in_the_temporary_folder(tmp_path, setup, temporary):
    folder = tmp_path / "out"
    folder.mkdir()
    output = folder / "run.npz"
    steps = round(setup.duration / setup.period)

    def swap_folder_for_a_file(step: int, _: int) -> None:
        if step == steps:  # after the pre-run check passed: the final write must fail
            folder.rmdir()
            folder.write_text("now a file")

    with pytest.raises(RecordWriteError) as raised:
        run(setup, output, progress=swap_folder_for_a_file)
    message = str(raised.value)
    kept = raised.value.record.path
    assert "\n" not in message and "run is complete" in message and str(kept) in message
    assert kept.parent == temporary and kept.name.startswith("gjmctl-planar_case1-")
    record = load_run(kept)
    assert record.complete and record.steps == steps + 1
    assert _leftovers(tmp_path) == []


def test_the_cli_exits_1_and_says_where_the_record_went(tmp_path, temporary, monkeypatch, capsys):
    import gjmctl.record

    output = tmp_path / "run.npz"
    real = gjmctl.record.write_atomically

    def failing(path, write):
        if Path(path) == output:
            raise OutputError(f"cannot write {path}: No space left on device")
        return real(path, write)

    monkeypatch.setattr(gjmctl.record, "write_atomically", failing)
    assert main(["run", "planar_case1", "-q", "-o", str(output)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "No space left on device" in err
    kept = Path(err.rsplit("the record is saved in ", 1)[1].split()[0])
    assert kept.parent == temporary and load_run(kept).complete


def test_a_default_name_from_the_scenario_is_a_plain_file_in_the_working_folder(
    tmp_path, monkeypatch
):
    """The scenario file's stem, not its ``name`` (which once named the record)."""
    text = (Path(load_scenario("planar_case1").path)).read_text()
    text = text.replace('name = "planar_case1"', 'name = "../../etc/x"').replace(
        "duration = 15.0", "duration = 0.05"
    )
    scenario = tmp_path / ".my case:1.toml"
    scenario.write_text(text)
    work = tmp_path / "work" / "deeper"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    assert main(["run", str(scenario), "-q"]) == 0
    assert sorted(os.listdir(work)) == ["my_case_1.npz"]
    assert not (tmp_path / "etc").exists()


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("../x", "x.npz"),
        ("/abs/path/run", "run.npz"),
        ("..", "run.npz"),
        (".hidden", "hidden.npz"),
        ("a b/c:d", "c_d.npz"),
        ("", "run.npz"),
        ("C:\\dir\\name", "name.npz"),
    ],
)
def test_plain_file_name(name, expected):
    assert plain_file_name(name, ".npz") == expected


def test_check_output_accepts_a_new_file_in_missing_folders(tmp_path):
    target = tmp_path / "a" / "b" / "run.npz"
    assert check_output(target) == target
    assert not (tmp_path / "a").exists()  # created only when written
