"""The gap diagnosis's earlier fitting path, kept here as the benchmark's baseline (it left
the library): closed-form responses where they exist, each effect trained by a scan and
Brent's method (one parameter) or a scan with Brent per point then Nelder-Mead (more),
and every fit's Jacobian by finite differences (no eigen-sensitivities).  It composes the
library's public steps (:mod:`gap.diagnose`), replacing only the fit step and the
responses, so the two differ in the fitting alone.

    from benchmarks.gap_scan import diagnose_scan
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from gap.diagnose import (
    Fits,
    Problem,
    Trained,
    _judged_fits,
    _train_pairs,
    candidates,
    judge,
    localize,
    needs_pairs,
    prepare,
    report,
    select,
)
from models.beam import assemble, fe_modal_data
from models.exact import exact_modal_data, has_closed_form
from search.stats import Candidate, from_unit

# what the optimizers are told of a response that cannot be computed: far worse than any
# real gap, but finite (Brent's parabolic step subtracts function values)
UNREACHABLE = 1e100


@dataclass(frozen=True)
class ScanProblem(Problem):
    """The library's Problem with closed-form responses where they exist and candidates
    without sensitivities (their Jacobians by differences)."""

    def response(self, beam, theory="euler"):
        if theory == "euler" and has_closed_form(beam):
            return exact_modal_data(beam, self.n_model, self.positions)
        return fe_modal_data(assemble(beam, self.n_elements, theory=theory), self.n_model,
                             self.positions)

    def candidate(self, name, make_beam, parameters, theory, parts=1):
        def evaluate(values):
            return self.response(make_beam(values), theory)

        return Candidate(name, tuple(parameters), evaluate, parts=parts)


def fit_effect(problem, effect, scan=13):
    """``effect`` on the nominal fitted to the training modes' gap by scans, Brent and
    Nelder-Mead (the earlier engine); a :class:`gap.diagnose.Trained`."""
    beam = problem.nominal
    box = effect.parameters_on(beam)
    cache = {}

    def J(u):
        key = tuple(np.round(np.atleast_1d(u), 10))
        if key not in cache:
            value = problem.gap_of(effect.apply(beam, list(from_unit(box, key))),
                                   effect.theory, problem.train)
            cache[key] = value if value < UNREACHABLE else UNREACHABLE
        return cache[key]

    k = len(box)
    if k == 0:
        u = []
    elif k == 1:
        grid = np.linspace(0, 1, scan)
        vals = [J([g]) for g in grid]
        i = int(np.argmin(vals))
        res = minimize_scalar(lambda u: J([u]), bounds=(grid[max(i - 1, 0)],
                                                        grid[min(i + 1, scan - 1)]),
                              method="bounded", options={"xatol": 1e-4})
        u = [res.x] if res.fun <= vals[i] else [grid[i]]
    else:
        points = []
        rest = [0.0] * (k - 2)  # further parameters start at their lower bounds
        for g in np.linspace(0.02, 0.98, scan):
            res = minimize_scalar(lambda u, g=g: J([g, u, *rest]), bounds=(0.0, 1.0),
                                  method="bounded", options={"xatol": 1e-3})
            points.append((res.fun, [g, res.x, *rest]))
        points.sort(key=lambda c: c[0])
        polished = []
        for _, u0 in points[:2]:  # the best two scan points (symmetry gives twins)
            res = minimize(J, u0, method="Nelder-Mead", bounds=[(0, 1)] * k,
                           options={"xatol": 1e-4, "fatol": 1e-6, "maxiter": 200})
            polished.append((res.fun, res.x))
        u = min(polished, key=lambda c: c[0])[1]
    values = tuple(float(v) for v in from_unit(box, u)) if k else ()
    out = effect.apply(beam, list(values))
    return Trained(effect.label, (effect,), values, out,
                   problem.gap_of(out, effect.theory, problem.train))


def fit_scan(problem, effects, localization):
    """The fit step of the earlier path: singles by :func:`fit_effect`, then judged on
    every mode by the library (finite-difference Jacobians); pairs as the library's."""
    singles = sorted((replace(t, heldout=problem.gap_of(t.beam, t.theory, problem.held))
                      for t in (fit_effect(problem, e) for e in effects)), key=Trained.rank)
    fits = _judged_fits(problem, singles, localization.seeds, with_nominal=True)
    if not needs_pairs(problem, judge(problem, fits).passing):
        return fits
    more = _judged_fits(problem, _train_pairs(problem, singles, effects,
                                              localization.seeds), ())
    return Fits({**fits.trained, **more.trained}, {**fits.at_train, **more.at_train},
                {**fits.full, **more.full})


def diagnose_scan(nominal, measured, **options):
    """:func:`gap.diagnose` by the earlier path (for stated noise: the library's
    reweighting of estimated levels is left out)."""
    base = prepare(nominal, measured, **options)
    problem = ScanProblem(**{f: getattr(base, f) for f in base.__dataclass_fields__})
    found = localize(problem)
    fits = fit_scan(problem, candidates(problem, found), found)
    return report(problem, found, fits, select(judge(problem, fits)))
