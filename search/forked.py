"""A map over the machine's cores by fork, for the independent fits a diagnosis fans out.

A gap diagnosis fits a dozen candidates, each independent of the others and each a few
tens of milliseconds: too short for a pool of fresh processes (each would start by
importing numpy and scipy, 0.68 s measured here), long enough for a fork (a copy of this
process in about 5 ms, sharing its memory until written). :func:`forked_map` hands each
forked child a share of the items, does one share itself, and reads the children's
results back through pipes (pickled): the same results, in the same order, as ``[fn(x)
for x in items]``. An exception in a child is raised here.

It forks only where that is safe and pays, else it maps in this process:

- on Linux (macOS's system libraries are not safe to use in a forked child);
- with more than one core available to this process and at least two items;
- with no other Python thread running: a thread that holds a lock at the fork would hold
  it forever in the child (the test runner's, Dask's, a progress bar's monitor);
- not inside a forked child (no forks of forks), nor inside a worker process of
  ``multiprocessing`` or ``concurrent.futures`` (their pool has the cores already);
- unless the environment sets ``TVSID_PROCESSES`` (the most processes to use; 1: none).

While a map runs, BLAS runs on one thread in each process (threadpoolctl): each process
is a core's worth of work, and a BLAS pool of its own per process would oversubscribe the
cores (a diagnosis forked beside two BLAS threads per process took twice its serial time).
"""

from __future__ import annotations

import os
import pickle
import sys
import threading
import traceback
import warnings

__all__ = ["forked_map", "processes_available"]

_IN_CHILD = False
_CONTROLLER = []  # threadpoolctl's view of the BLAS libraries loaded, made when first needed


def _one_blas_thread():
    """A context in which the loaded BLAS libraries run one thread each."""
    if not _CONTROLLER:
        from threadpoolctl import ThreadpoolController

        _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0].limit(limits=1, user_api="blas")


def _other_threads():
    """Whether a Python thread other than this one runs."""
    return threading.active_count() > 1


def _pool_worker():
    """Whether this process is a worker of a multiprocessing pool (a process executor's)."""
    import multiprocessing

    return multiprocessing.parent_process() is not None


def processes_available(n_items):
    """How many processes :func:`forked_map` would use for ``n_items`` items (1: this one
    alone)."""
    if _IN_CHILD or n_items < 2 or not sys.platform.startswith("linux") or _other_threads() \
            or _pool_worker():
        return 1
    cores = len(os.sched_getaffinity(0))
    limit = os.environ.get("TVSID_PROCESSES", "").strip()
    if limit:
        try:
            cores = min(cores, int(limit))
        except ValueError:
            raise ValueError(f"TVSID_PROCESSES={limit!r}: expected a whole number of "
                             f"processes (1: no forks)") from None
    return max(1, min(cores, n_items))


def _shares(costs, n):
    """Item indices in ``n`` shares of about equal total cost (the costliest first, each
    to the lightest share so far)."""
    shares, totals = [[] for _ in range(n)], [0.0] * n
    for i in sorted(range(len(costs)), key=lambda i: -costs[i]):
        j = totals.index(min(totals))
        shares[j].append(i)
        totals[j] += costs[i]
    return [sorted(s) for s in shares]


def _child(fn, items, share, write_fd):
    """In a forked child: ``fn`` over ``share``'s items, pickled to ``write_fd``; never
    returns (``os._exit``: no parent's cleanup runs twice)."""
    global _IN_CHILD
    _IN_CHILD = True
    status = 0
    try:
        try:
            payload = ("ok", [fn(items[i]) for i in share])
        except BaseException as exc:  # noqa: BLE001 - carried to the parent, raised there
            payload = ("error", exc, traceback.format_exc())
        try:
            data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:  # noqa: BLE001 - an unpicklable result or exception
            data = pickle.dumps(("error", None, traceback.format_exc()))
        with os.fdopen(write_fd, "wb") as out:
            out.write(data)
    except BaseException:  # noqa: BLE001 - the parent reports the missing result
        status = 1
    finally:
        os._exit(status)


def _read(read_fd, pid):
    """A child's payload, read to its end, and the child reaped."""
    try:
        with os.fdopen(read_fd, "rb") as f:
            data = f.read()
    finally:
        _, status = os.waitpid(pid, 0)
    if not data:
        raise RuntimeError(f"a forked worker (pid {pid}) ended without a result (wait "
                           f"status {status})")
    return pickle.loads(data)


def forked_map(fn, items, *, costs=None):
    """``[fn(x) for x in items]``, computed in shares over forked processes where that is
    safe (see the module text); ``costs`` (one number per item, e.g. its model calls)
    balances the shares.  ``fn`` may be any callable (a closure too): the children are
    copies of this process; what it returns must pickle."""
    items = list(items)
    n = processes_available(len(items))
    if n == 1:
        return [fn(x) for x in items]
    shares = _shares([1.0] * len(items) if costs is None else [float(c) for c in costs], n)
    with _one_blas_thread():
        return _map(fn, items, shares)


def _map(fn, items, shares):
    """:func:`forked_map`'s work: ``shares[0]`` here, each other share in a child."""
    children = []
    try:
        for share in shares[1:]:
            r, w = os.pipe()
            with warnings.catch_warnings():
                # Python 3.12 warns of a fork beside other OS threads; the only ones here
                # are the BLAS library's own pool (no Python thread runs: checked above),
                # which OpenBLAS stops before a fork by its pthread_atfork handler
                warnings.simplefilter("ignore", DeprecationWarning)
                pid = os.fork()
            if pid == 0:
                os.close(r)
                _child(fn, items, share, w)
            os.close(w)
            children.append((share, r, pid))
        out = [None] * len(items)
        for i, value in zip(shares[0], [fn(items[i]) for i in shares[0]], strict=True):
            out[i] = value
        while children:
            share, r, pid = children.pop(0)
            payload = _read(r, pid)
            if payload[0] == "error":
                exc, text = payload[1], payload[2]
                if isinstance(exc, BaseException):
                    exc.add_note(f"raised in a forked worker:\n{text}")
                    raise exc
                raise RuntimeError(f"a forked worker failed:\n{text}")
            for i, value in zip(share, payload[1], strict=True):
                out[i] = value
        return out
    finally:
        for _, r, pid in children:  # an error here: stop and reap the children left
            try:
                os.kill(pid, 9)
                os.waitpid(pid, 0)
            except OSError:
                pass
            try:
                os.close(r)
            except OSError:
                pass
