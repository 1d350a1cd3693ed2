"""Serial against a 2-worker Dask LocalCluster on an expensive FE model space.

The space: a regular lazy net of n x n models (position x mass of a point mass on the
paper's cantilever); each model's response is a 400-element Timoshenko FE eigensolution
(about 0.1 s), so the work per evaluation dwarfs the cost of shipping it.  Exhaustive and
best-first search run serially and through the cluster's executor, side by side; both
must find the same model with the same C.  The overhead is the round trip of an empty
task on the cluster, and the cluster's start-up time is reported apart; tasks of a known
cost, serial against the cluster, give the model cost from which the workers pay.

numpy's LAPACK already runs one eigensolution on every core, while Dask's workers are
single-threaded (its nanny sets OMP/OPENBLAS threads to 1), so on a 2-core machine the FE
space gains little; the Python-bound work of the gap diagnosis (whole gap-bench cases, the
serial baseline run beside it) is where the workers pay.

    python benchmarks/distributed_bench.py [--json]
"""

import time

import numpy as np
import scipy.linalg

from models.beam import Beam, assemble
from models.space import PAPER_BEAM
from search.net import regular_lazy_net
from search.strategies import best_first, exhaustive

from ._timing import best_time, cli


class FESpaceObjective:
    """J (relative frequency error, 5 modes) of the model with key (position i, mass j)."""

    def __init__(self, n, measured_hz, n_elements=400):
        self.n, self.measured, self.n_elements = n, np.asarray(measured_hz), n_elements

    def beam(self, key):
        b = Beam(**PAPER_BEAM)
        i, j = key
        if j == 0:
            return b  # the prototype: no mass
        return b.with_mass(b.length * (i + 1) / self.n, 0.05 * j)

    def __call__(self, key):
        fe = assemble(self.beam(key), self.n_elements, theory="timoshenko")
        w2 = scipy.linalg.eigh(fe.K, fe.M, eigvals_only=True, subset_by_index=[0, 4])
        f = np.sqrt(w2) / (2 * np.pi)
        return float(np.sum(((f - self.measured) / self.measured) ** 2))


def _noop(x):
    return x


def _busy(seconds, index=0):
    """A Python-bound task of a given length (a model evaluation that holds the GIL);
    ``index`` makes each task distinct (Dask would compute equal ones once)."""
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        pass
    return seconds


def break_even(ex, durations=(2e-4, 1e-3, 3e-3, 1e-2, 3e-2), total=0.5):
    """Speed-up of tasks of each duration (s) through executor ``ex`` against serial,
    about ``total`` s of work each; and the duration where the speed-up crosses 1
    (interpolated in log duration), the model cost from which the cluster pays."""
    rows = []
    for d in durations:
        n = max(8, int(total / d))
        _, t_serial = best_time(lambda d=d, n=n: [_busy(d, i) for i in range(n)], 1)
        _, t_dask = best_time(lambda d=d, n=n: list(ex.map(_busy, [d] * n, range(n))), 1)
        rows.append({"task_s": d, "tasks": n, "serial_s": t_serial, "dask_s": t_dask,
                     "speedup": t_serial / t_dask})
    cross = None
    for a, b in zip(rows, rows[1:], strict=False):
        if a["speedup"] < 1 <= b["speedup"]:
            la, lb = np.log(a["task_s"]), np.log(b["task_s"])
            f = (1 - a["speedup"]) / (b["speedup"] - a["speedup"])
            cross = float(np.exp(la + f * (lb - la)))
            break
    if cross is None and rows and rows[0]["speedup"] >= 1:
        cross = rows[0]["task_s"]  # pays already at the shortest task measured
    return rows, cross


def run(n=6, workers=2, cases=4):
    from dask.distributed import Client, LocalCluster

    # "measured": the model (n - 2, 3) on a mesh twice as fine
    fe = assemble(FESpaceObjective(n, np.ones(5)).beam((n - 2, 3)), 800, theory="timoshenko")
    w2 = scipy.linalg.eigh(fe.K, fe.M, eigvals_only=True, subset_by_index=[0, 4])
    measured = np.sqrt(w2) / (2 * np.pi)
    J = FESpaceObjective(n, measured)
    _, t_one = best_time(lambda: J((0, 1)), 3)
    serial = {s: best_time(lambda f=f: f(regular_lazy_net(n, 2), J), 1)
              for s, f in (("exhaustive", exhaustive), ("best-first", best_first))}
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    client = Client(cluster)
    startup = time.perf_counter() - t0
    try:
        ex = client.get_executor()
        list(ex.map(_noop, range(workers)))  # warm the workers
        _, t_rt = best_time(lambda: list(ex.map(_noop, range(100))), 3)
        costs, pays_from = break_even(ex)
        rows = []
        # Python-bound work: whole gap-bench cases (closed forms, small FE, optimisers)
        from gap.bench import run_bench

        ref, t_s = best_time(lambda: run_bench(cases, seed=0), 1)
        res, t = best_time(lambda: run_bench(cases, seed=0, executor=ex, parallel="cases"), 1)
        rows.append({"strategy": "gap-bench cases", "models": cases, "C": None,
                     "same_model_and_C": res["records"] == ref["records"],
                     "serial_s": t_s, "dask_s": t, "speedup": t_s / t})
        for s, f in (("exhaustive", exhaustive), ("best-first", best_first)):
            res, t = best_time(lambda f=f: f(regular_lazy_net(n, 2), J, executor=ex), 1)
            ref, t_s = serial[s]
            rows.append({"strategy": s, "models": n * n, "C": res.evaluations,
                         "same_model_and_C": res.key == ref.key
                         and res.evaluations == ref.evaluations,
                         "serial_s": t_s, "dask_s": t, "speedup": t_s / t})
    finally:
        client.close()
        cluster.close()
    return {"workers": workers, "one_evaluation_s": t_one, "cluster_startup_s": startup,
            "task_overhead_ms": 1e3 * t_rt / 100, "rows": rows, "task_costs": costs,
            "pays_from_task_s": pays_from}


def format_result(r):
    out = [f"one FE evaluation {1e3 * r['one_evaluation_s']:.1f} ms; {r['workers']}-worker "
           f"LocalCluster start-up {r['cluster_startup_s']:.1f} s; empty task round trip "
           f"{r['task_overhead_ms']:.2f} ms",
           f"{'work':>15} {'models':>6} {'C':>4} {'serial s':>9} {'dask s':>7} "
           f"{'speed-up':>8}  same result"]
    for x in r["rows"]:
        out.append(f"{x['strategy']:>15} {x['models']:>6} {x['C'] or '-':>4} "
                   f"{x['serial_s']:>9.2f} {x['dask_s']:>7.2f} {x['speedup']:>8.2f}  "
                   f"{x['same_model_and_C']}")
    out += ["", "Python-bound tasks of a given cost, serial against the cluster:",
            f"{'task ms':>8} {'tasks':>6} {'serial s':>9} {'dask s':>7} {'speed-up':>8}"]
    for x in r["task_costs"]:
        out.append(f"{1e3 * x['task_s']:>8.1f} {x['tasks']:>6} {x['serial_s']:>9.2f} "
                   f"{x['dask_s']:>7.2f} {x['speedup']:>8.2f}")
    pays = r["pays_from_task_s"]
    out.append(f"--workers {r['workers']} pays for Python-bound model evaluations from about "
               + ("(never, in the range measured)" if pays is None else
                  f"{1e3 * pays:.2g} ms each") + "; LAPACK-bound ones (large FE) already use "
               "every core in-process")
    return "\n".join(out)


def main():
    cli(run, format_result)


if __name__ == "__main__":
    main()
