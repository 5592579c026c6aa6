"""The Dask cluster a sweep runs on: a local one of process workers, or an existing scheduler.

A sweep's local cluster is Dask's ``LocalCluster`` of process workers with one
thread each (the Pinocchio bindings hold the GIL, so threads would not run
points side by side), its dashboard on a free local port, and Dask's monitors
slowed to a batch job's pace (:data:`CLUSTER_CONFIG`): the dashboard then has no
profile page and its resource plots sample every 2 s.

A local cluster that cannot start — its temporary folder (Dask's
``temporary-directory``, else the system's) unusable, a worker process whose
interpreter exits before it reports — is one :class:`~gjmctl.SweepError` naming the
cause; the log lines Dask writes while it starts go into that message, not to stderr.

When the sweep is done its workers stop their heartbeats before the cluster closes: a
heartbeat in flight while the scheduler drops that worker's connection is logged as an error
with a traceback (dask/distributed#7105), on a run that went well.
"""

from __future__ import annotations

import logging
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from typing import Any

from gjmctl.exceptions import SweepError, one_line

#: Most process workers of a local cluster. Each is an interpreter with Pinocchio and Dask
#: loaded, ≈ 125 MB resident after a point (measured on planar3), so 256 ask ≈ 32 GB; and
#: a point runs on one thread, so workers beyond the CPUs only share them. A larger
#: cluster is a scheduler's (``scheduler=``).
MAX_WORKERS = 256

#: Dask settings of a sweep's local cluster. All are monitors, not scheduling: results and
#: retries do not depend on them. An idle 2-worker cluster takes ≈ 4.7 % of a core in this
#: process (scheduler, nannies) and ≈ 3.3 % in each worker with Dask's defaults, ≈ 1 % and
#: ≈ 0.4 % with these: time taken from the points when both cores run one
#: (docs/performance.md, "Where a sweep's time goes").
CLUSTER_CONFIG: dict[str, Any] = {
    # The event-loop watchdog, which only warns when a loop was blocked for over 3 s, wakes
    # every loop (scheduler, nannies, client, each worker) 50 times a second; once suffices.
    "distributed.admin.tick.interval": "1s",
    # The workers' statistical profiler, which samples the running point's stack every
    # 10 ms for the dashboard's profile page, taking the GIL from the point each time.
    "distributed.worker.profile.enabled": False,
    # The memory checks of the nannies and workers (spill, pause, terminate above the
    # memory limit), every 100 ms: a point's memory does not grow that fast.
    "distributed.worker.memory.monitor-interval": "1s",
    # The CPU, memory and network samples for the dashboard's plots, every 500 ms.
    "distributed.admin.system-monitor.interval": "2s",
}


@contextmanager
def local_cluster(workers: int, quiet: int = logging.ERROR) -> Iterator[Any]:
    """A local Dask cluster of ``workers`` process workers, one thread each, for a sweep.

    Args:
        workers: Process workers.
        quiet: Log level below which the cluster's logs are silenced (once it runs).

    Yields:
        The ``dask.distributed.LocalCluster`` (closed on exit).

    Raises:
        SweepError: The cluster did not start (module doc); names the cause.
    """
    import dask
    from dask.distributed import LocalCluster

    with dask.config.set(CLUSTER_CONFIG), _held_logs() as held:  # the nannies pass it on
        try:
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address="127.0.0.1:0",  # no fixed port, local only
                silence_logs=quiet,
            )
        except Exception as exc:  # Dask raises RuntimeError, OSError, TimeoutError, ...
            raise SweepError(
                f"cannot start a local Dask cluster of {workers} process "
                f"worker{'s' if workers != 1 else ''}: "
                f"{_start_failure(exc)}"
            ) from exc
    for record in held:  # it started: what it logged meanwhile is shown as it would have been
        logging.getLogger(record.name).handle(record)
    with cluster:
        yield cluster


@contextmanager
def _held_logs() -> Iterator[list[logging.LogRecord]]:
    """The records of Dask's loggers, held (not printed) while the block runs."""
    held: list[logging.LogRecord] = []

    def hold(record: logging.LogRecord) -> bool:
        held.append(record)
        return False

    handlers = logging.getLogger("distributed").handlers
    for handler in handlers:
        handler.addFilter(hold)
    try:
        yield held
    finally:
        for handler in handlers:
            handler.removeFilter(hold)


def _start_failure(error: BaseException) -> str:
    """Why a local cluster did not start, in words: the deepest cause and what to check."""
    causes = [error]
    while (cause := causes[-1].__cause__ or causes[-1].__context__) and cause not in causes:
        causes.append(cause)
    oserror = next((c for c in causes if isinstance(c, OSError) and c.filename), None)
    if oserror is not None:
        import dask

        words = f"{oserror.strerror or oserror}: {oserror.filename}"
        folder = dask.config.get("temporary-directory", None) or tempfile.gettempdir()
        if os.fspath(oserror.filename).startswith(os.fspath(folder)):
            words += (
                f" (in its temporary folder {folder}: point Dask's temporary-directory, or "
                "TMPDIR, at a folder it can write)"
            )
        return words
    if any("failed to start worker process" in str(cause) for cause in causes):
        from multiprocessing.spawn import get_executable

        executable = os.fsdecode(get_executable())
        return (
            f"a worker process exited before it reported to the scheduler (its interpreter: "
            f"{executable}; check that {executable} -c 'import gjmctl' runs)"
        )
    return one_line(f"{type(causes[-1]).__name__}: {causes[-1]}")


@contextmanager
def client(workers: int, scheduler: str | None) -> Iterator[Any]:
    """A Dask client: of the scheduler at ``scheduler``, else of a new local cluster.

    Raises:
        SweepError: The scheduler cannot be reached.
    """
    from dask.distributed import Client

    if scheduler is not None:
        with connect(Client, scheduler) as connected:
            yield connected
        return
    with local_cluster(workers) as cluster, Client(cluster) as connected:
        try:
            yield connected
        finally:
            stop_heartbeats(connected)


#: Tries of a client to start its event-loop thread (:func:`connect`).
LOOP_TRIES = 3


def connect(client_type: Any, scheduler: str) -> Any:
    """A client of the scheduler at ``scheduler``, whose event loop gets :data:`LOOP_TRIES` tries.

    A Dask client runs its event loop in a thread of its own and waits a fixed 10 s for
    that thread to run; on a machine busy enough to keep it waiting longer, Dask fails an
    internal ``assert`` (``distributed.utils.LoopRunner``) and no connection was tried.
    That is tried again; a scheduler that cannot be reached is not.

    Raises:
        SweepError: The scheduler cannot be reached, or the loop thread never ran.
    """
    for _ in range(LOOP_TRIES):
        try:
            return client_type(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"cannot connect to the Dask scheduler at {scheduler}: {exc}") from exc
        except AssertionError:  # the loop thread did not run within Dask's 10 s
            continue
    raise SweepError(
        f"cannot connect to the Dask scheduler at {scheduler}: the Dask client's event-loop "
        f"thread did not start within 10 s, {LOOP_TRIES} times (is the machine overloaded?)"
    )


def stop_heartbeats(connected: Any) -> None:
    """Stop the heartbeats of ``connected``'s workers to their scheduler (module doc)."""
    with suppress(Exception):  # a worker that is gone has no heartbeat to stop
        connected.run(_stop_heartbeat)


def _stop_heartbeat(dask_worker: Any) -> None:
    """Stop this worker's heartbeats (run in each worker process)."""
    dask_worker.periodic_callbacks["heartbeat"].stop()


def cpu_count() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1
