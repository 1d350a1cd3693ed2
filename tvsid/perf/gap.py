"""The gap diagnosis: its time, singles and pairs, against one FE solve.

The measurements: the paper's cantilever (a) with a 0.1 kg tip mass, (b) with a root spring
and a 0.06 kg tip mass (no single effect explains it, so the pairs are fitted), exact
transfer-matrix modes at 11 sensors with 0.5% / 3% noise, stated.  Each is diagnosed with
the whole library, cold (a fresh model cache, the shared one emptied), and beside it in
the same process the baseline: one cold FE modal solve of the nominal (30 elements, the
modes the diagnosis asks for), so the ratio is the diagnosis's cost in solves, whatever
the machine's load.  From a source checkout the earlier fitting path
(``benchmarks/gap_scan.py``: scans, Brent and Nelder-Mead, finite differences) is timed
too.  Each time is the best of two runs.  The targets (issue "One core for a candidate"):
0.2 s for the singles of a 6-mode case, 1 s with the pairs.

    python -m tvsid.perf.gap [--json]
"""

import importlib.util
from pathlib import Path

import numpy as np

from gap import diagnose
from models.beam import Beam, assemble, fe_modal_data
from models.cache import SHARED, ModelCache
from models.modal import corrupt
from models.space import PAPER_BEAM
from models.transfer import transfer_modal_data

from ._timing import best_time, cli

TARGETS = {"singles": 0.2, "pairs": 1.0}  # s, one 6-mode case


def problem(n_modes, seed=0, pair=False):
    nominal = Beam(**PAPER_BEAM)
    x = np.linspace(0, nominal.length, 11)
    truth = nominal.with_mass(nominal.length, 0.06 if pair else 0.1)
    if pair:  # a root spring of 20 EI/L: clamped made pinned on a rotational spring
        truth = truth.with_ends("pinned", "free").with_spring(
            0.0, rotational=20 * nominal.EI / nominal.length)
    md = corrupt(transfer_modal_data(truth, n_modes, x), 0.5, shape_percent=3, seed=seed)
    return nominal, md, x


def _earlier_path():
    """``benchmarks/gap_scan.py``'s diagnose_scan, when this runs from a source checkout."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "gap_scan.py"
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location("gap_scan", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.diagnose_scan


def run(modes=(4, 6, 8), repeat=2):
    earlier = _earlier_path()
    rows = []
    for kind in ("singles", "pairs"):
        for n in modes if kind == "singles" else (6,):
            nominal, md, x = problem(n, pair=kind == "pairs")
            options = dict(noise_freq=0.005, noise_shape=0.03, pairs=kind == "pairs")

            def cold(fn=diagnose, options=options, nominal=nominal, md=md):
                SHARED.clear()
                return fn(nominal, md, cache=ModelCache(), **options)

            def solve(nominal=nominal, n=n, x=x):
                return fe_modal_data(assemble(nominal, 30, cache=ModelCache()), n + 2, x)

            d, t = best_time(cold, repeat)
            _, t_solve = best_time(solve, 20)
            row = {"case": kind, "modes": n, "diagnosis_s": t, "effect": d.effect,
                   "solve_s": t_solve, "solves": t / t_solve,
                   "target_s": TARGETS[kind] if n == 6 else None}
            if earlier is not None:
                d0, t0 = best_time(lambda: cold(earlier), 1)  # noqa: B023
                row.update(earlier_s=t0, earlier_effect=d0.effect, speedup=t0 / t)
            rows.append(row)
    six = [r for r in rows if r["modes"] == 6]
    return {"targets": TARGETS, "rows": rows,
            "met": all(r["diagnosis_s"] <= r["target_s"] for r in six)}


def format_result(result):
    out = [f"{'case':<8} {'modes':>5} {'time s':>7} {'solves':>7} {'earlier s':>9} "
           f"{'speed-up':>8}  {'target':>6}  effect"]
    for r in result["rows"]:
        target = "" if r["target_s"] is None else f"{r['target_s']:g} s"
        earlier = f"{r['earlier_s']:>9.2f} {r['speedup']:>8.1f}" if "earlier_s" in r else \
            f"{'-':>9} {'-':>8}"
        out.append(f"{r['case']:<8} {r['modes']:>5} {r['diagnosis_s']:>7.3f} "
                   f"{r['solves']:>7.0f} {earlier}  {target:>6}  {r['effect']}")
    return "\n".join(out)


def main():
    cli(run, format_result)


if __name__ == "__main__":
    main()
