"""Exit statuses and signals of the command line, run as a user runs it (subprocesses).

README's promise: 2 for a user mistake or an output refused before the run, 1 for a divergence
or a failed final write, 130 for Ctrl-C (one line, the partial record's path; ``play`` too),
141 and no message for a closed output pipe; a playback server ends with the gjmctl that
started it, even when that one is killed with SIGKILL. (More on Ctrl-C: test_interrupts.py.)
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from records import save_synthetic

from gjmctl.cli import main
from gjmctl.record import load_run
from gjmctl.sim import load_scenario


def gjmctl(*arguments: str, **options) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "gjmctl", *arguments],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        **options,
    )


def _read_until(stream, marker: bytes, timeout: float) -> bytes:
    """Bytes of ``stream`` up to and including ``marker`` (or all there is by ``timeout``)."""
    seen = b""
    deadline = time.monotonic() + timeout
    os.set_blocking(stream.fileno(), False)
    while marker not in seen and time.monotonic() < deadline:
        chunk = stream.read(4096)
        if chunk:
            seen += chunk
        else:
            time.sleep(0.02)
    os.set_blocking(stream.fileno(), True)
    return seen


def test_ctrl_c_prints_one_line_exits_130_and_keeps_a_valid_partial_record(tmp_path):
    text = Path(load_scenario("sixdof_basic").path).read_text()
    long_run = tmp_path / "long.toml"  # 400 s simulated: far longer than the test waits
    long_run.write_text(text.replace("duration = 40.0", "duration = 400.0"))
    output = tmp_path / "long.npz"
    process = gjmctl("run", str(long_run), "-o", str(output))
    started = _read_until(process.stderr, b"step", timeout=60)  # the progress bar is up
    assert b"step" in started, started
    time.sleep(0.3)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130
    lines = [line for line in err.decode().replace("\r", "\n").splitlines() if line.strip()]
    assert "Traceback" not in err.decode()
    assert lines[-1].startswith("gjmctl: interrupted at t = ")
    assert lines[-1].endswith(f"; partial record kept in {output}")
    record = load_run(output)
    assert not record.complete and record.meta["status"].startswith("interrupted at t = ")
    assert 1 < record.steps < 40001
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_ctrl_c_on_a_sweep_keeps_the_finished_points_and_exits_130(tmp_path):
    from gjmctl.sweep import load_sweep

    folder = tmp_path / "sweep"
    values = "controller.kL=random:300:low=1e4:high=1e5"
    process = gjmctl("sweep", "planar_case1", "--set", values, "--workers", "1", "-o", str(folder))
    started = _read_until(process.stderr, b"failed=0", timeout=120)  # a point is done
    assert b"failed=0" in started, started
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130
    text = (started + err).decode()
    lines = [line for line in text.replace("\r", "\n").splitlines() if line.strip()]
    assert "Traceback" not in text
    assert lines[-1] == (
        f"gjmctl: interrupted; the finished points are kept in {folder}: "
        "run the same command again to resume"
    )
    table = load_sweep(folder)
    assert 1 <= len(table) < 300 and all(row["status"] == "done" for row in table)


def test_a_closed_output_pipe_ends_quietly_with_141():
    process = gjmctl("scenarios")
    process.stdout.close()  # as `gjmctl scenarios | head -0`: nobody reads
    _, err = process.communicate(timeout=60)
    assert process.returncode == 141
    assert err == b""


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["play", "x.npz", "--port", "70000"], "argument --port: '70000' is not a TCP port"),
        (["play", "x.npz", "--port", "http"], "argument --port: 'http' is not a TCP port"),
        (["run"], "the following arguments are required: scenario"),
        (["sweep", "planar_case1", "--set", "a=1", "-o", "d", "--workers", "0"], "--workers"),
        (["nonsense"], "invalid choice: 'nonsense'"),
    ],
)
def test_argument_mistakes_are_one_line_with_status_2(argv, expected, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("gjmctl: error: ") and expected in err


@pytest.mark.parametrize(
    ("host", "expected"),
    [
        ("8.8.8.8", "cannot listen on host '8.8.8.8'"),
        ("999.1.1.1", "host '999.1.1.1' is not an address or a known name"),
        ("", "is not a host name or address"),
    ],
)
def test_a_bad_host_is_told_at_once(tmp_path, host, expected, capsys):
    record = save_synthetic(tmp_path / "run.npz", steps=3)
    started = time.monotonic()
    assert main(["play", str(record), "--host", host]) == 2
    assert time.monotonic() - started < 5.0  # the old behaviour: 30 s, then "port in use"
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expected in err and "valid hosts: 127.0.0.1" in err


def test_a_port_in_use_is_told_at_once(tmp_path, capsys):
    record = save_synthetic(tmp_path / "run.npz", steps=3)
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["play", str(record), "--port", str(port)]) == 2
    assert f"port {port} on 127.0.0.1 is in use" in capsys.readouterr().err


def _lines(err: bytes) -> list[str]:
    return [line for line in err.decode().replace("\r", "\n").splitlines() if line.strip()]


def _children(pid: int) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry))
    return found


def _gone(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return True
    return state in ("Z", "X")  # a zombie has ended; nobody may reap it in a container


def test_the_playback_server_ends_when_gjmctl_is_killed_with_sigkill(tmp_path):
    record = save_synthetic(tmp_path / "run.npz", steps=3)
    process = gjmctl("play", str(record))
    try:
        url = _read_until(process.stdout, b"\n", timeout=90)
        assert url.startswith(b"http://127.0.0.1:"), (url, process.stderr.read())
        servers = _children(process.pid)
        assert len(servers) == 1
        process.kill()  # SIGKILL: gjmctl cannot stop its server itself
        process.wait(timeout=10)
        deadline = time.monotonic() + 10
        while not _gone(servers[0]) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert _gone(servers[0]), "the playback server outlived its gjmctl"
    finally:
        if process.poll() is None:
            process.kill()


def test_ctrl_c_stops_play_with_130_one_line_and_its_server_gone(tmp_path):
    record = save_synthetic(tmp_path / "run.npz", steps=3)
    process = gjmctl("play", str(record))
    try:
        url = _read_until(process.stdout, b"\n", timeout=90)
        assert url.startswith(b"http://127.0.0.1:"), (url, process.stderr.read())
        _read_until(process.stderr, b"Ctrl-C stops the playback server", timeout=30)
        servers = _children(process.pid)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130
    assert _lines(err) == ["gjmctl: interrupted; the playback server is stopped"]
    assert servers and all(_gone(server) for server in servers)
