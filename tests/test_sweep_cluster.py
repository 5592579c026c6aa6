"""A sweep's local Dask cluster that cannot start (gjmctl/sweep/cluster.py): one error line.

Real worker processes are started and fail: a worker whose interpreter exits with status 1
before it runs (``multiprocessing``'s spawn executable pointed at a script that does so for
a worker and runs Python for anything else), and a temporary folder that is a regular file
(Dask's ``temporary-directory``, from the environment). Each sweep has one point of a
short planar3 scenario and one worker.
"""

from __future__ import annotations

import io
import logging
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from conftest import short_planar_scenario

import gjmctl
from gjmctl.exceptions import SweepError
from gjmctl.sweep.cluster import local_cluster

SHORT = short_planar_scenario(0.5)
#: gjmctl's command line with multiprocessing's interpreter for new processes set to argv[1].
WITH_INTERPRETER = (
    "import multiprocessing, sys; multiprocessing.set_executable(sys.argv.pop(1)); "
    "from gjmctl.cli import main; sys.exit(main(sys.argv[1:]))"
)


def sweep_argv(tmp_path: Path) -> list[str]:
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT)
    return ["sweep", str(scenario), "--set", "controller.kL=5e4", "--workers", "1", "-q", "-o"]


def gjmctl_process(
    command: list[str], env: dict[str, str] | None = None
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *command],
        capture_output=True,
        text=True,
        check=False,
        env=None if env is None else {**os.environ, **env},
        timeout=120,
    )


def one_error(done: subprocess.CompletedProcess) -> str:
    assert done.returncode == 2, done.stderr
    assert done.stdout == "" and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("gjmctl: error: "), done.stderr
    return done.stderr


def test_a_worker_whose_interpreter_cannot_start_is_one_error_line(tmp_path: Path) -> None:
    interpreter = tmp_path / "python"
    interpreter.write_text(
        textwrap.dedent(
            f"""\
            #!/bin/sh
            case " $* " in *" --multiprocessing-fork"*) exit 1;; esac
            exec {sys.executable} "$@"
            """
        )
    )
    interpreter.chmod(0o755)
    folder = tmp_path / "sweep"
    done = gjmctl_process(
        ["-c", WITH_INTERPRETER, str(interpreter), *sweep_argv(tmp_path), str(folder)]
    )
    error = one_error(done)
    assert error.startswith(
        "gjmctl: error: cannot start a local Dask cluster of 1 process worker: a worker process "
        "exited before it reported to the scheduler"
    )
    assert f"its interpreter: {interpreter}" in error
    table = gjmctl.load_sweep(folder)  # nothing ran: the same command runs it
    assert table.points == 1 and len(table) == 0


def test_an_unusable_temporary_folder_is_one_error_line(tmp_path: Path) -> None:
    not_a_folder = tmp_path / "scratch"
    not_a_folder.write_bytes(b"a regular file, kept")
    done = gjmctl_process(
        ["-m", "gjmctl", *sweep_argv(tmp_path), str(tmp_path / "sweep")],
        env={"DASK_TEMPORARY_DIRECTORY": str(not_a_folder)},
    )
    error = one_error(done)
    assert error.startswith("gjmctl: error: cannot start a local Dask cluster of 1 process worker")
    assert f"Not a directory: {not_a_folder}/" in error
    assert f"in its temporary folder {not_a_folder}: point Dask's temporary-directory" in error
    assert not_a_folder.read_bytes() == b"a regular file, kept"


def test_a_tmpdir_that_is_a_file_falls_back_to_the_systems_folder(tmp_path: Path) -> None:
    # TMPDIR is read by Python's tempfile, which skips a folder it cannot write in: the
    # sweep runs in the next one (/tmp). Only Dask's own setting is taken as given.
    not_a_folder = tmp_path / "scratch"
    not_a_folder.write_bytes(b"")
    done = gjmctl_process(
        ["-m", "gjmctl", *sweep_argv(tmp_path), str(tmp_path / "sweep")],
        env={"TMPDIR": str(not_a_folder)},
    )
    assert done.returncode == 0, done.stderr
    assert "1 points: 1 done, 0 failed" in done.stdout


class _FailingCluster:
    """Stands for Dask's LocalCluster: logs an error as a nanny does, then fails or starts."""

    fails: BaseException | None = None

    def __init__(self, **options: object) -> None:
        logging.getLogger("distributed.nanny").error("a line Dask logs while it starts")
        if self.fails is not None:
            raise self.fails

    def __enter__(self) -> _FailingCluster:
        return self

    def __exit__(self, *exc: object) -> None:
        pass


def test_another_start_failure_is_named_and_its_log_lines_held(monkeypatch) -> None:
    import dask.distributed

    shown = io.StringIO()  # Dask's own handler of its loggers, as it configures it (stderr)
    dask_logger = logging.getLogger("distributed")
    monkeypatch.setattr(dask_logger, "handlers", [logging.StreamHandler(shown)])
    monkeypatch.setattr(dask_logger, "propagate", False)
    monkeypatch.setattr(dask.distributed, "LocalCluster", _FailingCluster)
    monkeypatch.setattr(_FailingCluster, "fails", TimeoutError("no worker in 60 s"))
    with pytest.raises(SweepError) as caught, local_cluster(3):
        pass
    assert str(caught.value) == (
        "cannot start a local Dask cluster of 3 process workers: TimeoutError: no worker in 60 s"
    )
    assert shown.getvalue() == ""  # held: the message says why it did not start
    monkeypatch.setattr(_FailingCluster, "fails", None)
    with local_cluster(3) as cluster:
        assert isinstance(cluster, _FailingCluster)
    assert shown.getvalue() == "a line Dask logs while it starts\n"  # it started: shown
