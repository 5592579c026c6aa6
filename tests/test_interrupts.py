"""Ctrl-C and leftovers, by really sending the signals (subprocesses, ``os.kill``).

README's promise: Ctrl-C from the first period on keeps a record — the finished one if the run
was complete — and says where; temporary files are removed on every exit path gjmctl controls,
one left by a killed write is taken over by the next write to the same place, and no empty
file is ever left. The moments are chosen by hooks in small driver scripts written to tmp_path:
``np.savez`` made slow or stopped half-way (the record's write), a user's law that signals its
own process or never returns. Full disks are small tmpfs mounted under tmp_path (root only;
skipped with the reason elsewhere).
"""

from __future__ import annotations

import errno
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from records import save_synthetic

from gjmctl.cli import main
from gjmctl.file_io import write_atomically
from gjmctl.record import load_run
from gjmctl.sim import load_scenario, run_scenario
from gjmctl.sim.interrupts import STUCK

#: ``python driver.py ARGS`` is ``gjmctl ARGS`` with the record's write hooked (GJMCTL_TEST_HOOK).
CLI_DRIVER = """
import os, sys, time
import numpy as np

hook, real = os.environ.get("GJMCTL_TEST_HOOK", ""), np.savez

def hooked(stream, *args, **kwargs):
    if hook == "slow":  # the write takes a while: a Ctrl-C comes in the middle of it
        print("gjmctl-test: writing", file=sys.stderr, flush=True)
        time.sleep(1.5)
    real(stream, *args, **kwargs)
    if hook == "hang":  # the data is written, the file not yet in place: killed here
        stream.flush()
        print("gjmctl-test: written", file=sys.stderr, flush=True)
        time.sleep(600)

np.savez = hooked
from gjmctl.cli import main
sys.exit(main(sys.argv[1:]))
"""

#: ``python law.py MODE OUTPUT``: sixdof_basic with a user's law that misbehaves at a period.
LAW_DRIVER = """
import json, os, signal, sys, time
import numpy as np
import gjmctl

mode, output = sys.argv[1], sys.argv[2]

class Law(gjmctl.Controller):
    calls = 0

    def command(self, state, target):
        self.calls += 1
        if mode == "signal" and self.calls == 1:  # Ctrl-C inside the first period
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.1)  # Python's own handler raises in here
        if mode == "stuck" and self.calls == 3:  # the third period never ends
            print("gjmctl-test: stuck", file=sys.stderr, flush=True)
            while True:
                time.sleep(0.02)
        return gjmctl.ControlOutput(np.zeros(state.theta.shape))

law = Law()
try:
    gjmctl.run_scenario("sixdof_basic", output, controller=law, simulation__duration=1.0)
    print(json.dumps({"ended": "complete"}))
except KeyboardInterrupt as interrupt:
    record = interrupt.record
    print(json.dumps({"steps": record.steps, "path": str(record.path), "calls": law.calls,
                      "status": record.meta["status"]}))
"""


def _driver(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _start(script: Path, *arguments: str, hook: str = "") -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, str(script), *arguments],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "GJMCTL_TEST_HOOK": hook},
    )


#: What the progress bar shows once periods have run (``| 123/40000``).
UNDER_WAY = rb"\| [1-9][0-9]*/"


def _wait_for(process: subprocess.Popen, marker: bytes, timeout: float = 90.0) -> bytes:
    """stderr up to ``marker``, a regular expression (fails after ``timeout`` s without it)."""
    seen, deadline = b"", time.monotonic() + timeout
    os.set_blocking(process.stderr.fileno(), False)
    while not re.search(marker, seen) and time.monotonic() < deadline and process.poll() is None:
        seen += process.stderr.read(4096) or b""
        time.sleep(0.02)
    os.set_blocking(process.stderr.fileno(), True)
    assert re.search(marker, seen), (marker, seen, process.poll())
    return seen


def _lines(err: bytes) -> list[str]:
    return [line for line in err.decode().replace("\r", "\n").splitlines() if line.strip()]


def _leftovers(*folders: Path) -> list[str]:
    return sorted(p.name for folder in folders for p in folder.rglob("*") if p.suffix == ".tmp")


def _long_scenario(tmp_path: Path, duration: float) -> Path:
    text = Path(load_scenario("sixdof_basic").path).read_text()
    path = tmp_path / "long.toml"
    path.write_text(text.replace("duration = 40.0", f"duration = {duration}"))
    return path


def test_ctrl_c_inside_the_first_period_keeps_a_record_of_that_period(tmp_path):
    """Python raises a Ctrl-C inside the law; the run stops after the period, its row kept."""
    law = _driver(tmp_path, "law.py", LAW_DRIVER)
    output = tmp_path / "run.npz"
    finished = subprocess.run(
        [sys.executable, str(law), "signal", str(output)], capture_output=True, timeout=120
    )
    assert finished.returncode == 0, finished.stderr.decode()
    ended = json.loads(finished.stdout)
    assert ended["calls"] == 1 and ended["steps"] == 1 and ended["path"] == str(output)
    assert ended["status"] == "interrupted at t = 0.000 s"
    record = load_run(output)
    assert record.steps == 1 and not record.complete and record["time"].tolist() == [0.0]


def test_a_stuck_period_waits_for_a_first_ctrl_c_and_stops_at_a_second(tmp_path):
    law = _driver(tmp_path, "law.py", LAW_DRIVER)
    output = tmp_path / "run.npz"
    process = _start(law, "stuck", str(output))
    _wait_for(process, b"gjmctl-test: stuck")
    process.send_signal(signal.SIGINT)
    time.sleep(STUCK + 0.3)
    assert process.poll() is None  # the first Ctrl-C waits for the period to end
    process.send_signal(signal.SIGINT)  # later than STUCK: the period is given up
    out, err = process.communicate(timeout=60)
    assert process.returncode == 0, err.decode()
    ended = json.loads(out)
    assert ended["steps"] == 2 and ended["calls"] == 3  # periods 0 and 1 recorded
    assert load_run(output).steps == 2


def test_ctrl_c_while_the_finished_record_is_written_keeps_it_and_says_where(tmp_path):
    cli = _driver(tmp_path, "cli.py", CLI_DRIVER)
    output = save_synthetic(tmp_path / "run.npz", steps=3)  # an older record, to be replaced
    process = _start(cli, "run", "planar_case1", "-q", "-o", str(output), hook="slow")
    _wait_for(process, b"gjmctl-test: writing")
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err.decode()
    assert "Traceback" not in err.decode()
    assert _lines(err)[-2:] == [
        f"gjmctl: interrupted once the run was complete; the record is kept in {output}",
        f"gjmctl: note: replaced {output}",
    ]
    record = load_run(output)
    setup_steps = round(15.0 / 0.01) + 1  # planar_case1: 15 s at T = 10 ms
    assert record.complete and record.steps == setup_steps
    assert _leftovers(tmp_path) == []


def test_a_second_ctrl_c_while_the_partial_record_is_written_keeps_it(tmp_path):
    cli = _driver(tmp_path, "cli.py", CLI_DRIVER)
    output = tmp_path / "long.npz"
    process = _start(
        cli, "run", str(_long_scenario(tmp_path, 400.0)), "-o", str(output), hook="slow"
    )
    _wait_for(process, UNDER_WAY)
    process.send_signal(signal.SIGINT)  # the run stops; its partial record is being written
    _wait_for(process, b"gjmctl-test: writing")
    process.send_signal(signal.SIGINT)  # a second Ctrl-C in the middle of that write
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err.decode()
    last = _lines(err)[-1]
    assert last.startswith("gjmctl: interrupted at t = ") and last.endswith(
        f"; partial record kept in {output}"
    )
    record = load_run(output)
    assert not record.complete and record.steps > 1 and record.meta["status"] in last
    assert _leftovers(tmp_path) == []


def test_a_killed_write_leaves_its_temporary_file_and_the_next_write_takes_it_over(tmp_path):
    cli = _driver(tmp_path, "cli.py", CLI_DRIVER)
    output = save_synthetic(tmp_path / "run.npz", steps=3)
    old = output.read_bytes()
    process = _start(cli, "run", "planar_case1", "-q", "-o", str(output), hook="hang")
    _wait_for(process, b"gjmctl-test: written")
    process.kill()  # SIGKILL: nothing can clean up
    process.wait(timeout=30)
    stale = tmp_path / f".{output.name}.gjmctl.tmp"
    assert stale.stat().st_size > 100_000  # the whole record, never put in place
    assert output.read_bytes() == old  # the old record is untouched
    assert main(["run", "planar_case1", "-q", "-o", str(output)]) == 0
    assert _leftovers(tmp_path) == [] and load_run(output).complete


def test_a_write_under_way_keeps_its_temporary_file(tmp_path):
    """Another writer holds the usual temporary file's lock: it is not taken from it."""
    import fcntl

    target = tmp_path / "table.csv"
    busy = tmp_path / f".{target.name}.gjmctl.tmp"
    with open(busy, "wb") as other:
        fcntl.flock(other, fcntl.LOCK_EX)
        other.write(b"another write under way")
        other.flush()
        write_atomically(target, lambda stream: stream.write(b"mine"))
        assert busy.read_bytes() == b"another write under way"
        assert _leftovers(tmp_path) == [busy.name]  # only the other writer's
    assert target.read_bytes() == b"mine"


def test_a_failing_write_removes_its_temporary_file(tmp_path):
    def half_then_fail(stream) -> None:
        stream.write(b"x" * 10_000)
        raise RuntimeError("the figure could not be drawn")

    with pytest.raises(RuntimeError, match="could not be drawn"):
        write_atomically(tmp_path / "figure.png", half_then_fail)
    assert sorted(os.listdir(tmp_path)) == []


# --- full disks -----------------------------------------------------------------------------------


@pytest.fixture
def full_folder(tmp_path: Path) -> Iterator:
    """``full_folder(name)``: a folder on a 512 KiB tmpfs filled to the last byte."""
    mounted: list[Path] = []

    def make(name: str) -> Path:
        folder = tmp_path / name
        folder.mkdir()
        try:
            done = subprocess.run(
                ["mount", "-t", "tmpfs", "-o", "size=512k", "tmpfs", str(folder)],
                capture_output=True,
                timeout=30,
            )
        except (OSError, subprocess.TimeoutExpired) as exc:
            pytest.skip(f"cannot mount a small tmpfs here: {exc}")
        if done.returncode != 0:
            pytest.skip(f"cannot mount a small tmpfs here: {done.stderr.decode().strip()}")
        mounted.append(folder)
        with open(folder / "filler", "wb") as filler:
            try:
                while True:
                    filler.write(b"\0" * 65536)
                    filler.flush()
            except OSError as exc:
                assert exc.errno == errno.ENOSPC
        assert os.statvfs(folder).f_bavail == 0
        return folder

    yield make
    for folder in mounted:
        subprocess.run(["umount", str(folder)], capture_output=True, timeout=30)


def test_with_the_output_and_temporary_folders_full_no_file_is_left(
    full_folder, monkeypatch, capsys
):
    out, temporary = full_folder("out"), full_folder("tmp")
    monkeypatch.setattr(tempfile, "tempdir", str(temporary))
    assert main(["run", "planar_case1", "-q", "-o", str(out / "run.npz")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.count("No space left on device") == 2, err
    assert f"saving it in the temporary folder {temporary} failed" in err
    assert sorted(os.listdir(out)) == ["filler"] and sorted(os.listdir(temporary)) == ["filler"]


def test_design_keeps_its_outputs_in_the_temporary_folder_when_its_folder_is_full(
    full_folder, tmp_path, monkeypatch, capsys
):
    out = full_folder("out")
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temporary))
    arguments = ["design", "sixdof_basic", "--set", "simulation.duration=2", "-q"]
    figure = out / "design.png"
    status = main([*arguments, "-o", str(out / "d.toml"), "--figure", str(figure)])
    captured = capsys.readouterr()
    assert status == 1, captured.err
    err = captured.err.strip()
    assert err.startswith("gjmctl: error: cannot write ") and "\n" not in err
    kept = sorted(temporary.iterdir(), key=lambda p: p.suffix)
    assert [p.suffix for p in kept] == [".png", ".toml"]
    assert all(p.name.startswith("gjmctl-") and f"saved in {p} instead" in err for p in kept)
    assert "scenario (gains ×" in captured.out and str(kept[1]) in captured.out
    assert run_scenario(kept[1]).complete  # the kept scenario reads and runs
    assert sorted(os.listdir(out)) == ["filler"]
