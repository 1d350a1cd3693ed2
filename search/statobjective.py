"""The statistical objective of a model space: each model frame a :class:`search.stats.Candidate`
at its best-fit continuous parameters, scored by -2 ln(evidence) for the search.

A model frame declares its continuous parameters in a ``continuous`` slot (``[slot, low,
high]`` or ``[slot, low, high, "log"]``, the slot's units).  Scoring a model at trial
values creates nothing in the knowledge base: the model is read through a
:class:`frames.Trial` child holding those values.
"""

from __future__ import annotations

from frames import KnowledgeBaseError, SlotMissing, Trial

from .objectives import _response
from .stats import Candidate, Parameter, fit

__all__ = ["StatisticalObjective", "continuous_parameters", "heuristic_estimate"]


def continuous_parameters(frame):
    """A model frame's continuous parameters (:class:`search.stats.Parameter`) from its
    ``continuous`` slot (none when it has no such slot)."""
    try:
        spec = frame.get("continuous")
    except SlotMissing:
        return ()
    out = []
    for p in spec or ():
        if (not isinstance(p, (list, tuple)) or len(p) not in (3, 4)
                or not isinstance(p[0], str) or not all(isinstance(v, (int, float))
                                                        for v in p[1:3])
                or not p[1] < p[2] or (len(p) == 4 and (p[3] != "log" or p[1] <= 0))):
            raise KnowledgeBaseError(f"frame {frame.name!r}: each 'continuous' entry must "
                                     f"be [slot, low, high] or [slot, low, high, 'log'] with "
                                     f"low < high (and low > 0 for log), got {p!r}")
        out.append(Parameter(p[0], float(p[1]), float(p[2]), log=len(p) == 4))
    return tuple(out)


def heuristic_estimate(frame, measured):
    """The paper's heuristic (mass kg, position m or None) of a frame with an added mass
    (eq. 61 for a tip mass, the node shift of Fig. 9 along the beam); on frequency-only
    data of a supported beam nothing places the mass: the prototype's mass, no position."""
    if measured.shapes is not None or frame.get("right") == "free":
        mass, where = frame.send("estimate_mass", measured)
        return float(mass), None if where is None else float(where)
    return float(frame.get("added_mass")), None


class StatisticalObjective:
    """-2 ln(evidence) (BIC) of a model frame at its best-fit continuous parameters, the
    measurement's noise weighing its residuals (:mod:`search.stats`).  The heuristics
    (eq. 61, the node shift of Fig. 9) seed each fit, and so does the parent's point (a
    mass of zero).  Each model is fitted once; the fits are kept by model name."""

    def __init__(self, kb, measured, noise):
        self.kb, self.measured, self.noise = kb, measured, noise
        self.fits = {}

    def seeds(self, frame, parameters):
        names = [p.name for p in parameters]
        proto = {n: frame.get(n) for n in names}
        seeds = [tuple(0.0 if n == "added_mass" else proto[n] for n in names)]
        if "added_mass" in names and frame.understands("estimate_mass") and (
                self.measured.shapes is not None or frame.get("right") == "free"):
            mass, where = heuristic_estimate(frame, self.measured)
            guess = dict(proto, added_mass=mass)
            if where is not None and "mass_position_fraction" in names:
                guess["mass_position_fraction"] = where / frame.get("length")
            seeds.insert(0, tuple(guess[n] for n in names))
            if "mass_position_fraction" in names:  # the mirror image: same frequencies
                mirror = dict(guess, mass_position_fraction=1 - guess["mass_position_fraction"])
                seeds.append(tuple(mirror[n] for n in names))
        return seeds

    def candidate(self, frame):
        """The model as a :class:`search.stats.Candidate`: its response at trial values
        read through a :class:`frames.Trial` child."""
        parameters = continuous_parameters(frame)
        names = [p.name for p in parameters]
        measured = self.measured

        def evaluate(values):
            model = Trial(frame, dict(zip(names, values, strict=True))) if values else frame
            return _response(model, "response", measured)

        return Candidate(frame.name, parameters, evaluate)

    def fit(self, frame):
        if frame.name in self.fits:
            return self.fits[frame.name]
        candidate = self.candidate(frame)
        seeds = self.seeds(frame, candidate.parameters) if candidate.parameters else ()
        result = fit(candidate, self.measured, self.noise, seeds=seeds)
        self.fits[frame.name] = result
        return result

    def __call__(self, frame):
        # unknown noise levels: provisionally the other's (or 1%); the judgement afterwards
        # estimates them, and orders the models again
        return self.fit(frame).bic(self.noise, self.measured)
