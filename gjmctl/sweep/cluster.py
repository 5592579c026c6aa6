"""The Dask cluster a sweep runs on: a local one of process workers, or an existing scheduler.

A sweep's local cluster is Dask's ``LocalCluster`` of process workers with one
thread each (the Pinocchio bindings hold the GIL, so threads would not run
points side by side), its dashboard on a free local port, and Dask's monitors
slowed to a batch job's pace (:data:`CLUSTER_CONFIG`): the dashboard then has no
profile page and its resource plots sample every 2 s.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from gjmctl.exceptions import SweepError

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
        quiet: Log level below which the cluster's logs are silenced.

    Yields:
        The ``dask.distributed.LocalCluster`` (closed on exit).
    """
    import dask
    from dask.distributed import LocalCluster

    with dask.config.set(CLUSTER_CONFIG):  # read as the cluster starts; the nannies pass it on
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address="127.0.0.1:0",  # no fixed port, local only
            silence_logs=quiet,
        )
    with cluster:
        yield cluster


@contextmanager
def client(workers: int, scheduler: str | None) -> Iterator[Any]:
    """A Dask client: of the scheduler at ``scheduler``, else of a new local cluster.

    Raises:
        SweepError: The scheduler cannot be reached.
    """
    from dask.distributed import Client

    if scheduler is not None:
        try:
            connected = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"cannot connect to the Dask scheduler at {scheduler}: {exc}") from exc
        with connected:
            yield connected
        return
    with local_cluster(workers) as cluster, Client(cluster) as connected:
        yield connected


def cpu_count() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1
