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

import asyncio
import logging
import re
import signal
import threading
from contextlib import contextmanager

from .errors import UsageError

__all__ = ["check_address", "executor"]

log = logging.getLogger(__name__)


# how long a scheduler may take to answer: an address that accepts a connection and never
# speaks would otherwise hold the command forever
CONNECT_TIMEOUT_S = 10.0
_ADDRESS = re.compile(r"^(?:(tcp|tls|inproc|ucx|ws|wss)://)?(\[[^\]]+\]|[^\s/:\[\]]+):(\d{1,5})$")


def check_address(scheduler):
    """A Dask scheduler address ``[protocol://]host:port``, or a UsageError naming it."""
    m = _ADDRESS.match(scheduler or "")
    if not m or not 0 < int(m.group(3)) < 65536:
        raise UsageError(f"--scheduler {scheduler!r}: expected a Dask scheduler address, "
                         f"[tcp://]HOST:PORT (e.g. tcp://10.0.0.5:8786)")
    return scheduler


async def _identity(address):
    from distributed.comm import connect

    comm = await connect(address, timeout=CONNECT_TIMEOUT_S)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def _probe(scheduler):
    """Ask the server at ``scheduler`` who it is (Dask's ``identity``), within
    :data:`CONNECT_TIMEOUT_S`, before a Client is made of it: a server that accepts and
    never answers would hold a Client forever, and one that answers in another protocol
    (an HTTP server's reply reads as a frame length of exabytes) fails inside a Client
    that then takes 20 s to be collected.  A UsageError names what was found."""
    try:
        who = asyncio.run(asyncio.wait_for(_identity(scheduler), CONNECT_TIMEOUT_S))
    except TimeoutError:
        raise UsageError(f"--scheduler {scheduler}: no Dask scheduler answered within "
                         f"{CONNECT_TIMEOUT_S:g} s") from None
    except (KeyboardInterrupt, SystemExit):
        raise
    except OSError as exc:
        raise UsageError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    except BaseException:  # noqa: BLE001 - whatever the other protocol made of it
        raise UsageError(f"--scheduler {scheduler}: the server there does not speak Dask's "
                         f"protocol") from None
    if not (isinstance(who, dict) and who.get("type") == "Scheduler"):
        raise UsageError(f"--scheduler {scheduler}: the server there is not a Dask scheduler "
                         f"(it answered {str(who)[:60]})")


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
    if scheduler is not None:
        check_address(scheduler)
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise UsageError('Dask is not installed: pip install "tvsid[dask]" (dask.distributed)'
                         ) from None
    if scheduler is not None:
        _probe(scheduler)
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except OSError as exc:
            raise UsageError(f"--scheduler {scheduler}: cannot reach the Dask scheduler "
                             f"({exc})") from None
        cluster = None
    else:
        # no dashboard: Dask's HTTP server on a free loopback port, never 8787.  The
        # worker processes start with Ctrl-C ignored, a disposition a child keeps (a
        # blocked mask is not kept by multiprocessing's spawn): the terminal sends it to
        # the whole process group, and workers interrupted mid-task print tracebacks of
        # their own; this process stops them instead.  A Ctrl-C in the second the
        # cluster takes to start is therefore not seen
        main_thread = threading.current_thread() is threading.main_thread()
        interrupt = signal.getsignal(signal.SIGINT) if main_thread else None
        if main_thread:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address="127.0.0.1:0",
                                   scheduler_kwargs={"dashboard": False},
                                   # the workers' own errors too: a task's error
                                   # reaches this process through its future, and a
                                   # heartbeat to a scheduler shutting down (Ctrl-C on
                                   # a loaded machine) is no error of the command's
                                   silence_logs=logging.INFO if log.isEnabledFor(
                                       logging.INFO) else logging.CRITICAL)
        finally:
            if main_thread:
                signal.signal(signal.SIGINT, interrupt)
        try:
            client = Client(cluster, set_as_default=False)
        except BaseException:
            _quietly(cluster.close)
            raise
    log.info("running on %s", client)
    try:
        yield client.get_executor()
    finally:
        _quietly(client.close)
        if cluster is not None:
            _quietly(cluster.close)


def _quietly(close):
    """Shut a client or cluster down; a second Ctrl-C or a worker already gone while it
    closes is no reason for a traceback (the command's own outcome is reported)."""
    try:
        close()
    except BaseException as exc:  # noqa: BLE001 - shutting down, whatever happened
        log.debug("closing Dask: %s: %s", type(exc).__name__, exc)
