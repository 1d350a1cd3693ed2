"""Model-space and FE costs, each against a baseline measured side by side in this run.

1. The Fig. 7 space: building it and reading every model's response through the frames'
   if-needed demons (lazy), against computing the same responses by direct calls with no
   frames (eager).  Also: building alone (nothing is computed until asked) and a second,
   memoized read.
2. A 200-element beam: FE assembly plus eigensolution (``assemble`` + ``modal_analysis``)
   against ``scipy.linalg.eigh`` alone on the same matrices: the overhead ratio.
3. The eigen-solve the fits call most (a 30-element beam, 62 DOFs, every mode) with BLAS on
   one thread, as ``tvsid`` runs it (:func:`tvsid.cli.main`), against BLAS on every core.

    python benchmarks/models_bench.py [--json]
"""

import os

import numpy as np
import scipy.linalg

from models.beam import Beam, assemble, fe_modal_data
from models.exact import exact_modal_data, has_closed_form
from models.modal import modal_analysis
from models.space import PAPER_BEAM, SENSOR_FRACTIONS, beam_space

from ._timing import best_time, cli

MODELS = ["cantilever", "cantilever_tip_mass", "supported", "supported_added_mass",
          "clamped_supported", "clamped_spring_supported"]


def best(fn, repeat=5):
    return best_time(fn, repeat)[1]


def lazy():
    kb = beam_space()
    return [kb[m].get("response") for m in MODELS]


def eager():
    base = Beam(**PAPER_BEAM)
    L = base.length
    x = np.asarray(SENSOR_FRACTIONS) * L
    beams = [base, base.with_mass(L, 0.1), base.with_ends("pinned", "pinned"),
             base.with_ends("pinned", "pinned").with_mass(0.619 * L, 0.1),
             base.with_ends("clamped", "pinned"), base.with_spring(L, translational=100.0)]
    return [exact_modal_data(b, 5, x) if has_closed_form(b) else
            fe_modal_data(assemble(b, 40), 5, x) for b in beams]


def run():
    kb = beam_space()
    for m in MODELS:
        kb[m].get("response")
    rows = {
        "space_build_s": best(beam_space),
        "space_lazy_all_s": best(lazy),
        "space_eager_all_s": best(eager),
        "memoized_read_s": best(lambda: [kb[m].get("response") for m in MODELS], 50),
    }
    rows["lazy_over_eager"] = rows["space_lazy_all_s"] / rows["space_eager_all_s"]
    beam = Beam(**PAPER_BEAM)
    fe = assemble(beam, 200)
    rows["fe_200_assemble_and_solve_s"] = best(
        lambda: modal_analysis(*(lambda f: (f.K, f.M))(assemble(beam, 200)), 5))
    rows["eigh_200_alone_s"] = best(lambda: scipy.linalg.eigh(fe.K, fe.M,
                                                             subset_by_index=[0, 6]))
    rows["fe_overhead_ratio"] = rows["fe_200_assemble_and_solve_s"] / rows["eigh_200_alone_s"]
    from threadpoolctl import threadpool_limits

    small = assemble(beam.with_mass(0.4 * beam.length, 0.05), 30)

    def solve():
        return scipy.linalg.eigh(small.K, small.M, driver="gvd")

    with threadpool_limits(1, user_api="blas"):
        rows["eigh_62_one_thread_s"] = best(solve, 200)
    with threadpool_limits(os.cpu_count() or 1, user_api="blas"):
        rows["eigh_62_every_core_s"] = best(solve, 200)
    rows["one_thread_speedup"] = rows["eigh_62_every_core_s"] / rows["eigh_62_one_thread_s"]
    return rows


def format_result(rows):
    return (f"Fig. 7 space: build {1e3 * rows['space_build_s']:.2f} ms (nothing computed); "
            f"build + every response lazily {1e3 * rows['space_lazy_all_s']:.1f} ms vs eagerly "
            f"{1e3 * rows['space_eager_all_s']:.1f} ms: ratio {rows['lazy_over_eager']:.2f}; "
            f"memoized re-read of all {1e6 * rows['memoized_read_s']:.1f} us\n"
            f"200-element beam: assemble + solve "
            f"{1e3 * rows['fe_200_assemble_and_solve_s']:.1f} ms vs eigh alone "
            f"{1e3 * rows['eigh_200_alone_s']:.1f} ms: overhead ratio "
            f"{rows['fe_overhead_ratio']:.2f}\n"
            f"62-DOF eigen-solve: BLAS on one thread {1e3 * rows['eigh_62_one_thread_s']:.3f} ms "
            f"vs on every core {1e3 * rows['eigh_62_every_core_s']:.3f} ms: "
            f"{rows['one_thread_speedup']:.2f} times faster")


def main():
    cli(run, format_result)


if __name__ == "__main__":
    main()
