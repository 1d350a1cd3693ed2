"""The gap diagnosis: its time against the number of modes and of candidate effects.

The measurement: the paper's cantilever with a 0.1 kg tip mass, exact transfer-matrix
modes at 11 sensors with 0.5% / 3% noise.  The baseline, measured beside it in the same
run, is one response of the nominal model (what one candidate evaluation costs), so the
ratio reads as "the diagnosis costs this many model evaluations".  No target was set.

    python benchmarks/gap_bench.py [--json]
"""


import numpy as np

from gap import diagnose
from gap.effects import response_of
from models.beam import Beam
from models.modal import corrupt
from models.space import PAPER_BEAM
from models.transfer import transfer_modal_data

from ._timing import best_time, cli

CANDIDATES = {1: ["added_mass"], 3: ["added_mass", "stiffness_scale", "local_stiffness_loss"],
              7: None}  # None: the whole library (six effects, a support at either end)


def problem(n_modes, seed=0):
    nominal = Beam(**PAPER_BEAM)
    x = np.linspace(0, nominal.length, 11)
    truth = nominal.with_mass(nominal.length, 0.1)
    md = corrupt(transfer_modal_data(truth, n_modes, x), 0.5, shape_percent=3, seed=seed)
    return nominal, md, x


def run(modes=(4, 6, 8), candidates=(1, 3, 7), repeat=1):
    rows = []
    for n in modes:
        nominal, md, x = problem(n)
        _, t_one = best_time(lambda: response_of(nominal, n + 2, x, n_elements=30), 5)  # noqa: B023
        for k in candidates if n == 6 else (7,):
            d, t = best_time(lambda: diagnose(nominal, md, noise_freq=0.005, noise_shape=0.03,  # noqa: B023
                                              effects=CANDIDATES[k]), repeat)  # noqa: B023
            rows.append({"modes": n, "candidates": k, "diagnosis_s": t,
                         "one_evaluation_s": t_one, "ratio": t / t_one, "effect": d.effect})
    return {"target": None, "rows": rows}


def format_result(result):
    out = [f"{'modes':>5} {'candidates':>10} {'diagnosis s':>12} {'one model s':>12} "
           f"{'ratio':>7}  effect"]
    for r in result["rows"]:
        out.append(f"{r['modes']:>5} {r['candidates']:>10} {r['diagnosis_s']:>12.3f} "
                   f"{r['one_evaluation_s']:>12.5f} {r['ratio']:>7.0f}  {r['effect']}")
    return "\n".join(out)


def main():
    cli(run, format_result)


if __name__ == "__main__":
    main()
