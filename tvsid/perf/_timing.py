"""The benchmarks' one timing rule: the best of several runs (machines here are noisy)."""

import time


def best_time(fn, repeat=5):
    """(result of the last run, the shortest wall time in s of ``repeat`` runs)."""
    out, best = None, float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best
