"""Run independent tasks on dask.distributed: a LocalCluster by default, or an existing cluster.

Every room that fans out work (populations, sweeps, campaigns) goes through :func:`dask_client`,
so the same ``--workers`` / ``--scheduler`` options mean the same thing everywhere.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from dask.distributed import Client, LocalCluster


@contextmanager
def dask_client(workers: int = 1, scheduler: str | None = None) -> Iterator[Client]:
    """Yield a dask client.

    Parameters
    ----------
    workers : int
        Number of local worker processes (one thread each) when no scheduler is given.
    scheduler : str, optional
        Address of an existing scheduler (``tcp://host:8786``); ``workers`` is then ignored.
    """
    if scheduler:
        client = Client(scheduler)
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
