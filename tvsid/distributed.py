"""Where the work runs: in this process, or on a Dask cluster (dask.distributed).

Everything that fans out — ``frames.send_all``, the search strategies (a node's children),
the gap diagnosis (its candidates), ``tvsid track`` (several structures), ``tvsid
gap-bench`` (its cases) — takes any :class:`concurrent.futures.Executor`.
:func:`executor` gives one for the command line's ``--scheduler ADDRESS`` (an existing
Dask scheduler) or ``--workers N`` (a local cluster of N single-threaded worker
processes, started and shut down here), or None for in-process work.

>>> with executor() as ex:
...     ex is None
True
"""

from __future__ import annotations

import logging
from contextlib import contextmanager

from .errors import UsageError

__all__ = ["executor"]

log = logging.getLogger(__name__)


@contextmanager
def executor(scheduler=None, workers=None):
    """A ``concurrent.futures`` executor on Dask, or None (serial, in-process)."""
    if scheduler is not None and workers is not None:
        raise UsageError("give --scheduler or --workers, not both")
    if scheduler is None and workers is None:
        yield None
        return
    if workers is not None and workers < 1:
        raise UsageError(f"--workers must be at least 1, got {workers}")
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise UsageError('Dask is not installed: pip install "tvsid[dask]" (dask.distributed)'
                         ) from None
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
        except OSError as exc:
            raise UsageError(f"cannot reach the Dask scheduler at {scheduler} ({exc})"
                             ) from None
        cluster = None
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    log.info("running on %s", client)
    try:
        yield client.get_executor()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
