"""Equation-error identification against scipy.optimize.least_squares, side by side.

For n = 10, 50, 100, 200 DOF (cantilever beams of n/2 elements): K of the a priori model
is off by +-20% per element; the "measured" modes are the true model's lowest n/2.  Both
solvers minimise the same residual (the entries of K in the FE sparsity pattern, M
known, regularisation 1e-6): paramid's EquationError (sparse design, LSQR) and
scipy.optimize.least_squares ("trf", the same sparse Jacobian).  Printed: wall time of
each, their ratio, and EF (eq. 62) of each K.

Targets: 100 DOF in under 1 s (issue 5); 1000 DOF in under 1 s (issue 16), with the
scaling to 1000 (scipy's baseline side by side up to 200 DOF, where it is still quick).

    python benchmarks/paramid_bench.py [--json]
"""


import numpy as np
import scipy.linalg
import scipy.sparse as sp
from scipy.optimize import least_squares

from models.beam import Beam, assemble
from models.space import PAPER_BEAM
from paramid import EquationError, ef
from paramid.equation_error import _design, _pattern

from ._timing import best_time, cli


def problem(n_dof, seed=0):
    rng = np.random.default_rng(seed)
    beam = Beam(**PAPER_BEAM)
    true = assemble(beam, n_dof // 2)
    factors = rng.uniform(0.8, 1.2, n_dof // 2)
    K0 = sum(f * true.element_matrix(e) for e, f in enumerate(factors))
    w2, phi = scipy.linalg.eigh(true.K, true.M, subset_by_index=[0, n_dof // 2 - 1])
    return true, K0, 1j * np.sqrt(w2), phi


def scipy_baseline(true, K0, lam, phi, regularization=1e-6):
    rows, cols = _pattern(K0, True)
    scale = np.abs(K0[rows, cols])
    D = (_design(rows, cols, phi, np.ones(lam.size), K0.shape[0]) @ sp.diags(scale)).tocsr()
    b = -(true.M @ phi * (lam.real**2 - lam.imag**2)[None, :]).reshape(-1)
    x0 = K0[rows, cols] / scale
    mu = regularization * sp.linalg.norm(D)

    def residual(x):
        return np.concatenate([D @ x - b, mu * (x - x0)])

    jac = sp.vstack([D, mu * sp.eye(x0.size)]).tocsr()
    # the problem is linear: one "lsq_linear-like" trust-region solve at default tolerances
    res = least_squares(residual, x0, jac=lambda x: jac, method="trf", tr_solver="lsmr")
    K = np.zeros_like(K0)
    K[rows, cols] = res.x * scale
    K[cols, rows] = res.x * scale
    return K


def run(sizes=(10, 50, 100, 200, 500, 1000), baseline_up_to=200):
    rows = []
    for n in sizes:
        true, K0, lam, phi = problem(n)
        est, t_ours = best_time(lambda: EquationError(regularization=1e-6).fit(
            lam, phi, true.M, K0), 3 if n >= 500 else 1)  # noqa: B023 - called at once
        row = {"dof": n, "modes": lam.size, "paramid_s": t_ours, "scipy_s": None,
               "ratio": None, "EF_paramid": ef(true.K, est.K_), "EF_scipy": None,
               "EF_apriori": ef(true.K, K0)}
        if n <= baseline_up_to:
            K_scipy, t_scipy = best_time(lambda: scipy_baseline(true, K0, lam, phi),  # noqa: B023
                                         1)
            row |= {"scipy_s": t_scipy, "ratio": t_ours / t_scipy,
                    "EF_scipy": ef(true.K, K_scipy)}
        rows.append(row)
    largest = max(rows, key=lambda r: r["dof"])
    return {"target": f"{largest['dof']} DOF in under 1 s", "rows": rows,
            "met": largest["paramid_s"] < 1.0}


def format_result(result):
    out = [f"{'DOF':>4} {'modes':>5} {'paramid s':>10} {'scipy s':>9} {'ratio':>6} "
           f"{'EF paramid':>11} {'EF scipy':>10} {'EF a priori':>11}"]
    def opt(x, fmt):
        return f"{'-':>{int(fmt.split('.')[0])}}" if x is None else format(x, fmt)

    for r in result["rows"]:
        out.append(f"{r['dof']:>4} {r['modes']:>5} {r['paramid_s']:>10.4f} "
                   f"{opt(r['scipy_s'], '9.3f')} {opt(r['ratio'], '6.3f')} "
                   f"{r['EF_paramid']:>11.3g} {opt(r['EF_scipy'], '10.3g')} "
                   f"{r['EF_apriori']:>11.3g}")
    out.append(f"target: {result['target']}: {'met' if result['met'] else 'MISSED'}")
    return "\n".join(out)


def main():
    cli(run, format_result)


if __name__ == "__main__":
    main()
