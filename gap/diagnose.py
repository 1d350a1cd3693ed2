"""Which unmodelled effect causes the gap, and how far it shrinks once added.

Each candidate effect of the library is fitted on the training modes (the lower ones) and
scored on the held-out modes (by default the highest third): an effect that is real
predicts modes it was not fitted to.  The candidates are judged by the statistics of
identification (:mod:`search.stats`): each one's chi-square over every mode in the
measurement's noise (the file's, stated, or estimated from the best-fitting candidate),
its p-value, and BIC probabilities over all candidates.  ``none`` when the nominal model
passes at significance ``alpha``; otherwise the most probable candidate that passes; when
no single effect passes (or the noise is estimated: a noise read off the best single
would absorb a second effect), pairs are fitted with all their parameters free together
(started from the singles' fits and from the localization); ``unexplained`` when none
passes.  With the noise estimated, an effect must also predict its held-out modes (Chow's
predictive F test, free of the noise level) and its shapes must pass the lack-of-fit test
against their pure error (the measured shapes' residual from the nominal model's modes);
frequencies more precise than shapes get a level of their own, and the fits are then
redone in those weights.  With
fewer than three modes nothing is held out: the evidence alone decides, and the report
says so.  Candidates the data cannot tell apart (frequency-only data: a tip mass and a
root spring) are listed as ``equivalent``, with their probabilities.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import stats as _st

from models.beam import assemble, elements_for, fe_modal_data
from models.modal import aliased_modes, mismatch_message, scale_mismatch
from models.sensitivity import modal_sensitivities
from search.stats import ALPHA, EQUIVALENT_ODDS, MODEL_PRECISION, judge, lack_of_fit, noise_of
from search.stats import fit as stats_fit

from .effects import (
    EFFECTS,
    FitResult,
    effect_space,
    effects_of,
    fit_effect,
    from_unit,
    response_of,
)
from .localize import gap_terms, pure_shape_error, residual_forces, strain_energy_change

__all__ = ["NONE_LEVEL", "Diagnosis", "DiagnosisError", "Scored", "diagnose",
           "fit_candidates", "fit_pairs", "localize"]

log = logging.getLogger(__name__)


class DiagnosisError(ValueError):
    """A diagnosis that the data or the options given cannot support."""

NONE_LEVEL = 2.0  # a nominal gap below 2 noise units is "within measurement noise"


@dataclass
class Diagnosis:
    nominal: str
    modes_used: dict
    gap_before: dict
    where: dict
    effect: str
    location: float | None
    parameters: dict
    gap_after: dict
    shrink_heldout: float | None
    ranking: list
    equivalent: list = field(default_factory=list)
    per_mode_after: list = field(default_factory=list)
    fits: list = field(default_factory=list, repr=False)
    # the statistical judgement (search.stats)
    noise: dict = None
    probabilities: dict = field(default_factory=dict)
    uncertainty: dict = field(default_factory=dict)
    location_interval: list | None = None
    at_bound: bool = False
    p_value: float | None = None
    evidence_only: bool = False  # fewer than three modes: nothing held out
    verdict: object = field(default=None, repr=False)
    beam: object = None  # the nominal beam grown by the effect found (None: none found)
    profile: tuple = None  # (x, residual-force profile) along the beam
    strain_energy: tuple = None  # (element mid-points, modal strain energy change)
    length: float = None

    def to_dict(self):
        """The JSON object of ``tvsid gap --json`` (exactly its keys)."""
        return {"nominal": self.nominal, "modes_used": self.modes_used,
                "gap_before": self.gap_before, "where": self.where, "effect": self.effect,
                "location": self.location, "parameters": self.parameters,
                "gap_after": self.gap_after, "shrink_heldout": self.shrink_heldout,
                "ranking": self.ranking, "noise": self.noise,
                "probabilities": self.probabilities, "equivalent": self.equivalent,
                "uncertainty": self.uncertainty, "location_interval": self.location_interval,
                "at_bound": self.at_bound, "p_value": self.p_value,
                "evidence_only": self.evidence_only}


def _gap(measured, md, modes, nf, ns):
    if not list(modes):
        return None
    terms = gap_terms(measured, md, modes, nf, ns)
    return math.sqrt(np.mean([t[3] for t in terms])) if terms else math.inf


def _describe(beam):
    return f"{beam.left}-{beam.right} Euler-Bernoulli beam, L = {beam.length:g} m"


@dataclass(frozen=True)
class Scored:
    """A fitted candidate (an effect, or a pair: ``first`` fitted before ``fit``) with its
    held-out gap; the theory its response is computed with follows from its effects."""

    fit: FitResult
    heldout: float
    name: str  # the vocabulary's name ("a+b" for a pair)
    first: FitResult | None = None

    @property
    def theory(self):
        effects = [self.fit.effect] + ([self.first.effect] if self.first else [])
        return "timoshenko" if any(e.theory == "timoshenko" for e in effects) else "euler"

    @property
    def train(self):
        return self.fit.train

    def rank(self):
        """Held-out first; below the noise floor the training fit decides."""
        return (max(self.heldout if self.heldout is not None else self.train, NONE_LEVEL),
                self.train)

    def apply(self, nominal, values):
        """The beam of this candidate at ``values`` (a pair's: the first's then the
        second's)."""
        if self.first is None:
            return self.fit.effect.apply(nominal, values)
        k = len(self.first.values)
        return self.fit.effect.apply(self.first.effect.apply(nominal, values[:k]), values[k:])

    @property
    def values(self):
        return [*(self.first.values if self.first else []), *self.fit.values]



@dataclass(frozen=True)
class _Problem:
    """The measurement split into training and held-out modes, with its noise (levels in
    noise units for the fits' gap; ``noise`` the search.stats Noise)."""

    measured: object
    train: list
    held: list
    noise_freq: float
    noise_shape: float
    n_model: int
    n_elements: int
    noise: object = None
    # the fits' engine: "lsq" (bounded least squares on FE responses, from a scan) or
    # "scan" (the earlier path: closed forms where they exist, fit_effect's Brent and
    # Nelder-Mead), kept as the benchmark's baseline
    engine: str = "lsq"
    # the shapes' noise without a candidate, (variance, dof) (localize.pure_shape_error)
    pure: tuple | None = None
    # responses by (beam, theory): a fit's end point is scored on the training modes, the
    # held-out ones and every mode, one solve
    _responses: dict = field(default_factory=dict, repr=False, compare=False)

    def gap(self, md, modes):
        return _gap(self.measured, md, modes, self.noise_freq, self.noise_shape)

    def response(self, beam, theory="euler"):
        x = self.measured.positions
        if x is None:  # frequencies alone: the shapes are not compared
            x = np.array([0.0, beam.length])
        if self.engine == "scan":
            return response_of(beam, self.n_model, x, theory=theory,
                               n_elements=self.n_elements)
        # FE throughout: a closed form costs a root search per mode (9 ms for 8 modes
        # against 1.4 ms), and the FE's error (< 1e-4 over six modes) is within the
        # judgement's model-precision floor
        key = (beam, theory)
        md = self._responses.get(key)
        if md is None:  # (fits run in threads: no lookup after a store)
            md = fe_modal_data(assemble(beam, self.n_elements, theory=theory), self.n_model, x)
            if len(self._responses) > 256:
                self._responses.clear()
            self._responses[key] = md
        return md

    def gap_of(self, beam, theory, modes):
        """The gap of ``beam`` on ``modes``; inf where it has no response (past
        buckling)."""
        try:
            return self.gap(self.response(beam, theory), modes)
        except (ValueError, RuntimeError, np.linalg.LinAlgError):
            return math.inf

    def sensitivity(self, make_beam, parameters, theory="euler"):
        """``values -> (ModalData, derivatives)`` of ``make_beam(values)`` for search.stats.fit
        (None where no response exists), or None on the "scan" engine (differences)."""
        if self.engine == "scan" or not parameters:
            return None
        x = self.measured.positions
        bounds = [(p[1], p[2]) for p in parameters]
        logs = [len(p) > 3 for p in parameters]

        def sens(values):
            positions = x if x is not None else np.array([0.0, make_beam(values).length])
            try:
                return modal_sensitivities(make_beam, values, self.n_model, positions,
                                           bounds=bounds, logs=logs, theory=theory,
                                           n_elements=self.n_elements, lazy=True)
            except (ValueError, RuntimeError, np.linalg.LinAlgError):
                return None  # past buckling, say: misses every mode
        return sens


def _check(nominal, measured, holdout, noise_freq, noise_shape, effects, library):
    """The inputs a diagnosis can use, or DiagnosisError; the (train, held-out) modes."""
    known = {e.name for e in library} | {e.label for e in library}
    if effects is not None and not set(effects) <= known:
        raise DiagnosisError(f"unknown effects {sorted(set(effects) - known)}; expected "
                             f"some of {sorted(known)}")
    for name, value in (("noise_freq", noise_freq), ("noise_shape", noise_shape)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise DiagnosisError(f"{name} must be a positive finite fraction (the gap is "
                                 f"measured in units of the noise), got {value!r}")
    measured.check_layout(nominal.length)
    n = measured.n_modes
    if n < 3:  # nothing to hold out: the evidence alone decides
        if holdout:
            raise DiagnosisError(f"holdout needs at least three modes (two to train on), "
                                 f"got {n}")
        if measured.positions is None and measured.shapes is not None:
            raise DiagnosisError(f"{measured.source}: sensor positions are needed")
        return list(range(n)), []
    if measured.positions is None:
        raise DiagnosisError(f"{measured.source}: sensor positions are needed")
    warning = measured.unresolvable_warning()
    if warning:
        log.warning(warning)
    h = max(1, math.ceil(n / 3)) if holdout is None else int(holdout)
    if not 1 <= h <= n - 2:
        raise DiagnosisError(f"holdout must leave at least two training modes: 1..{n - 2}, "
                             f"got {h}")
    return list(range(n - h)), list(range(n - h, n))


def check_nominal(nominal, measured, response=None):
    """The measurement is of the nominal beam: some frequency lies within a factor 2 of
    the nominal's of the same order (:func:`models.modal.scale_mismatch`), else a
    DiagnosisError naming the likely cause (a beam spec in millimetres says so).
    ``response``: the nominal's ModalData, when it is at hand (else an FE solve)."""
    if response is None:
        response = fe_modal_data(assemble(nominal, elements_for(nominal, measured.n_modes,
                                                                at_least=30)),
                                 measured.n_modes, [0.0, nominal.length])
    factor = scale_mismatch(measured.frequencies_hz, [response.frequencies_hz])
    if factor is not None:
        what = "the nominal beam"
        if nominal.length > 100 or max(nominal.width, nominal.height) > nominal.length:
            what += (f" (length {nominal.length:g} m, width {nominal.width:g} m, height "
                     f"{nominal.height:g} m: millimetres?)")
        raise DiagnosisError(mismatch_message(measured.source, factor, what))


def localize(nominal, problem):
    """Where the nominal model misses: the gaps before (train, held-out, all), the modes
    that carry the gap, the residual-force location and the strain-energy change."""
    measured, n = problem.measured, problem.measured.n_modes
    base = problem.response(nominal)
    terms = gap_terms(measured, base, range(n), problem.noise_freq, problem.noise_shape)
    per_mode = [{"mode": i + 1, "freq_error": e, "mac": m} for i, e, m, _ in terms]
    carrying = [i + 1 for i, *_, c in terms if c > NONE_LEVEL**2]
    rf = residual_forces(nominal, measured)
    # the nominal's modes that the sensors alias (MAC > 0.9 between them): their pairing
    # with the measurement leans on the frequencies
    aliased = ([] if base.shapes is None or measured.shapes is None else
               [[j + 1, k + 1] for j, k in aliased_modes(base.shapes)])
    where = {"modes": carrying, "position": None if rf is None else
             {"x": rf[2], "uncertainty": rf[3]}, "per_mode": per_mode, "aliased": aliased}
    errs = np.abs([p["freq_error"] for p in per_mode])  # how the gap grows with the mode
    growth = (float(np.polyfit(np.arange(1, len(errs) + 1), errs, 1)[0]) if len(errs) > 1
              else 0.0)
    return {"before": (problem.gap(base, problem.train), problem.gap(base, problem.held)),
            "total": problem.gap(base, range(n)), "where": where,
            "profile": None if rf is None else (rf[0], rf[1], growth),
            "strain_energy": strain_energy_change(nominal, measured)}


def _train(beam, problem, effect, seeds=(), start=None, scan=True):
    """``effect`` on ``beam`` fitted to the training modes: bounded least squares
    (:func:`search.stats.fit`) from the best two points of a scan (a located effect's
    position at eleven places, the ends included, and at each of ``seeds``, by five
    levels of its second parameter; any further one at its lower quarter) and from
    ``start`` (values: an earlier fit's, in other weights; ``scan=False``: from it alone);
    a :class:`FitResult`."""
    bounds = effect.checked_bounds(beam)
    k = len(bounds)
    if effect.located:  # the ends too: a tip mass is the commonest of all
        xs = [*np.linspace(0.0, 1.0, 11), *(s / beam.length for s in seeds)]
        grid = [[x, v, *[0.15] * (k - 2)] for x in xs for v in (0.1, 0.3, 0.5, 0.7, 0.9)]
    else:
        grid = [[v, *[0.5] * (k - 1)] for v in np.linspace(0.02, 0.98, 9)] if k else [[]]
    scan = [tuple(from_unit(effect, bounds, u)) for u in grid] if scan or start is None \
        else []
    if start is not None:
        scan.insert(0, tuple(np.clip(start, [b[0] for b in bounds], [b[1] for b in bounds])))

    def evaluate(values):
        try:
            return problem.response(effect.apply(beam, list(values)), effect.theory)
        except (ValueError, RuntimeError, np.linalg.LinAlgError):
            return None  # past buckling, say: misses every mode

    params = [(name, lo, hi, "log") if lg else (name, lo, hi)
              for name, (lo, hi), lg in zip(effect.parameters, bounds, effect.log,
                                            strict=True)]
    f = stats_fit(effect.label, evaluate, problem.measured, problem.noise, params, scan,
                  modes=problem.train, grid=False, starts=2, jacobian=False,
                  sensitivity=problem.sensitivity(lambda v: effect.apply(beam, list(v)),
                                                  params, effect.theory))
    values = [f.values[p[0]] for p in params]
    out = effect.apply(beam, values)
    return FitResult(effect, values, problem.gap_of(out, effect.theory, problem.train), out)


def fit_candidates(nominal, problem, candidates, executor=None, seeds=(), starts=None):
    """Each candidate effect fitted on the training modes and scored on the held-out
    ones (through ``executor`` when given; ``seeds``: positions from the localization;
    ``starts``: {label: values} of earlier fits to refit from instead); a list of
    :class:`Scored`."""
    def train_gap(md):
        return problem.gap(md, problem.train)

    def fit(effect):
        if problem.engine == "lsq":
            return _train(nominal, problem, effect, seeds,
                          None if starts is None else starts.get(effect.label))
        return fit_effect(effect, nominal, train_gap, n_modes=problem.n_model,
                          positions=problem.measured.positions, n_elements=problem.n_elements)

    def run(fn, items):
        return list(executor.map(fn, items)) if executor is not None else [fn(e) for e in items]

    # an effect that extends another (rotary_mass: added_mass's position and mass, and a
    # radius) starts where that one ended, its further parameters at their lower quarter,
    # instead of a scan of its own (the first fit on the lsq engine)
    parent = {} if problem.engine != "lsq" or starts is not None else _parents(candidates)
    fits = dict(zip([e.label for e in candidates if e.label not in parent],
                    run(fit, [e for e in candidates if e.label not in parent]), strict=True))

    def child(effect):
        return _train(nominal, problem, effect, scan=False, start=_extended(
            nominal, effect, fits[parent[effect.label].label].values))

    fits.update(zip([e.label for e in candidates if e.label in parent],
                    run(child, [e for e in candidates if e.label in parent]), strict=True))
    return [Scored(r, problem.gap_of(r.beam, r.effect.theory, problem.held), r.effect.name)
            for r in (fits[e.label] for e in candidates)]


def _parents(candidates):
    """{label: the candidate it extends} (:func:`_extends`), the parents extending none."""
    return {e.label: p for e in candidates for p in candidates
            if _extends(e, p) and not any(_extends(p, q) for q in candidates)}


def _extended(nominal, effect, values):
    """A parent's ``values`` extended to ``effect``'s parameters, the further ones at their
    lower quarter (a radius of gyration of 0.002 L: the parent's point mass)."""
    bounds = effect.checked_bounds(nominal)
    k = len(values)
    start = list(from_unit(effect, bounds, [0.5] * k + [0.15] * (len(bounds) - k)))
    start[:k] = values
    return start


def _extends(effect, other):
    """Whether ``effect``'s parameters are ``other``'s and more, in one family and theory
    (rotary_mass of added_mass)."""
    k = len(other.parameters)
    return (effect is not other and effect.family == other.family and effect.located
            == other.located and effect.theory == other.theory and 0 < k < len(
                effect.parameters) and tuple(effect.parameters[:k]) == tuple(other.parameters))


def fit_pairs(nominal, problem, singles, candidates, *, firsts=3, seeds=()):
    """Each of the best ``firsts`` singles grown by a second effect (any: a root spring
    alone ranks near the bottom beside a tip mass), both effects'
    parameters fitted together (bounded least squares on the training modes) from the two
    singles' own fits (the "scan" engine: the second fitted on top of the first) and from
    ``seeds``, a position from the localization for the located parameters."""
    def train_gap(md):
        return problem.gap(md, problem.train)

    out, seen = [], set()
    by_label = {c.fit.effect.label: c for c in singles}
    for first in sorted(singles, key=Scored.rank)[:firsts]:
        for e in candidates:
            # the same end's flexibility twice is a second spring there (a clamped end
            # made pinned on a rotational spring, then free on a translational one)
            again = (e.label == first.fit.effect.label and e.name == "support_flexibility"
                     and getattr(first.fit.beam, e.where) != getattr(nominal, e.where))
            if (e.label == first.fit.effect.label and not again) or not e.applicable(
                    first.fit.beam) or (e.theory != "euler"
                                        and first.fit.effect.theory != "euler"):
                continue
            key = (first.fit.effect.label, e.label) if again else frozenset(
                [first.fit.effect.label, e.label])
            if key in seen:
                continue  # the same pair the other way round: one joint fit
            seen.add(key)
            if problem.engine == "lsq":  # the joint fit starts from the second's own fit
                own = by_label.get(e.label)
                bounds = e.checked_bounds(first.fit.beam)
                guess = list(own.fit.values) if own is not None and not again else \
                    from_unit(e, bounds, [0.5] * len(bounds))
                second = FitResult(e, guess, math.inf, e.apply(first.fit.beam, guess))
            else:
                second = fit_effect(e, first.fit.beam, train_gap, n_modes=problem.n_model,
                                    positions=problem.measured.positions,
                                    n_elements=problem.n_elements)
            pair = Scored(second, None, f"{first.fit.effect.label}+{e.label}", first.fit)
            joint = _joint(nominal, problem, pair, seeds)
            out.append(joint)
    return out


def _bounds(nominal, scored):
    """(name, low, high[, "log"]) of a candidate's parameters on ``nominal``."""
    out = []
    parts = ([scored.first] if scored.first else []) + [scored.fit]
    beam = nominal
    for part in parts:
        for name, (lo, hi), lg in zip(part.effect.parameters, part.effect.checked_bounds(beam),
                                      part.effect.log, strict=True):
            label = f"{part.effect.label}: {name}" if scored.first else name
            out.append((label, lo, hi, "log") if lg else (label, lo, hi))
        beam = part.beam
    return out


def _evaluate(nominal, problem, scored):
    theory = scored.theory

    def evaluate(values):
        try:
            return problem.response(scored.apply(nominal, list(values)), theory)
        except (ValueError, RuntimeError, np.linalg.LinAlgError):
            return None  # past buckling, say: misses every mode
    return evaluate


def _joint(nominal, problem, pair, seeds):
    """A pair with all its parameters fitted together; a :class:`Scored` whose ``fit``
    holds the second effect's values and ``first`` the first's (both at the joint fit)."""
    bounds = _bounds(nominal, pair)
    start = [tuple(np.clip(pair.values, [b[1] for b in bounds], [b[2] for b in bounds]))]
    for x in seeds:  # a located parameter started at the localization's position
        guess = list(start[0])
        for i, b in enumerate(bounds):
            if b[0].endswith("position (m)"):
                guess[i] = float(np.clip(x, b[1], b[2]))
        start.append(tuple(guess))
    f = stats_fit(pair.name, _evaluate(nominal, problem, pair), problem.measured,
                  problem.noise, bounds, start, modes=problem.train, grid=False,
                  jacobian=False, sensitivity=problem.sensitivity(
                      lambda v: pair.apply(nominal, list(v)), bounds, pair.theory))
    values = [f.values[b[0]] for b in bounds]
    k = len(pair.first.values)
    first_beam = pair.first.effect.apply(nominal, values[:k])
    first = FitResult(pair.first.effect, values[:k], pair.first.train, first_beam)
    beam = pair.fit.effect.apply(first_beam, values[k:])
    try:
        md = problem.response(beam, pair.theory)
    except (ValueError, RuntimeError, np.linalg.LinAlgError):  # past buckling: unusable
        return Scored(FitResult(pair.fit.effect, values[k:], math.inf, beam), math.inf,
                      pair.name, first)
    second = FitResult(pair.fit.effect, values[k:], problem.gap(md, problem.train), beam)
    return Scored(second, problem.gap(md, problem.held), pair.name, first)


def _stat(nominal, problem, scored, *, refit=True, seeds=(), also=()):
    """The search.stats Fit of a fitted candidate: its best fit to every mode (bounded
    least squares started at its training fit, at ``also`` (values) and, for a located
    effect, at each of the localization's positions ``seeds``), the residuals there and
    their Jacobian in the parameters' units; ``refit=False``: at the training fit's
    values."""
    bounds = _bounds(nominal, scored)
    evaluate = _evaluate(nominal, problem, scored)
    name = scored.name if scored.first else scored.fit.effect.label
    starts = [tuple(scored.values)]
    for x in seeds if refit else ():
        guess = list(starts[0])
        located = [i for i, b in enumerate(bounds) if b[0].endswith("position (m)")]
        for i in located:
            guess[i] = float(np.clip(x, bounds[i][1], bounds[i][2]))
        if located:
            starts.append(tuple(guess))
    starts += [tuple(np.clip(v, [b[1] for b in bounds], [b[2] for b in bounds]))
               for v in also] if refit else []
    return stats_fit(name, evaluate, problem.measured, problem.noise, bounds, starts,
                     modes=None if refit else problem.train, grid=False,
                     starts=len(starts) if refit else 0, jacobian=refit,
                     sensitivity=problem.sensitivity(
                         lambda v: scored.apply(nominal, list(v)), bounds, scored.theory))


def _nominal_fit(nominal, problem):
    md = problem.response(nominal)
    return stats_fit("none", lambda v: md, problem.measured, problem.noise)


def _passes(verdict, name, problem, trained, stats):
    """Whether a candidate passes at the verdict's alpha: its chi-square in the noise, and
    -- the noise estimated (in part), an effect and modes held out -- Chow's predictive
    test too (the noise level cancels): the rise of the residual sum of squares from the
    training fit to the fit of every mode, per held-out degree of freedom, against the
    training fit's per degree of freedom, an F variate when the candidate is right (Chow
    1960, Econometrica 28(3)).  The candidate the noise was read from has its chi-square
    by construction and takes Chow's test alone; with nothing held out it takes none.
    The shapes' level estimated, every candidate also takes the lack-of-fit test of its
    shapes against their pure error (:func:`search.stats.lack_of_fit`): the noise read
    off the best of candidates that all misfit the shapes would excuse them all."""
    if verdict.noise.sources["shape"] == "estimated" and lack_of_fit(
            stats[name], verdict.noise, problem.measured, problem.pure) < verdict.alpha:
        return False
    test_chow = verdict.noise.estimated and problem.held and name != "none"
    if verdict.estimated_here and verdict.noise.model == name and not test_chow:
        return True
    if not (verdict.estimated_here and verdict.noise.model == name) and \
            verdict.p_value[name] < verdict.alpha:
        return False
    if not test_chow:
        return True
    f, full = trained[name], stats[name]
    train_rows = _rows(f, problem.train)
    r_t, _ = f.weighted(verdict.noise, problem.measured)
    r_a, _ = full.weighted(verdict.noise, problem.measured)
    scales = 0 if f.e_s is None else 1
    dof_t = int(train_rows.sum()) - f.k - scales * len(problem.train)
    dof_h = int((~train_rows).sum()) - scales * len(problem.held)
    if dof_t <= 0 or dof_h <= 0:
        return True
    rss_t = float(r_t[train_rows] @ r_t[train_rows])
    F = max(float(r_a @ r_a) - rss_t, 0.0) / dof_h / max(rss_t / dof_t, 1e-300)
    return bool(_st.f.sf(F, dof_h, dof_t) >= verdict.alpha)


def _hopeless(trained, problem, alpha):
    """Whether a candidate cannot pass however it is refitted: the noise known, its
    training residuals alone exceed the critical chi-square of every mode (the refit's
    chi-square is at least the training minimum); it is then judged at its training fit."""
    noise = problem.noise
    return noise.known(problem.measured) and _train_rss(trained, noise, problem) > \
        _st.chi2.isf(alpha, max(trained.dof, 1))


def _train_rss(f, noise, problem):
    """The training modes' share of a fit's chi-square in ``noise``."""
    r, _ = f.weighted(noise, problem.measured)
    rows = _rows(f, problem.train)
    return float(r[rows] @ r[rows])


def _rows(f, modes):
    n = f.e_f.size
    rows = np.zeros(n, bool)
    rows[list(modes)] = True
    if f.e_s is None:
        return rows
    return np.concatenate([rows, np.broadcast_to(rows, f.e_s.shape).ravel()])


def _shrink(candidate, before):
    if candidate.heldout is None or not before[1]:
        return None
    return 1 - candidate.heldout / before[1]


def diagnose(nominal, measured, *, holdout=None, noise_freq=None, noise_shape=None,
             alpha=ALPHA, pairs=True, n_elements=30, executor=None, effects=None,
             engine="lsq", library=EFFECTS):
    """Diagnose the gap between the ``nominal`` Beam and ``measured`` ModalData.

    localize -> fit the candidates (pairs, jointly, when no single effect passes) ->
    judge (:mod:`search.stats`) -> report.  The noise: the file's, else ``noise_freq`` /
    ``noise_shape`` (relative standard deviations), else estimated.  Returns a
    :class:`Diagnosis`.  ``executor`` (a concurrent.futures Executor) fits the candidates
    concurrently.  ``library``: the candidate effects (:class:`gap.Effect`; default
    :data:`EFFECTS`; add one's own as ``EFFECTS + (mine,)``), taken from the frames of
    their net (:func:`gap.effect_space`).  ``effects`` (names or labels) limits them.
    ``n_elements`` is the fewest elements of the candidates' FE models: the mesh grows
    with the modes measured so that its error stays within the model-precision floor
    (:func:`models.beam.elements_for`).  A measurement every frequency of which lies more
    than a factor 2 from the nominal's is refused (:func:`models.modal.scale_mismatch`).
    """
    try:
        net = effect_space(tuple(library))
    except ValueError as exc:
        raise DiagnosisError(str(exc)) from None
    train, held = _check(nominal, measured, holdout, noise_freq, noise_shape, effects,
                         effects_of(net))
    n = measured.n_modes
    try:  # the mesh follows the modes: its error within the model-precision floor
        n_elements = elements_for(nominal, n, at_least=n_elements, error=MODEL_PRECISION)
    except ValueError as exc:  # a nominal past buckling has no modes to judge
        raise DiagnosisError(f"the nominal beam has no response: {exc}") from None
    noise = noise_of(measured, noise_freq, noise_shape)
    sf, ss = noise.sigmas(measured)  # provisional where unknown: the fits' weights
    pure = pure_shape_error(nominal, measured) if not noise.known(measured) else None
    problem = _Problem(measured, train, held, float(np.median(sf)),
                       1.0 if ss is None else float(np.median(ss)), n + 2, n_elements, noise,
                       engine, pure)
    check_nominal(nominal, measured, problem.response(nominal))
    found = localize(nominal, problem)
    candidates = [e.at_sensors(measured.positions) for e in effects_of(net)
                  if (effects is None or e.name in effects or e.label in effects)
                  and not (e.sensors and measured.positions is None)]
    candidates = [e for e in candidates if e.applicable(nominal)]
    for e in candidates:  # a user's effect with bad bounds is refused before any fit
        try:
            e.checked_bounds(nominal)
        except (ValueError, TypeError) as exc:
            raise DiagnosisError(str(exc)) from None
    rf = found["where"]["position"]
    seeds = [] if rf is None else [rf["x"]]
    out = _fitted(nominal, problem, candidates, seeds, executor, alpha, pairs)
    full = out[0].noise
    if noise.pooled and full.shape is not None and full.freq != full.shape:
        # the levels estimated apart (frequencies more precise than shapes): the fits,
        # weighted 1:1 while the levels were unknown, are redone in the estimated weights
        # (singles from their scans and from where they ended, pairs from where they
        # ended), and the levels estimated again (a crack's local loss had fitted the
        # shapes' noise, its frequencies to 1.3% where 0.4% was measured)
        guess = replace(noise, guess=(full.freq, full.shape))
        again = _Problem(measured, train, held, full.freq, full.shape, n + 2, n_elements,
                         guess, engine, pure)
        out = _fitted(nominal, again, candidates, seeds, executor, alpha, pairs, out)
        problem = again
    verdict, passing, by_name = out
    return _report(nominal, problem, found, verdict, passing, by_name)


def _fitted(nominal, problem, candidates, seeds, executor, alpha, pairs, earlier=None):
    """The candidates fitted and judged: (verdict, the passing names, {name: Scored});
    ``earlier`` (a previous call's result): its singles refitted from their scans and
    their fits, its pairs from their fits."""
    noise, measured = problem.noise, problem.measured
    starts = None if earlier is None else {
        k: c.fit.values for k, c in earlier[2].items() if c.first is None}
    singles = sorted(fit_candidates(nominal, problem, candidates, executor, seeds, starts),
                     key=Scored.rank)
    stats = {"none": _nominal_fit(nominal, problem)}
    trained = {"none": stats["none"]}
    trained.update({c.fit.effect.label: _stat(nominal, problem, c, refit=False)
                    for c in singles})
    # a child refitted on every mode from its parent's refit too, so that it never fits
    # worse than the parent it contains (a mass of 3 cm radius at 0.25 L: rotary_mass
    # fitted on three training modes put the radius on its bound and stayed there)
    parent = _parents([c.fit.effect for c in singles])
    for c in sorted(singles, key=lambda c: c.fit.effect.label in parent):
        label = c.fit.effect.label
        also = []
        if label in parent and parent[label].label in stats:
            p = stats[parent[label].label]
            also = [_extended(nominal, c.fit.effect, [p.values[n] for n in
                                                      parent[label].parameters])]
        stats[label] = trained[label] if _hopeless(trained[label], problem, alpha) \
            and not also else _stat(nominal, problem, c, seeds=seeds, also=also)
    by_name = {c.fit.effect.label: c for c in singles}
    verdict = judge(list(stats.values()), measured, noise, alpha=alpha)
    passing = [m for m in stats if _passes(verdict, m, problem, trained, stats)]
    paired = []
    # pairs when no single passes -- and, the noise estimated, whenever the nominal fails:
    # a noise read off the best single would absorb a second effect (a root spring beside
    # a tip mass put the estimate at 15% for a 0.5% measurement)
    earlier_pairs = [] if earlier is None else [c for c in earlier[2].values()
                                                  if c.first is not None]
    if earlier_pairs:  # refitted from their own fits
        paired = [_joint(nominal, problem, c, ()) for c in earlier_pairs]
    elif pairs and "none" not in passing and (
            noise.estimated or not [m for m in passing if m != "none"]):
        paired = fit_pairs(nominal, problem, singles, candidates, seeds=seeds)
    if paired:
        for c in paired:
            trained[c.name] = t = _stat(nominal, problem, c, refit=False)
            stats[c.name] = t if _hopeless(t, problem, alpha) else _stat(nominal, problem, c)
            by_name[c.name] = c
        verdict = judge(list(stats.values()), measured, noise, alpha=alpha)
        passing = [m for m in stats if _passes(verdict, m, problem, trained, stats)]
    return verdict, passing, by_name


def _name(label):
    """The vocabulary's name of a candidate label ("support_flexibility@right" ->
    "support_flexibility")."""
    return "+".join(part.split("@")[0] for part in label.split("+"))


def _report(nominal, problem, found, verdict, passing, by_name):
    """The Diagnosis of the judgement."""
    measured = problem.measured
    # the reported gaps (noise units) in the completed noise
    full = verdict.noise
    sf, ss = full.sigmas(measured)
    report = _Problem(measured, problem.train, problem.held, float(np.median(sf)),
                      1.0 if ss is None else float(np.median(ss)), problem.n_model,
                      problem.n_elements, full, problem.engine)
    base = report.response(nominal)
    before = (report.gap(base, report.train), report.gap(base, report.held))
    common = dict(nominal=_describe(nominal),
                  modes_used={"train": [i + 1 for i in problem.train],
                              "heldout": [i + 1 for i in problem.held]},
                  gap_before={"train": before[0], "heldout": before[1]}, where=found["where"],
                  profile=found["profile"], strain_energy=found["strain_energy"],
                  length=nominal.length, noise=full.to_dict(),
                  probabilities={k: v for k, v in verdict.probabilities.items()},
                  evidence_only=not problem.held, verdict=verdict)
    ranking = [{"effect": k, "heldout_after": by_name[k].heldout,
                "parameters": by_name[k].fit.parameters if by_name[k].first is None else
                dict(zip([b[0] for b in _bounds(nominal, by_name[k])], by_name[k].values,
                         strict=True)),
                "probability": verdict.probabilities[k], "p_value": verdict.p_value[k],
                "passes": k in passing} for k in by_name]
    ranking.sort(key=lambda r: -r["probability"])
    top = "none"
    if "none" in passing:
        chosen, effect = "none", "none"
    else:
        ok = [m for m in passing if m != "none"]
        P = verdict.probabilities
        chosen = max(ok, key=P.get) if ok else max(
            (m for m in verdict.fits if m != "none"), key=P.get)
        if ok:  # among those the data cannot tell from the most probable: the simplest
            # (a shear deformation paired with a slender beam's effect costs no parameter
            # and changes its fit by round-off)
            top = chosen
            chosen = min((m for m in ok if P[m] * EQUIVALENT_ODDS >= P[top]),
                         key=lambda m: (m.count("+"), verdict.fits[m].k, -P[m]))
        effect = _name(chosen) if ok else "unexplained"
    explained = effect not in ("none", "unexplained")
    # the passing candidates the data cannot tell from the most probable passing one
    ref = verdict.probabilities[top]
    equivalent = [m for m in passing if m != chosen and verdict.probabilities[m]
                  * EQUIVALENT_ODDS >= ref] if effect != "unexplained" else []
    if chosen == "none":
        return Diagnosis(**common, effect="none", location=None, parameters={},
                         gap_after={"train": before[0], "heldout": before[1]},
                         shrink_heldout=0.0, ranking=ranking, equivalent=equivalent,
                         p_value=verdict.p_value["none"])
    c = by_name[chosen]
    after_md = report.response(c.fit.beam, c.theory)
    after = (report.gap(after_md, report.train), report.gap(after_md, report.held))
    scored = Scored(c.fit, after[1], c.name, c.first)
    parameters = {}
    location = interval = None
    std = verdict.std[chosen]
    at_bound = bool(verdict.fits[chosen].at_bound)
    if explained:
        parameters = dict(ranking[[r["effect"] for r in ranking].index(chosen)]
                          ["parameters"])
        ends = [p.effect.where for p in ([c.first] if c.first else []) + [c.fit]
                if p.effect.where]
        if ends:
            parameters["end"] = ends[-1] if len(ends) == 1 else ends
        location = c.fit.location if c.fit.location is not None else (
            c.first.location if c.first is not None else None)
        positions = [k for k in std if k.endswith("position (m)")]
        if positions and std[positions[0]] is not None:
            x, s = verdict.fits[chosen].values[positions[0]], std[positions[0]]
            interval = [max(0.0, x - 2 * s), min(nominal.length, x + 2 * s)]
    return Diagnosis(**common, effect=effect, location=location, parameters=parameters,
                     gap_after={"train": after[0], "heldout": after[1]},
                     shrink_heldout=_shrink(scored, before), ranking=ranking,
                     equivalent=equivalent,
                     per_mode_after=gap_terms(measured, after_md, range(measured.n_modes),
                                              report.noise_freq, report.noise_shape),
                     fits=[r.fit for r in by_name.values()],
                     beam=c.fit.beam if explained else None,
                     uncertainty=std if explained else {},
                     location_interval=interval, at_bound=at_bound,
                     p_value=verdict.p_value[chosen])

