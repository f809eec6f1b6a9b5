"""Run independent tasks on dask.distributed: a LocalCluster by default, or an existing cluster.

Every room that fans out work (populations, sweeps, campaigns) goes through :func:`dask_client`,
so the same ``--workers`` / ``--scheduler`` options mean the same thing everywhere.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

from dask.distributed import Client, LocalCluster

#: Seconds to wait for ``--scheduler`` to answer before giving up (``EJECTA_SCHEDULER_TIMEOUT_S``).
SCHEDULER_TIMEOUT_S = 20.0


class SchedulerUnreachableError(ConnectionError, ValueError):
    """No dask scheduler answered at the given address (a user error: a wrong ``--scheduler``)."""


def connect(scheduler: str, timeout_s: float | None = None) -> Client:
    """A client of the scheduler at ``scheduler``, or a clear error within ``timeout_s``.

    Raises
    ------
    SchedulerUnreachableError
        Naming the address and the timeout, when nothing answers in time.
    """
    if timeout_s is None:
        timeout_s = float(os.environ.get("EJECTA_SCHEDULER_TIMEOUT_S", SCHEDULER_TIMEOUT_S))
    try:
        return Client(scheduler, timeout=timeout_s)
    except (OSError, TimeoutError) as err:
        raise SchedulerUnreachableError(
            f"--scheduler {scheduler}: no dask scheduler answered within {timeout_s:g} s "
            f"(start one with `dask scheduler`, or check the address): {type(err).__name__}"
        ) from None


@contextmanager
def dask_client(workers: int = 1, scheduler: str | None = None) -> Iterator[Client]:
    """Yield a dask client.

    Parameters
    ----------
    workers : int
        Number of local worker processes (one thread each) when no scheduler is given.
    scheduler : str, optional
        Address of an existing scheduler (``tcp://host:8786``); ``workers`` is then ignored.
        An address where nothing answers fails within :data:`SCHEDULER_TIMEOUT_S`.
    """
    if scheduler:
        client = connect(scheduler)
        try:
            yield client
        finally:
            client.close()
        return
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=40,
    )
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()
