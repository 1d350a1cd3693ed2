"""Which unmodelled effect causes the gap, and how far it shrinks once added.

Each candidate effect of the library is fitted on the training modes (the lower ones) and
scored on the held-out modes (by default the highest third): an effect that is real
predicts modes it was not fitted to.  When no single effect halves the held-out gap,
pairs are tried (the best single effect, then a second fitted on top).  ``none`` when the
nominal gap is within the stated noise, ``unexplained`` when the best candidate shrinks
the held-out gap by less than half, or leaves more than six noise units of it.  With frequency-only
data, candidates that explain
the data equally well are reported as equivalent (frequencies alone cannot tell a tip
mass from a root rotational spring, for example).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from .effects import EFFECTS, FitResult, fit_effect, response_of
from .localize import gap_terms, residual_forces, strain_energy_change

__all__ = ["NONE_LEVEL", "Diagnosis", "DiagnosisError", "Scored", "diagnose", "explains",
           "fit_candidates", "fit_pairs", "localize", "select"]

log = logging.getLogger(__name__)


class DiagnosisError(ValueError):
    """A diagnosis that the data or the options given cannot support."""

NONE_LEVEL = 2.0  # a nominal gap below 2 noise units is "within measurement noise"
EXPLAINED = 0.5  # the held-out gap must at least halve ...
REMAINING = 3 * NONE_LEVEL  # ... and what remains must be near the noise (6 noise units)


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
                "ranking": self.ranking}


def _gap(measured, md, modes, nf, ns):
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
        return (max(self.heldout, NONE_LEVEL), self.train)


@dataclass(frozen=True)
class _Problem:
    """The measurement split into training and held-out modes, with its noise."""

    measured: object
    train: list
    held: list
    noise_freq: float
    noise_shape: float
    n_model: int
    n_elements: int

    def gap(self, md, modes):
        return _gap(self.measured, md, modes, self.noise_freq, self.noise_shape)

    def response(self, beam, theory="euler"):
        return response_of(beam, self.n_model, self.measured.positions, theory=theory,
                           n_elements=self.n_elements)


def _check(nominal, measured, holdout, noise_freq, noise_shape, effects):
    """The inputs a diagnosis can use, or DiagnosisError; the (train, held-out) modes."""
    known = {e.name for e in EFFECTS} | {e.label for e in EFFECTS}
    if effects is not None and not set(effects) <= known:
        raise DiagnosisError(f"unknown effects {sorted(set(effects) - known)}; expected "
                             f"some of {sorted(known)}")
    for name, value in (("noise_freq", noise_freq), ("noise_shape", noise_shape)):
        if not (math.isfinite(value) and value > 0):
            raise DiagnosisError(f"{name} must be a positive finite fraction (the gap is "
                                 f"measured in units of the noise), got {value!r}")
    n = measured.n_modes
    if n < 3:
        raise DiagnosisError(f"{measured.source}: the gap diagnosis needs at least three "
                             f"modes, got {n}")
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
    growth = float(np.polyfit(np.arange(1, len(errs) + 1), errs, 1)[0])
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


def fit_pairs(problem, singles, candidates, *, firsts=3):
    """Each of the best ``firsts`` singles grown by a second effect, fitted on top."""
    def train_gap(md):
        return problem.gap(md, problem.train)

    out = []
    for first in sorted(singles, key=Scored.rank)[:firsts]:
        for e in candidates:
            if e.label == first.fit.effect.label or not e.applicable(first.fit.beam) or (
                    e.theory != "euler" and first.fit.effect.theory != "euler"):
                continue
            second = fit_effect(e, first.fit.beam, train_gap, n_modes=problem.n_model,
                                positions=problem.measured.positions,
                                n_elements=problem.n_elements)
            theory = ("timoshenko" if "timoshenko" in (e.theory, first.fit.effect.theory)
                      else "euler")
            out.append(Scored(second, problem.gap(problem.response(second.beam, theory),
                                                  problem.held),
                              f"{first.name}+{e.name}", first.fit))
    return out


def explains(candidate, before):
    """Halves the held-out gap and leaves it near the noise floor, or -- when the held-out
    modes were within noise to begin with -- keeps them there while it halves the
    training gap."""
    if candidate.heldout > REMAINING:  # what is left is still far above noise
        return False
    if _shrink(candidate, before) >= EXPLAINED:
        return True
    return (before[1] <= NONE_LEVEL and candidate.heldout <= NONE_LEVEL
            and candidate.train <= max(NONE_LEVEL, EXPLAINED * before[0]))


def _shrink(candidate, before):
    return 1 - candidate.heldout / before[1] if before[1] > 0 else 0.0


def select(singles, pairs, before):
    """The best-ranked candidate (a pair only when it ranks better than every single),
    and its name ("unexplained" when it does not explain the gap)."""
    chosen = min(singles, key=Scored.rank)
    for p in pairs:
        if p.rank() < chosen.rank():
            chosen = p
    return chosen, chosen.name if explains(chosen, before) else "unexplained"


def diagnose(nominal, measured, *, holdout=None, noise_freq=0.005, noise_shape=0.05,
             pairs=True, n_elements=30, executor=None, effects=None):
    """Diagnose the gap between the ``nominal`` Beam and ``measured`` ModalData.

    localize -> fit the candidates (pairs when no single effect explains the gap) ->
    select -> report.  Returns a :class:`Diagnosis`.  ``executor`` (a concurrent.futures
    Executor) fits the candidates concurrently.  ``effects`` (names or labels of
    :data:`EFFECTS`) limits the candidates; default: the whole library.
    """
    train, held = _check(nominal, measured, holdout, noise_freq, noise_shape, effects)
    n = measured.n_modes
    problem = _Problem(measured, train, held, noise_freq, noise_shape, n + 2, n_elements)
    found = localize(nominal, problem)
    before = found["before"]
    common = dict(nominal=_describe(nominal),
                  modes_used={"train": [i + 1 for i in train], "heldout": [i + 1 for i in held]},
                  gap_before={"train": before[0], "heldout": before[1]}, where=found["where"],
                  profile=found["profile"], strain_energy=found["strain_energy"],
                  length=nominal.length)
    if found["total"] <= NONE_LEVEL:
        return Diagnosis(**common, effect="none", location=None, parameters={},
                         gap_after={"train": before[0], "heldout": before[1]},
                         shrink_heldout=0.0, ranking=[])
    candidates = [e for e in EFFECTS if e.applicable(nominal) and (
        effects is None or e.name in effects or e.label in effects)]
    singles = sorted(fit_candidates(nominal, problem, candidates, executor), key=Scored.rank)
    paired = []
    if pairs and not explains(singles[0], before):
        paired = fit_pairs(problem, singles, candidates)
    chosen, name = select(singles, paired, before)
    return _report(common, problem, singles, chosen, name, before)


def _report(common, problem, singles, chosen, name, before):
    """The Diagnosis of the candidate chosen."""
    measured = problem.measured
    after_md = problem.response(chosen.fit.beam, chosen.theory)
    after = (problem.gap(after_md, problem.train), problem.gap(after_md, problem.held))
    equivalent = []
    if measured.shapes is None and name != "unexplained":
        equivalent = [r.fit.effect.label for r in singles if r is not chosen
                      and explains(r, before) and r.rank()[0] <= chosen.rank()[0] + 0.5
                      and r.train <= max(1.5 * chosen.train, chosen.train + 0.5)]
    explained = name != "unexplained"
    parameters = chosen.fit.parameters if explained else {}
    if chosen.fit.effect.where and explained:
        parameters = {**parameters, "end": chosen.fit.effect.where}
    ranking = [{"effect": r.fit.effect.label, "heldout_after": r.heldout,
                "parameters": r.fit.parameters} for r in singles]
    return Diagnosis(**common, effect=name,
                     location=chosen.fit.location if explained else None,
                     parameters=parameters, gap_after={"train": after[0], "heldout": after[1]},
                     shrink_heldout=float(_shrink(chosen, before)), ranking=ranking,
                     equivalent=equivalent,
                     per_mode_after=gap_terms(measured, after_md, range(measured.n_modes),
                                              problem.noise_freq, problem.noise_shape),
                     fits=[r.fit for r in singles],
                     beam=chosen.fit.beam if explained else None)
