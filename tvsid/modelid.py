"""Model identification of one measurement: which model of a space, with what added mass."""

from __future__ import annotations

import logging
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from frames import KnowledgeBase, KnowledgeBaseError, SlotMissing
from models.modal import ModalData, ModalDataError, mismatch_message, scale_mismatch
from models.space import beam_space
from search.net import discrimination_net
from search.objectives import KINDS, _response, modal_objective
from search.stats import ALPHA, fit, judge, noise_of
from search.strategies import best_first, exhaustive, hill_climb

__all__ = ["ALPHA", "DEFAULT_THRESHOLD", "OBJECTIVES", "STRATEGIES", "Estimate",
           "StatisticalObjective", "ModelIdentification", "apriori_beam",
           "check_sensors", "describe",
           "identify_model", "load_space", "root_of"]

log = logging.getLogger(__name__)

STRATEGIES = {"best-first": best_first, "hill-climb": hill_climb, "exhaustive": exhaustive}
# J (eq. 29, relative) of the true model under the paper's 10% noise on five modes stays
# below 0.12 in 600 seeded trials (tests/search/test_paper_runs.py); ClSpring, outside
# the space, stays above 0.35: 0.2 tells the two apart
DEFAULT_THRESHOLD = 0.2
# "chi2": the statistical judgement (search.stats); the others are eq. (29)'s J and its
# kin, judged by the threshold (the paper's reproductions use "relative")
OBJECTIVES = ("chi2", *KINDS)


def load_space(space):
    """The knowledge base of a model space: ``"beam"`` or a saved knowledge-base file."""
    if space == "beam":
        return beam_space()
    path = Path(space)
    if path.suffix not in (".json", ".toml"):
        raise KnowledgeBaseError(f"unknown model space {space!r}: expected 'beam' or a "
                                 f"knowledge-base file (.json, .toml)")
    return KnowledgeBase.from_file(path)


def root_of(kb):
    roots = [f for f in kb if not f.parents]
    if len(roots) != 1:
        raise KnowledgeBaseError(f"a model space needs exactly one root frame, found "
                         f"{[f.name for f in roots]}")
    return roots[0]


def check_sensors(root, measured):
    """The measurement's sensors lie on the space's beam (the models are asked for their
    responses there, as a message argument; nothing is written into the space)."""
    warning = measured.unresolvable_warning()
    if warning:
        log.warning(warning)
    if measured.positions is not None:
        length = root.get("length")
        if isinstance(length, bool) or not isinstance(length, int | float) or not length > 0:
            raise KnowledgeBaseError(f"model space root {root.name!r}: length must be a "
                                     f"positive number (m), got {length!r}")
        measured.check_layout(length)


def check_plausible(kb, measured, space="beam"):
    """Every model of the space has a response, and the measurement is of a structure
    the space models: some frequency of it lies within a factor 2 of the same mode of
    some model (each at its prototype values), else a ModalDataError naming the likely
    cause (:func:`models.modal.scale_mismatch`): a noise estimated off a 1000-fold misfit
    would otherwise call a model exact.  A model whose slots make no beam (a length
    "long", an end "glued", a million elements) is a KnowledgeBaseError naming it."""
    model_hz = []
    for frame in kb:
        try:
            md = _response(frame, "modal", measured)
        except SlotMissing:  # an abstract frame (no ends yet) has no response
            continue
        except Exception as exc:  # noqa: BLE001 - below: only a space file's own code
            if space == "beam" and not isinstance(exc, ValueError | ArithmeticError):
                raise  # the library's own space: a programming error stays visible
            raise KnowledgeBaseError(f"{space}: model {frame.name!r} has no response "
                                     f"({type(exc).__name__}: {str(exc)[:200]})") from None
        if isinstance(md, ModalData):
            model_hz.append(md.frequencies_hz.tolist())
    factor = scale_mismatch(measured.frequencies_hz, model_hz)
    if factor is not None:
        raise ModalDataError(mismatch_message(measured.source, factor, "every model"))


def _estimate(frame, measured):
    """The heuristic (mass kg, position m or None) of a frame with an added mass."""
    if measured.shapes is not None or frame.get("right") == "free":
        mass, where = frame.send("estimate_mass", measured)
        return float(mass), None if where is None else float(where)
    return float(frame.get("added_mass")), None  # frequencies cannot place the mass


def _fit_mass(frame, measured, objective, kb):
    """The added mass (kg) of ``frame``, at the frame's own position, that minimises J
    on frequency-only data (where no heuristic can place the mass, the prototype's value
    was used before: a supported beam with a mass then looked unlike one frequency of a
    mass-loaded beam, and the plain beam was called exact alone).  A scan of 0..2 beam
    masses, then bounded Brent's method around the best point."""
    from scipy.optimize import minimize_scalar

    beam_mass = frame.get("beam").bare().mass
    cache = {}

    def J(mass):
        mass = float(round(mass, 12))
        if mass not in cache:
            with Estimate(frame.name, {"mass": mass, "position": None}).frame(kb) as child:
                cache[mass] = float(objective(child))
        return cache[mass]

    grid = np.concatenate([[0.0], beam_mass * np.geomspace(1e-3, 2.0, 24)])
    values = [J(m) for m in grid]
    i = int(np.argmin(values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    res = minimize_scalar(J, bounds=(lo, hi), method="bounded", options={"xatol": 1e-6})
    return float(res.x) if res.fun < values[i] else float(grid[i])


def _has_mass(frame):
    try:
        return bool(frame.get("added_mass")) and frame.understands("estimate_mass")
    except SlotMissing:
        return False


def apriori_beam(frame, added_mass=None):
    """The identified model's beam with its added mass replaced by the estimate
    ``{"mass": kg, "position": m}`` (position None: the model's own)."""
    beam = frame.get("beam")
    if not added_mass:
        return beam
    others = tuple(a for a in beam.attachments if a.mass == 0)
    default = [a for a in beam.attachments if a.mass > 0]
    where = added_mass["position"]
    if where is None:
        where = default[0].position if default else beam.length
    return replace(beam, attachments=others).with_mass(float(where), float(added_mass["mass"]))


@contextmanager
def transient(kb, model, slots):
    """A child frame of ``model`` with ``slots`` set, outside the space, for the length of
    a ``with`` block (a unique name, so concurrent evaluations never collide)."""
    name = f"{model}~estimate~{uuid.uuid4().hex[:12]}"
    child = kb.create(name, [model], slots=dict(slots) | {"in_space": False})
    try:
        yield child
    finally:
        kb.delete(child.name)


@dataclass(frozen=True)
class Estimate:
    """A model of the space at the continuous parameters estimated from one measurement
    (its added mass and position): the one value an estimate is held as.  Its frame (a
    transient child of the model's prototype) and its beam follow from it."""

    model: str
    added_mass: dict | None = None  # {"mass": kg, "position": m or None}

    def slots(self, kb):
        if not self.added_mass:
            return {}
        out = {"added_mass": self.added_mass["mass"]}
        if self.added_mass.get("position") is not None:
            out["mass_position_fraction"] = (self.added_mass["position"]
                                             / kb[self.model].get("length"))
        return out

    def frame(self, kb):
        """The estimate as a transient child frame of its model (demons and methods answer
        as for the model, with the estimated values); removed afterwards."""
        return transient(kb, self.model, self.slots(kb))

    def beam(self, kb):
        """The estimate's beam: the model's, its added mass replaced by the estimate."""
        return apriori_beam(kb[self.model], self.added_mass)


class EstimatedObjective:
    """J of a model evaluated with its heuristic estimates: a model with an added mass is
    judged with the mass and position the paper's heuristics read off the measurement
    (eq. 61, node shift), not with its prototype values, each an :class:`Estimate`."""

    def __init__(self, kb, measured, objective):
        self.kb, self.measured, self.objective = kb, measured, objective
        self.estimates = {}

    def __call__(self, frame):
        if not _has_mass(frame):
            return self.objective(frame)
        mass, where = _estimate(frame, self.measured)
        if self.measured.shapes is None and frame.get("right") != "free":
            mass = _fit_mass(frame, self.measured, self.objective, self.kb)
        estimate = Estimate(frame.name, {"mass": mass, "position": where})
        self.estimates[frame.name] = estimate.added_mass
        with estimate.frame(self.kb) as child:
            return self.objective(child)


def continuous_parameters(frame):
    """A model frame's continuous parameters: its ``continuous`` slot, a list of
    ``[slot, low, high]`` or ``[slot, low, high, "log"]`` in the slot's units (none when
    it has no such slot)."""
    try:
        spec = frame.get("continuous")
    except SlotMissing:
        return []
    out = []
    for p in spec or ():
        if (not isinstance(p, (list, tuple)) or len(p) not in (3, 4)
                or not isinstance(p[0], str) or not all(isinstance(v, (int, float))
                                                        for v in p[1:3])
                or not p[1] < p[2] or (len(p) == 4 and (p[3] != "log" or p[1] <= 0))):
            raise KnowledgeBaseError(f"frame {frame.name!r}: each 'continuous' entry must "
                                     f"be [slot, low, high] or [slot, low, high, 'log'] with "
                                     f"low < high (and low > 0 for log), got {p!r}")
        out.append(tuple(p))
    return out


class StatisticalObjective:
    """-2 ln(evidence) (BIC) of a model frame at its best-fit continuous parameters, the
    measurement's noise weighing its residuals (:mod:`search.stats`).  The heuristics
    (eq. 61, the node shift of Fig. 9) seed each fit, and so does the parent's point (a
    mass of zero).  Each model is fitted once; the fits are kept by model name."""

    def __init__(self, kb, measured, noise):
        self.kb, self.measured, self.noise = kb, measured, noise
        self.fits = {}

    def seeds(self, frame, parameters):
        names = [p[0] for p in parameters]
        proto = {n: frame.get(n) for n in names}
        seeds = [tuple(0.0 if n in ("added_mass",) else proto[n] for n in names)]
        if "added_mass" in names and frame.understands("estimate_mass") and (
                self.measured.shapes is not None or frame.get("right") == "free"):
            mass, where = _estimate(frame, self.measured)
            guess = dict(proto, added_mass=mass)
            if where is not None and "mass_position_fraction" in names:
                guess["mass_position_fraction"] = where / frame.get("length")
            seeds.insert(0, tuple(guess[n] for n in names))
            if "mass_position_fraction" in names:  # the mirror image: same frequencies
                mirror = dict(guess, mass_position_fraction=1 - guess["mass_position_fraction"])
                seeds.append(tuple(mirror[n] for n in names))
        return seeds

    def fit(self, frame):
        if frame.name in self.fits:
            return self.fits[frame.name]
        parameters = continuous_parameters(frame)
        names = [p[0] for p in parameters]
        measured = self.measured

        def evaluate(values):
            if not values:
                return _response(frame, "response", measured)
            with transient(self.kb, frame.name, dict(zip(names, values, strict=True))) as c:
                return _response(c, "response", measured)

        result = fit(frame.name, evaluate, measured, self.noise, parameters,
                     self.seeds(frame, parameters) if parameters else ())
        self.fits[frame.name] = result
        return result

    def __call__(self, frame):
        # unknown noise levels: provisionally the other's (or 1%); the judgement afterwards
        # estimates them, and orders the models again
        return self.fit(frame).bic(self.noise, self.measured)


def added_mass_of(frame, fit, std=None):
    """The added mass of a fitted model: ``{"mass": kg, "position": m, "mass_std",
    "position_std"}`` (None for a model without one)."""
    if "added_mass" not in fit.values:
        return None
    std = std or {}
    L = frame.get("length")
    if "mass_position_fraction" in fit.values:
        where = fit.values["mass_position_fraction"] * L
        p_std = std.get("mass_position_fraction")
        p_std = None if p_std is None else p_std * L
    else:
        where, p_std = frame.get("mass_position_fraction") * L, None
    return {"mass": fit.values["added_mass"], "position": float(where),
            "mass_std": std.get("added_mass"), "position_std": p_std}


@dataclass(frozen=True)
class ModelIdentification:
    """Which model of the space a measurement is, and what the search cost.

    ``to_dict()`` holds exactly the keys of ``tvsid identify --json``; the search's own
    result and the knowledge base it ran on are kept beside, for the parameter ID.
    """

    model: str
    boundary: dict
    added_mass: dict | None  # {"mass": kg, "position": m or None}
    J: float
    evaluations: int  # C of eqs. (22)-(23)
    exact: bool
    path: list
    strategy: str
    threshold: float
    searched: bool
    equivalent: list  # models the data cannot tell from this one
    # the statistical judgement (None under the paper's threshold objectives)
    noise: dict | None = None  # {"freq", "shape", "source", ...}
    chi2: float | None = None
    dof: int | None = None
    p_value: float | None = None
    probabilities: dict | None = None  # model -> posterior probability, over those evaluated
    fit_evaluations: int = 0  # model calls of the parameter fits (not counted in C)
    objective: str = "chi2"
    alpha: float | None = None
    result: object = field(default=None, repr=False, compare=False)  # the SearchResult
    kb: object = field(default=None, repr=False, compare=False)
    judgement: object = field(default=None, repr=False, compare=False)

    KEYS = ("model", "boundary", "added_mass", "J", "evaluations", "exact", "path",
            "strategy", "threshold", "searched", "equivalent", "noise", "chi2", "dof",
            "p_value", "probabilities", "fit_evaluations", "objective", "alpha")

    def to_dict(self):
        return {k: getattr(self, k) for k in self.KEYS}

    @property
    def frame(self):
        """The identified model's frame."""
        return self.kb[self.model]


def describe(frame, measured, estimates=None):
    """Boundary and added mass of an identified model frame (heuristic mass estimate)."""
    def side(name):
        try:
            spring = frame.get(f"{name}_spring")
        except SlotMissing:
            spring = 0
        return "spring" if spring else frame.get(name)

    added = None
    if estimates and frame.name in estimates:
        added = dict(estimates[frame.name])
    elif _has_mass(frame):
        mass, where = _estimate(frame, measured)
        added = {"mass": mass, "position": where}
    return {"left": side("left"), "right": side("right")}, added


def space_net(kb):
    """The discrimination net of a model space's knowledge base (its root's
    ``net_parameters`` in search order)."""
    root = root_of(kb)
    try:
        parameters = [tuple(p) for p in root.get("net_parameters")]
    except SlotMissing:
        raise KnowledgeBaseError(f"model space root {root.name!r} has no 'net_parameters' "
                                 f"slot (the distinguishing parameters v_j in search "
                                 f"order)") from None
    return discrimination_net(kb, parameters, root=root.name)


def identify_model(measured, space="beam", *, strategy="best-first",
                   threshold=DEFAULT_THRESHOLD, kind="chi2", alpha=ALPHA, noise_freq=None,
                   noise_shape=None, noise=None, previous=None, kb=None, executor=None):
    """Search the model space for the model that best matches ``measured``.

    ``kind="chi2"`` (the default) judges each model at its best fit against the
    measurement's noise (:mod:`search.stats`): the search orders models by evidence and
    goes down to a leaf, the answer is exact when its fit passes at significance
    ``alpha``, and probabilities are given over the models evaluated.  The noise is the
    file's, else ``noise_freq`` / ``noise_shape`` (relative), else estimated.  The other
    kinds are the paper's J (eq. 29, "relative") judged by ``threshold``.  ``noise`` (a
    :class:`search.stats.Noise`) overrides all that (the tracker's carried estimate).

    Returns a :class:`ModelIdentification`.  ``executor`` (any concurrent.futures Executor, a
    Dask client's included) evaluates each expanded node's children concurrently.
    """
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy {strategy!r}; expected one of {list(STRATEGIES)}")
    if kind not in OBJECTIVES:
        raise ValueError(f"unknown objective {kind!r}; expected one of {OBJECTIVES}")
    kb = kb if kb is not None else load_space(space)
    root = root_of(kb)
    check_sensors(root, measured)
    check_plausible(kb, measured, space)
    net = space_net(kb)
    if kind == "chi2":
        if noise is None:
            noise = noise_of(measured, noise_freq, noise_shape)
        return _identify_statistically(measured, kb, net, strategy, alpha, noise, executor)
    threshold = DEFAULT_THRESHOLD if threshold is None else threshold
    J = EstimatedObjective(kb, measured, modal_objective(measured, kind=kind))
    options = {"threshold": threshold, "executor": executor}
    if strategy != "exhaustive" and previous is not None:
        options["previous"] = previous
    result = STRATEGIES[strategy](net, J, **options)
    equivalent = _equivalent(net, result, J, threshold, measured)
    boundary, added = describe(result.frame, measured, J.estimates)
    log.info("identified %s (J = %.4g, C = %d)", result.name, result.J, result.evaluations)
    if equivalent:
        log.warning("%s: the data cannot tell %s from %s: each meets the threshold J <= %g",
                    measured.source, result.name, ", ".join(equivalent), threshold)
    return ModelIdentification(result.name, boundary, added, result.J, result.evaluations,
                               result.exact, result.path, strategy, threshold,
                               result.searched, equivalent, objective=kind, result=result,
                               kb=kb)


def evaluated_models(result):
    """Names of the models a search evaluated (from its trace)."""
    names = []
    for step in result.trace:
        names += [n for n, _ in step.get("children", ())]
        if "kept_check" in step:
            names.append(step["kept_check"])
    return list(dict.fromkeys(names))


def _identify_statistically(measured, kb, net, strategy, alpha, noise, executor):
    """The search by evidence, then the judgement of every model it evaluated."""
    J = StatisticalObjective(kb, measured, noise)
    if noise.known(measured):
        # the search ends at the first leaf whose fit passes (a model that passes is
        # expanded first, so its children, which contain it, are weighed against it); a
        # leaf that fails is passed over
        def goal(key, value):
            return J.fit(net.frame(key)).p_value(noise, measured) >= alpha

        result = STRATEGIES[strategy](net, J, executor=executor,
                                      **({} if strategy == "exhaustive" else {"goal": goal}))
    else:
        # a noise still to be estimated cannot stop a search early (the best model seen so
        # far would pass by its own residual): every model of the net is weighed
        result = exhaustive(net, J, executor=executor)
    fits = [J.fit(kb[n]) for n in evaluated_models(result)]  # workers' fits are not shared
    # the answer: the most probable model evaluated, once the noise is complete (the
    # search's order used provisional levels where they were unknown)
    verdict = judge(fits, measured, noise, alpha=alpha)
    return from_judgement(verdict, kb, measured, strategy=strategy, result=result,
                          evaluations=result.evaluations, path=net_path(net, verdict.best))


def net_path(net, name):
    """Model names from the net's root down to ``name``."""
    path = [name]
    while path[0] != net.root:
        path.insert(0, next(iter(net.graph.predecessors(path[0]))))
    return [net.name(k) for k in path]


def from_judgement(verdict, kb, measured, *, strategy, result=None, evaluations, path,
                   searched=True):
    """A :class:`ModelIdentification` of a :class:`search.stats.Judgement`."""
    name = verdict.best
    frame = kb[name]
    f = verdict.fits[name]
    boundary, _ = describe(frame, measured)
    added = added_mass_of(frame, f, verdict.std[name])
    if verdict.equivalent:  # reported beside the answer, with the probabilities
        log.info("%s: the data cannot tell %s from %s (%s)", measured.source, name,
                    ", ".join(verdict.equivalent), ", ".join(
                        f"P = {verdict.probabilities[n]:.2f}"
                        for n in [name, *verdict.equivalent]))
    log.info("identified %s (chi2 = %.4g, dof %d, p = %.3g)", name, verdict.chi2[name],
             verdict.dof[name], verdict.p_value[name])
    return ModelIdentification(
        name, boundary, added, verdict.chi2[name], evaluations, verdict.passes, path,
        strategy, verdict.critical(), searched, verdict.equivalent,
        noise=verdict.noise.to_dict(), chi2=verdict.chi2[name], dof=verdict.dof[name],
        p_value=verdict.p_value[name], probabilities=dict(verdict.probabilities),
        fit_evaluations=sum(x.evaluations for x in verdict.fits.values()),
        objective="chi2", alpha=verdict.alpha, result=result, kb=kb, judgement=verdict)


def _equivalent(net, result, J, threshold, measured):
    """The models the data cannot tell from an exact answer: every model the search
    evaluated that meets the threshold too, and, on frequency-only data, the answer's
    children (which contain it: a mass tending to zero), each at its best-fit mass.  The
    children's evaluations are not counted in C (the search's cost, eqs. 22-23)."""
    if not result.exact:
        return []
    seen = {}
    for step in result.trace:
        for name, value in step.get("children", ()):
            seen.setdefault(name, value)
    if measured.shapes is None:
        kids = [k for k in net.children(result.key, len(result.path) - 1)
                if net.name(k) != result.name and net.name(k) not in seen]
        for k in kids:
            seen[net.name(k)] = J(net.frame(k))
    return sorted(name for name, value in seen.items()
                  if name != result.name and value <= threshold)
