"""The benchmarks' one timing rule (the best of several runs: machines here are noisy) and
their common main."""

import json
import sys
import time


def best_time(fn, repeat=5):
    """(result of the last run, the shortest wall time in s of ``repeat`` runs)."""
    out, best = None, float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def cli(run, format_result, **options):
    """A benchmark script's main: run it, print JSON (``--json``) or its table."""
    result = run(**options)
    print(json.dumps(result, indent=1) if "--json" in sys.argv else format_result(result))
