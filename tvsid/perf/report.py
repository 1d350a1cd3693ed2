"""``tvsid bench``: the project's performance report.

Runs the benchmarks of the earlier issues at sizes that finish in a few minutes and puts
every headline figure next to its baseline, measured in the same run (machines here are
noisy, so only ratios are compared), with the target the issue set.  Then how the cost
grows: search evaluations and time against N = 10^2..10^6, equation-error time against
DOF, diagnosis time against modes and candidates, and serial against a 2-worker Dask
cluster on an expensive FE space.
"""

from __future__ import annotations

import time

__all__ = ["format_report", "run_report"]

PARTS = ("frames", "models", "search", "paramid", "gap", "demo", "distributed")


def _row(area, figure, value, unit, baseline_name, baseline, target=None, met=None):
    return {"area": area, "figure": figure, "value": value, "unit": unit,
            "baseline": baseline_name, "baseline_value": baseline,
            "ratio": value / baseline if baseline else None, "target": target, "met": met}


def run_report(parts=PARTS, progress=None, workers=2):
    """Run the benchmarks; returns ``{"table": rows, "scaling": {part: its full result},
    "seconds": {part: s}}``."""
    from . import frames, gap, models, paramid, search

    unknown = set(parts) - set(PARTS)
    if unknown:
        raise ValueError(f"unknown benchmark parts {sorted(unknown)}; expected {list(PARTS)}")
    table, scaling, seconds = [], {}, {}

    def timed(name, fn):
        t0 = time.perf_counter()
        out = fn()
        seconds[name] = time.perf_counter() - t0
        if progress is not None:
            progress(name)
        return out

    if "frames" in parts:
        fr = timed("frames", lambda: frames.run(number=200_000))  # shorter runs: noise
        for r in fr["rows"]:
            table.append(_row("frames", f"warm inherited read, depth {r['depth']}",
                              r["warm_frame_ns"], "ns", "Python attribute read, same depth",
                              r["warm_python_ns"], "ratio <= 2", r["warm_ratio"] <= 2))
        deep = fr["rows"][-1]
        table.append(_row("frames", f"cold read after a root write, depth {deep['depth']}",
                          deep["cold_frame_ns"], "ns", "Python, after setattr on the root",
                          deep["cold_python_ns"]))
    if "models" in parts:
        mo = timed("models", models.run)
        table.append(_row("models", "Fig. 7 space, every response through demons",
                          1e3 * mo["space_lazy_all_s"], "ms", "the same responses by direct "
                          "calls", 1e3 * mo["space_eager_all_s"]))
        table.append(_row("models", "200-element beam: assemble + eigensolution",
                          1e3 * mo["fe_200_assemble_and_solve_s"], "ms",
                          "scipy.linalg.eigh alone", 1e3 * mo["eigh_200_alone_s"]))
        table.append(_row("models", "62-DOF eigen-solve, BLAS on one thread",
                          1e3 * mo["eigh_62_one_thread_s"], "ms", "BLAS on every core",
                          1e3 * mo["eigh_62_every_core_s"]))
    if "search" in parts:
        se = timed("search", lambda: search.run(exhaustive_max=100_000))
        big = se["rows"][-1]
        table.append(_row("search", f"best-first, N = {big['N']:.0e} (C = "
                          f"{big['best_first_C']}, eq. 22: {big['eq22_C']})",
                          big["best_first_ms"], "ms", "exhaustive, same space"
                          + (" (extrapolated from 10^5)" if big["exhaustive_extrapolated"]
                             else ""), big["exhaustive_ms"],
                          "< 50 ms with C = eq. 22", se["met"]))
        scaling["search"] = se
    if "paramid" in parts:
        pa = timed("paramid", lambda: paramid.run(sizes=(10, 25, 50, 100, 250, 500, 1000),
                                                  baseline_up_to=100))
        hundred = [r for r in pa["rows"] if r["dof"] == 100][0]
        table.append(_row("paramid", "equation error, 100 DOF", hundred["paramid_s"], "s",
                          "scipy.optimize.least_squares, same problem", hundred["scipy_s"],
                          "< 1 s", hundred["paramid_s"] < 1.0))
        thousand = [r for r in pa["rows"] if r["dof"] == 1000][0]
        table.append(_row("paramid", "equation error, 1000 DOF (banded)", thousand["paramid_s"],
                          "s", "the same at 100 DOF", hundred["paramid_s"], "< 1 s",
                          pa["met"]))
        scaling["paramid"] = pa
    if "gap" in parts:
        ga = timed("gap", gap.run)
        for r in [r for r in ga["rows"] if r["modes"] == 6]:
            table.append(_row("gap", f"diagnosis, 6 modes, whole library, {r['case']}",
                              r["diagnosis_s"], "s", "one cold FE solve of the nominal",
                              r["solve_s"], f"<= {r['target_s']:g} s",
                              r["diagnosis_s"] <= r["target_s"]))
        scaling["gap"] = ga
    if "demo" in parts:
        from . import demo

        de = timed("demo", demo.run)
        table.append(_row("demo", f"tvsid demo, {de['epochs']} epochs (no plots)", de["demo_s"],
                          "s", "the paper's J on the same epochs", de["paper_method_s"],
                          f"<= {de['target_s']:g} s", de["met"]))
    if "distributed" in parts:
        from . import distributed

        di = timed("distributed", lambda: distributed.run(workers=workers))
        for r in di["rows"]:
            what = (f"{r['models']} gap-bench cases" if r["C"] is None else
                    f"{r['strategy']}, {r['models']} FE models")
            table.append(_row("distributed", f"{what} on {workers} Dask workers (same "
                              f"result: {r['same_model_and_C']})", r["dask_s"], "s",
                              "serial, this process", r["serial_s"], None, None))
        table.append(_row("distributed", "per-task overhead of the cluster",
                          di["task_overhead_ms"] / 1e3, "s", "one FE model evaluation",
                          di["one_evaluation_s"], "reported", True))
        if di["pays_from_task_s"] is not None:
            table.append(_row("distributed", f"model cost from which --workers {workers} pays "
                              f"(Python-bound)", di["pays_from_task_s"], "s",
                              "per-task overhead", di["task_overhead_ms"] / 1e3, "reported",
                              True))
        scaling["distributed"] = di
    return {"table": table, "scaling": scaling, "seconds": seconds}


def _num(v):
    if v is None:
        return "-"
    return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.3e}"


def format_report(report):
    t = report["table"]
    w = max(len(r["figure"]) for r in t)
    b = max(len(r["baseline"]) for r in t)
    out = [f"{'area':<11} {'figure':<{w}} {'value':>9} {'':<3} {'baseline':<{b}} "
           f"{'value':>9} {'ratio':>7}  target"]
    for r in t:
        target = "" if r["target"] is None else (
            f"{r['target']}: {'met' if r['met'] else 'MISSED'}")
        out.append(f"{r['area']:<11} {r['figure']:<{w}} {_num(r['value']):>9} "
                   f"{r['unit']:<3} {r['baseline']:<{b}} {_num(r['baseline_value']):>9} "
                   f"{_num(r['ratio']):>7}  {target}")
    from . import distributed, gap, paramid, search

    titles = {"search": (search, "search: evaluations and time against N (n = 10)"),
              "paramid": (paramid, "paramid: time against DOF (modes = DOF / 2)"),
              "gap": (gap, "gap: diagnosis time against modes and candidate effects"),
              "distributed": (distributed, "distributed: serial against Dask workers")}
    for part, result in report["scaling"].items():
        module, title = titles[part]
        out += ["", title, module.format_result(result)]
    out += ["", "run time: " + ", ".join(f"{k} {v:.0f} s"
                                         for k, v in report["seconds"].items())]
    return "\n".join(out)
