"""Which unmodelled effect causes the gap, and how far it shrinks once added.

Each candidate effect of the library is fitted on the training modes (the lower ones) and
scored on the held-out modes (by default the highest third): an effect that is real
predicts modes it was not fitted to.  The candidates are judged by the statistics of
identification (:mod:`search.stats`): each one's chi-square over every mode in the
measurement's noise (the file's, stated, or estimated from the best-fitting candidate),
its p-value, and BIC probabilities over all candidates.  ``none`` when the nominal model
passes at significance ``alpha``; otherwise the most probable candidate that passes; when
no single effect passes, pairs are fitted with all their parameters free together
(started from the sequential fit and from the localization); ``unexplained`` when none
passes.  With the noise estimated, the candidate it was read from is tested on its
held-out modes against its training modes (an F test, free of the noise level).  With
fewer than three modes nothing is held out: the evidence alone decides, and the report
says so.  Candidates the data cannot tell apart (frequency-only data: a tip mass and a
root spring) are listed as ``equivalent``, with their probabilities.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats as _st

from search.stats import ALPHA, judge, noise_of
from search.stats import fit as stats_fit

from .effects import EFFECTS, FitResult, fit_effect, response_of
from .localize import gap_terms, residual_forces, strain_energy_change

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

    def gap(self, md, modes):
        return _gap(self.measured, md, modes, self.noise_freq, self.noise_shape)

    def response(self, beam, theory="euler"):
        x = self.measured.positions
        if x is None:  # frequencies alone: the shapes are not compared
            x = np.array([0.0, beam.length])
        return response_of(beam, self.n_model, x, theory=theory, n_elements=self.n_elements)


def _check(nominal, measured, holdout, noise_freq, noise_shape, effects):
    """The inputs a diagnosis can use, or DiagnosisError; the (train, held-out) modes."""
    known = {e.name for e in EFFECTS} | {e.label for e in EFFECTS}
    if effects is not None and not set(effects) <= known:
        raise DiagnosisError(f"unknown effects {sorted(set(effects) - known)}; expected "
                             f"some of {sorted(known)}")
    for name, value in (("noise_freq", noise_freq), ("noise_shape", noise_shape)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise DiagnosisError(f"{name} must be a positive finite fraction (the gap is "
                                 f"measured in units of the noise), got {value!r}")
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
    if measured.positions.min() < -1e-9 or measured.positions.max() > nominal.length * (1 + 1e-9):
        raise DiagnosisError(f"{measured.source}: sensor positions lie outside the beam "
                             f"[0, {nominal.length:g}] m")
    h = max(1, math.ceil(n / 3)) if holdout is None else int(holdout)
    if not 1 <= h <= n - 2:
        raise DiagnosisError(f"holdout must leave at least two training modes: 1..{n - 2}, "
                             f"got {h}")
    return list(range(n - h)), list(range(n - h, n))


def localize(nominal, problem):
    """Where the nominal model misses: the gaps before (train, held-out, all), the modes
    that carry the gap, the residual-force location and the strain-energy change."""
    measured, n = problem.measured, problem.measured.n_modes
    base = problem.response(nominal)
    terms = gap_terms(measured, base, range(n), problem.noise_freq, problem.noise_shape)
    per_mode = [{"mode": i + 1, "freq_error": e, "mac": m} for i, e, m, _ in terms]
    carrying = [i + 1 for i, *_, c in terms if c > NONE_LEVEL**2]
    rf = residual_forces(nominal, measured)
    where = {"modes": carrying, "position": None if rf is None else
             {"x": rf[2], "uncertainty": rf[3]}, "per_mode": per_mode}
    errs = np.abs([p["freq_error"] for p in per_mode])  # how the gap grows with the mode
    growth = (float(np.polyfit(np.arange(1, len(errs) + 1), errs, 1)[0]) if len(errs) > 1
              else 0.0)
    return {"before": (problem.gap(base, problem.train), problem.gap(base, problem.held)),
            "total": problem.gap(base, range(n)), "where": where,
            "profile": None if rf is None else (rf[0], rf[1], growth),
            "strain_energy": strain_energy_change(nominal, measured)}


def fit_candidates(nominal, problem, candidates, executor=None):
    """Each candidate effect fitted on the training modes and scored on the held-out
    ones (through ``executor`` when given); a list of :class:`Scored`."""
    def train_gap(md):
        return problem.gap(md, problem.train)

    def fit(effect):
        return fit_effect(effect, nominal, train_gap, n_modes=problem.n_model,
                          positions=problem.measured.positions, n_elements=problem.n_elements)

    fits = list(executor.map(fit, candidates)) if executor is not None else \
        [fit(e) for e in candidates]
    return [Scored(r, problem.gap(problem.response(r.beam, r.effect.theory), problem.held),
                   r.effect.name) for r in fits]


def fit_pairs(nominal, problem, singles, candidates, *, firsts=3, seeds=()):
    """Each of the best ``firsts`` singles grown by a second effect: the second fitted on
    top of the first, then both effects' parameters fitted together (bounded least
    squares on the training modes, started there and from ``seeds``: a position from the
    localization for the located parameters)."""
    def train_gap(md):
        return problem.gap(md, problem.train)

    out, seen = [], set()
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
        for name, (lo, hi), lg in zip(part.effect.parameters, part.effect.bounds(beam),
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
                  problem.noise, bounds, start, modes=problem.train, grid=False)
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


def _stat(nominal, problem, scored, *, refit=True, seeds=()):
    """The search.stats Fit of a fitted candidate: its best fit to every mode (bounded
    least squares started at its training fit and, for a located effect, at each of the
    localization's positions ``seeds``), the residuals there and their Jacobian in the
    parameters' units; ``refit=False``: at the training fit's values."""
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
    return stats_fit(name, evaluate, problem.measured, problem.noise, bounds, starts,
                     modes=None if refit else problem.train, grid=False,
                     starts=len(starts) if refit else 0)


def _nominal_fit(nominal, problem):
    md = problem.response(nominal)
    return stats_fit("none", lambda v: md, problem.measured, problem.noise)


def _passes(verdict, name, problem, trained):
    """Whether a candidate's fit passes at the verdict's alpha: its chi-square; for the
    candidate the noise was estimated from, the held-out residuals of its training fit
    against the training ones (F test: the noise level cancels), or -- nothing held out
    -- no test at all."""
    if verdict.estimated_here and verdict.noise.model == name:
        if not problem.held:
            return True
        f = trained[name]
        held_rows, train_rows = _rows(f, problem.held), _rows(f, problem.train)
        r, _ = f.weighted(verdict.noise, problem.measured)
        n_h = int(held_rows.sum())
        dof_t = int(train_rows.sum()) - f.k - (0 if f.e_s is None else len(problem.train))
        if dof_t <= 0:
            return True
        F = (r[held_rows] @ r[held_rows] / n_h) / (r[train_rows] @ r[train_rows] / dof_t)
        return bool(_st.f.sf(F, n_h, dof_t) >= verdict.alpha)
    return verdict.p_value[name] >= verdict.alpha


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
             alpha=ALPHA, pairs=True, n_elements=30, executor=None, effects=None):
    """Diagnose the gap between the ``nominal`` Beam and ``measured`` ModalData.

    localize -> fit the candidates (pairs, jointly, when no single effect passes) ->
    judge (:mod:`search.stats`) -> report.  The noise: the file's, else ``noise_freq`` /
    ``noise_shape`` (relative standard deviations), else estimated.  Returns a
    :class:`Diagnosis`.  ``executor`` (a concurrent.futures Executor) fits the candidates
    concurrently.  ``effects`` (names or labels of :data:`EFFECTS`) limits the
    candidates; default: the whole library.
    """
    train, held = _check(nominal, measured, holdout, noise_freq, noise_shape, effects)
    n = measured.n_modes
    noise = noise_of(measured, noise_freq, noise_shape)
    sf, ss = noise.sigmas(measured)  # provisional where unknown: the fits' weights
    problem = _Problem(measured, train, held, float(np.median(sf)),
                       1.0 if ss is None else float(np.median(ss)), n + 2, n_elements, noise)
    found = localize(nominal, problem)
    candidates = [e for e in EFFECTS if e.applicable(nominal) and (
        effects is None or e.name in effects or e.label in effects)]
    singles = sorted(fit_candidates(nominal, problem, candidates, executor), key=Scored.rank)
    stats = {"none": _nominal_fit(nominal, problem)}
    rf = found["where"]["position"]
    seeds = [] if rf is None else [rf["x"]]
    stats.update({c.fit.effect.label: _stat(nominal, problem, c, seeds=seeds)
                  for c in singles})
    trained = {"none": stats["none"]}
    trained.update({c.fit.effect.label: _stat(nominal, problem, c, refit=False)
                    for c in singles})
    by_name = {c.fit.effect.label: c for c in singles}
    verdict = judge(list(stats.values()), measured, noise, alpha=alpha)
    passing = [m for m in stats if _passes(verdict, m, problem, trained)]
    paired = []
    if pairs and "none" not in passing and not [m for m in passing if m != "none"]:
        paired = fit_pairs(nominal, problem, singles, candidates, seeds=seeds)
        for c in paired:
            stats[c.name] = _stat(nominal, problem, c)
            trained[c.name] = _stat(nominal, problem, c, refit=False)
            by_name[c.name] = c
        verdict = judge(list(stats.values()), measured, noise, alpha=alpha)
        passing = [m for m in stats if _passes(verdict, m, problem, trained)]
    return _report(nominal, problem, found, verdict, passing, by_name)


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
                      problem.n_elements, full)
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
    if "none" in passing:
        chosen, effect = "none", "none"
    else:
        ok = [m for m in passing if m != "none"]
        chosen = max(ok, key=verdict.probabilities.get) if ok else max(
            (m for m in verdict.fits if m != "none"), key=verdict.probabilities.get)
        effect = _name(chosen) if ok else "unexplained"
    explained = effect not in ("none", "unexplained")
    equivalent = [m for m in passing if m != chosen and verdict.probabilities[m]
                  * 10 >= verdict.probabilities[chosen]] if effect != "unexplained" else []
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

