"""search.forked: a map over forked processes gives what a plain map gives, or says why not."""

import os
import sys
import threading

import numpy as np
import pytest

import search.forked as forked
from search.forked import _shares, forked_map, processes_available

linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks on Linux")


@pytest.fixture
def alone(monkeypatch):
    """As if no other Python thread ran (the test runner's own do) on two cores."""
    monkeypatch.setattr(forked, "_other_threads", lambda: False)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    monkeypatch.delenv("TVSID_PROCESSES", raising=False)


def _square_and_pid(x):
    return x * x, os.getpid()


@linux_only
def test_the_results_are_a_plain_maps_in_order_from_two_processes(alone):
    items = list(range(7))
    out = forked_map(_square_and_pid, items, costs=[9, 1, 1, 1, 1, 1, 1])
    assert [v for v, _ in out] == [x * x for x in items]
    pids = {p for _, p in out}
    assert len(pids) == 2 and os.getpid() in pids
    # the costliest item alone in one share, the rest in the other
    assert len({p for (_, p), x in zip(out, items, strict=True) if x != 0}) == 1


@linux_only
def test_a_closure_over_arrays_runs_in_the_children(alone):
    a = np.arange(12.0).reshape(3, 4)
    out = forked_map(lambda i: a[i] @ a[i], range(3))
    assert out == [float(a[i] @ a[i]) for i in range(3)]


def _fails_on_three(x):
    if x == 3:
        raise ValueError(f"bad item {x}")
    return x


@linux_only
def test_a_childs_exception_is_raised_here_with_its_type(alone):
    with pytest.raises(ValueError, match="bad item 3") as info:
        forked_map(_fails_on_three, [0, 1, 2, 3], costs=[3, 1, 1, 3])  # 3 in the child
    assert any("forked worker" in note for note in getattr(info.value, "__notes__", []))


@linux_only
def test_an_unpicklable_result_and_a_dead_child_are_errors_not_holes(alone):
    # the costliest share is this process's: item 1 goes to the child
    with pytest.raises(RuntimeError, match="forked worker"):
        forked_map(lambda x: (lambda: x), [0, 1], costs=[2, 1])  # a lambda does not pickle
    with pytest.raises(RuntimeError, match="without a result"):
        forked_map(lambda x: os._exit(3) if x == 1 else x, [0, 1], costs=[2, 1])


def test_beside_another_thread_or_when_told_it_maps_here(monkeypatch, alone):
    monkeypatch.setattr(forked, "_other_threads", lambda: True)
    assert processes_available(4) == 1
    assert {p for _, p in forked_map(_square_and_pid, range(4))} == {os.getpid()}
    monkeypatch.setattr(forked, "_other_threads", lambda: threading.active_count() > 99)
    monkeypatch.setenv("TVSID_PROCESSES", "1")
    assert processes_available(4) == 1
    monkeypatch.setenv("TVSID_PROCESSES", "two")
    with pytest.raises(ValueError, match="TVSID_PROCESSES='two'"):
        processes_available(4)
    monkeypatch.delenv("TVSID_PROCESSES")
    assert processes_available(1) == 1  # one item: nothing to share
    assert processes_available(4) == (2 if sys.platform.startswith("linux") else 1)


def test_shares_balance_their_costs():
    assert _shares([5, 1, 1, 1, 1, 1], 2) == [[0], [1, 2, 3, 4, 5]]
    costs = [4, 1, 3, 2, 2]  # the costliest first, each to the lighter share: 6 and 6
    shares = _shares(costs, 2)
    assert sorted(i for s in shares for i in s) == [0, 1, 2, 3, 4]
    assert sorted(sum(costs[i] for i in s) for s in shares) == [6, 6]


def _available(n):
    return processes_available(n)


@linux_only
def test_inside_a_process_pools_worker_it_maps_there(alone):
    import concurrent.futures
    import multiprocessing

    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context(
            "fork")) as pool:
        assert pool.submit(_available, 4).result() == 1
    assert processes_available(4) == 2
