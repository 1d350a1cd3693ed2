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

from search.net import discrimination_net
from search.strategies import exhaustive

from .effects import EFFECTS, effect_space, fit_effect, response_of
from .localize import gap_terms, residual_forces, strain_energy_change

__all__ = ["NONE_LEVEL", "Diagnosis", "DiagnosisError", "diagnose"]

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


def diagnose(nominal, measured, *, holdout=None, noise_freq=0.005, noise_shape=0.05,
             pairs=True, n_elements=30, executor=None, effects=None):
    """Diagnose the gap between the ``nominal`` Beam and ``measured`` ModalData.

    Returns a :class:`Diagnosis`.  ``executor`` (a concurrent.futures Executor) fits the
    candidates concurrently.  ``effects`` (names or labels of :data:`EFFECTS`) limits the
    candidates; default: the whole library.
    """
    known = {e.name for e in EFFECTS} | {e.label for e in EFFECTS}
    if effects is not None and not set(effects) <= known:
        raise DiagnosisError(f"unknown effects {sorted(set(effects) - known)}; expected some of "
                         f"{sorted(known)}")
    for name, value in (("noise_freq", noise_freq), ("noise_shape", noise_shape)):
        if not (math.isfinite(value) and value > 0):
            raise DiagnosisError(f"{name} must be a positive finite fraction (the gap is "
                                 f"measured in units of the noise), got {value!r}")
    n = measured.n_modes
    if n < 3:
        raise DiagnosisError(f"{measured.source}: the gap diagnosis needs at least three modes, "
                         f"got {n}")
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
    train, held = list(range(n - h)), list(range(n - h, n))
    x = measured.positions
    n_model = n + 2  # a few extra model modes, so pairing by MAC can skip one

    def gaps(md):
        return (_gap(measured, md, train, noise_freq, noise_shape),
                _gap(measured, md, held, noise_freq, noise_shape))

    base = response_of(nominal, n_model, x, n_elements=n_elements)
    before = gaps(base)
    per_mode = [{"mode": i + 1, "freq_error": e, "mac": m}
                for i, e, m, _ in gap_terms(measured, base, range(n), noise_freq, noise_shape)]
    chi = [c for *_, c in gap_terms(measured, base, range(n), noise_freq, noise_shape)]
    carrying = [i + 1 for i, c in enumerate(chi) if c > NONE_LEVEL**2]
    rf = residual_forces(nominal, measured)
    where = {"modes": carrying, "position": None if rf is None else
             {"x": rf[2], "uncertainty": rf[3]}, "per_mode": per_mode}
    # how the gap grows with mode number: the slope of |e| per mode
    errs = np.abs([p["freq_error"] for p in per_mode])
    growth = float(np.polyfit(np.arange(1, len(errs) + 1), errs, 1)[0])
    modes_used = {"train": [i + 1 for i in train], "heldout": [i + 1 for i in held]}
    profile = None if rf is None else (rf[0], rf[1], growth)
    mse = strain_energy_change(nominal, measured)
    common = dict(nominal=_describe(nominal), modes_used=modes_used,
                  gap_before={"train": before[0], "heldout": before[1]}, where=where)
    total_before = _gap(measured, base, range(n), noise_freq, noise_shape)
    if total_before <= NONE_LEVEL:
        return Diagnosis(**common, effect="none", location=None, parameters={},
                         gap_after={"train": before[0], "heldout": before[1]},
                         shrink_heldout=0.0, ranking=[], profile=profile,
                         strain_energy=mse, length=nominal.length)

    def train_gap(md):
        return _gap(measured, md, train, noise_freq, noise_shape)

    candidates = [e for e in EFFECTS if e.applicable(nominal) and (
        effects is None or e.name in effects or e.label in effects)]

    def fit(effect, beam=nominal):
        return fit_effect(effect, beam, train_gap, n_modes=n_model, positions=x,
                          n_elements=n_elements)

    # the library as a discrimination net of frames; every effect is a model to score
    kb = effect_space()
    net = discrimination_net(kb, ["family", "effect"], root="effects",
                             frames=[f.name for f in kb if f.name != "effects"
                                     and (f.get("effect") is None
                                          or f.name in {e.label for e in candidates})],
                             self_children=False)
    by_label = {e.label: e for e in candidates}
    if executor is not None:
        fitted = dict(zip(by_label, executor.map(fit, by_label.values()), strict=True))
    else:
        fitted = {}

    def score(frame):
        label = frame.get("impl") if "impl" in frame.slot_names() else None
        if label is None:  # a family prototype adds nothing: the nominal gap
            return before[0]
        if label not in fitted:
            fitted[label] = fit(by_label[label])
        r = fitted[label]
        r.responses["heldout"] = gaps(response_of(r.beam, n_model, x, theory=r.effect.theory,
                                                  n_elements=n_elements))[1]
        return r.responses["heldout"]

    exhaustive(net, score)

    def rank(r):  # held-out first; below the noise floor, the training fit decides
        return (max(r.responses["heldout"], NONE_LEVEL), r.train)

    fits = sorted(fitted.values(), key=rank)
    best = fits[0]

    def shrink(r):
        return 1 - r.responses["heldout"] / before[1] if before[1] > 0 else 0.0

    def explains(r):
        """Halves the held-out gap and leaves it near the noise floor, or -- when the
        held-out modes were within noise to begin with -- keeps them there while it
        halves the training gap."""
        if r.responses["heldout"] > REMAINING:  # what is left is still far above noise
            return False
        if shrink(r) >= EXPLAINED:
            return True
        return (before[1] <= NONE_LEVEL and r.responses["heldout"] <= NONE_LEVEL
                and r.train <= max(NONE_LEVEL, EXPLAINED * before[0]))

    chosen, name = best, best.effect.name
    if pairs and not explains(best):
        for first in fits[:3]:
            for e in candidates:
                if e.label == first.effect.label or not e.applicable(first.beam) or (
                        e.theory != "euler" and first.effect.theory != "euler"):
                    continue
                second = fit_effect(e, first.beam, train_gap, n_modes=n_model,
                                    positions=x, n_elements=n_elements)
                theory = "timoshenko" if "timoshenko" in (e.theory, first.effect.theory) \
                    else "euler"
                second.responses["heldout"] = gaps(response_of(
                    second.beam, n_model, x, theory=theory, n_elements=n_elements))[1]
                if rank(second) < rank(chosen):
                    chosen, name = second, f"{first.effect.name}+{e.name}"
                    chosen.responses["pair"] = (first, second)
    ranking = [{"effect": r.effect.name + (f"@{r.effect.where}" if r.effect.where else ""),
                "heldout_after": r.responses["heldout"], "parameters": r.parameters}
               for r in fits]
    s = shrink(chosen)
    after_md = response_of(chosen.beam, n_model, x,
                           theory="timoshenko" if "shear" in name else "euler",
                           n_elements=n_elements)
    after = gaps(after_md)
    if not explains(chosen):
        name = "unexplained"
    equivalent = []
    if measured.shapes is None and name != "unexplained":
        equivalent = [r.effect.label for r in fits if r is not chosen and explains(r)
                      and rank(r)[0] <= rank(chosen)[0] + 0.5
                      and r.train <= max(1.5 * chosen.train, chosen.train + 0.5)]
    parameters = {} if name == "unexplained" else chosen.parameters
    if chosen.effect.where and name != "unexplained":
        parameters = {**parameters, "end": chosen.effect.where}
    return Diagnosis(**common, effect=name,
                     location=None if name == "unexplained" else chosen.location,
                     parameters=parameters, gap_after={"train": after[0], "heldout": after[1]},
                     shrink_heldout=float(s), ranking=ranking, equivalent=equivalent,
                     per_mode_after=gap_terms(measured, after_md, range(n), noise_freq,
                                              noise_shape),
                     fits=fits, beam=None if name == "unexplained" else chosen.beam,
                     profile=profile, strain_energy=mse, length=nominal.length)
