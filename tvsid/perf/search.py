"""Best-first against exhaustive search on regular lazy model spaces, side by side.

Spaces of n = 10 and L = 2..6 (N = 10^2..10^6 models) are generated lazily (nothing is
built but what the search visits); J is a cheap closed form that is well ordered (the
first distinguishing parameters matter most).  For each space: evaluations C and wall
time of best-first and of exhaustive search in this run.  Exhaustive search is run up to
``--exhaustive-max`` models; beyond, its time is extrapolated linearly in N from the
largest space measured and marked as such.

Target (issue 4): the 10^6-model space identified in under 50 ms with
C = n + (L - 1)(n - 1).

    python benchmarks/search_bench.py [--json] [--exhaustive-max 100000]
"""

import sys

from search.net import regular_lazy_net
from search.strategies import best_first, exhaustive
from search.theory import evaluations_regular

from ._timing import best_time, cli


def objective(n, depth, target):
    base = 2.0 * n + 1

    def value(key):
        return sum(k * base ** -(i + 1) for i, k in enumerate(key))

    goal = value(target)
    return lambda key: 1e-12 + abs(value(key) - goal)


def run(n=10, depths=range(2, 7), exhaustive_max=100_000):
    rows, last = [], None
    for depth in depths:
        N = n**depth
        target = tuple((7 * i + 3) % n for i in range(depth))
        J = objective(n, depth, target)
        bf, t_bf = best_time(lambda d=depth, j=J: best_first(regular_lazy_net(n, d), j), 20)
        row = {"n": n, "L": depth, "N": N, "best_first_C": bf.evaluations,
               "eq22_C": evaluations_regular(n, depth), "best_first_ms": 1e3 * t_bf,
               "found_target": bf.key == target}
        if N <= exhaustive_max:
            ex, t_ex = best_time(lambda d=depth, j=J: exhaustive(regular_lazy_net(n, d), j), 1)
            row.update(exhaustive_C=ex.evaluations, exhaustive_ms=1e3 * t_ex,
                       exhaustive_extrapolated=False, exhaustive_found=ex.key == target)
            last = (N, t_ex)
        else:
            row.update(exhaustive_C=N, exhaustive_ms=1e3 * last[1] * N / last[0],
                       exhaustive_extrapolated=True, exhaustive_found=None)
        row["speedup"] = row["exhaustive_ms"] / row["best_first_ms"]
        rows.append(row)
    big = rows[-1]
    return {"target": "N = 10^6 identified in < 50 ms with C = n + (L-1)(n-1)",
            "met": big["best_first_ms"] < 50 and big["best_first_C"] == big["eq22_C"]
            and big["found_target"], "rows": rows}


def format_result(result):
    out = [f"{'N':>9} {'C best-first':>12} {'eq.22':>6} {'ms':>8} | {'C exhaustive':>12} "
           f"{'ms':>10} {'ratio':>8}"]
    for r in result["rows"]:
        mark = " (extrapolated)" if r["exhaustive_extrapolated"] else ""
        out.append(f"{r['N']:>9} {r['best_first_C']:>12} {r['eq22_C']:>6} "
                   f"{r['best_first_ms']:>8.3f} | {r['exhaustive_C']:>12} "
                   f"{r['exhaustive_ms']:>10.1f} {r['speedup']:>8.0f}{mark}")
    out.append(f"target: {result['target']}: {'met' if result['met'] else 'MISSED'}")
    return "\n".join(out)


def main():
    cap = 100_000
    if "--exhaustive-max" in sys.argv:
        cap = int(sys.argv[sys.argv.index("--exhaustive-max") + 1])
    cli(run, format_result, exhaustive_max=cap)


if __name__ == "__main__":
    main()
