"""The gap diagnosis: its time, singles and pairs, against the earlier fitting path.

The measurements: the paper's cantilever (a) with a 0.1 kg tip mass, (b) with a root spring
and a 0.06 kg tip mass (no single effect explains it, so the pairs are fitted), exact
transfer-matrix modes at 11 sensors with 0.5% / 3% noise, stated.  Each is diagnosed with
the whole library by the default engine ("lsq": FE responses, bounded least squares with
eigen-sensitivity Jacobians, from a scan) and, beside it in the same process, by the
earlier path ("scan": closed forms where they exist, Brent and Nelder-Mead scans and
finite-difference Jacobians), so the ratio is the speed-up on this machine, whatever its
load.  Each time is the best of two runs, each with the models' caches emptied first.
The issue's targets: 0.5 s for the singles of a 6-mode case, 3 s with the pairs.

    python -m tvsid.perf.gap [--json]
"""


import numpy as np

from gap import diagnose
from models.beam import Beam, _elements, _interpolation, _nodes
from models.modal import corrupt
from models.space import PAPER_BEAM
from models.transfer import transfer_modal_data

from ._timing import best_time, cli

TARGETS = {"singles": 0.5, "pairs": 3.0}  # s, one 6-mode case (the gap issue)


def problem(n_modes, seed=0, pair=False):
    nominal = Beam(**PAPER_BEAM)
    x = np.linspace(0, nominal.length, 11)
    truth = nominal.with_mass(nominal.length, 0.06 if pair else 0.1)
    if pair:  # a root spring of 20 EI/L: clamped made pinned on a rotational spring
        truth = truth.with_ends("pinned", "free").with_spring(
            0.0, rotational=20 * nominal.EI / nominal.length)
    md = corrupt(transfer_modal_data(truth, n_modes, x), 0.5, shape_percent=3, seed=seed)
    return nominal, md, x


def _cold(fn):
    """``fn`` with the models' caches emptied first: each timed run is a first diagnosis of
    its case (a repeat would find the element matrices of every candidate cached)."""
    def run():
        for cached in (_elements, _nodes, _interpolation):
            cached.cache_clear()
        return fn()
    return run


def run(modes=(4, 6, 8), repeat=2):
    rows = []
    for kind in ("singles", "pairs"):
        for n in modes if kind == "singles" else (6,):
            nominal, md, _ = problem(n, pair=kind == "pairs")
            row = {"case": kind, "modes": n}
            for engine in ("lsq", "scan"):
                d, t = best_time(_cold(lambda: diagnose(  # noqa: B023
                    nominal, md, noise_freq=0.005, noise_shape=0.03, engine=engine,  # noqa: B023
                    pairs=kind == "pairs")), repeat)  # noqa: B023
                row[f"{engine}_s"], row[f"{engine}_effect"] = t, d.effect
            row["speedup"] = row["scan_s"] / row["lsq_s"]
            row["target_s"] = TARGETS[kind] if n == 6 else None
            rows.append(row)
    six = [r for r in rows if r["modes"] == 6]
    return {"targets": TARGETS, "rows": rows,
            "met": all(r["lsq_s"] <= r["target_s"] for r in six)}


def format_result(result):
    out = [f"{'case':<8} {'modes':>5} {'lsq s':>7} {'scan s':>7} {'speed-up':>8}  "
           f"{'target':>6}  effect (lsq / scan)"]
    for r in result["rows"]:
        target = "" if r["target_s"] is None else f"{r['target_s']:g} s"
        out.append(f"{r['case']:<8} {r['modes']:>5} {r['lsq_s']:>7.2f} {r['scan_s']:>7.2f} "
                   f"{r['speedup']:>8.1f}  {target:>6}  {r['lsq_effect']} / {r['scan_effect']}")
    return "\n".join(out)


def main():
    cli(run, format_result)


if __name__ == "__main__":
    main()
