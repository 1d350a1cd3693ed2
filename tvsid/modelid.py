"""Model identification of one measurement: which model of a space, with what added mass."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from frames import KnowledgeBase, KnowledgeBaseError, SlotMissing, Trial
from gap.localize import pure_shape_error
from models.modal import ModalData, ModalDataError, mismatch_message, scale_mismatch
from models.space import beam_space
from search.evidence import within_odds
from search.net import discrimination_net
from search.objectives import KINDS, _response, modal_objective
from search.statobjective import StatisticalObjective, heuristic_estimate
from search.stats import ALPHA, judge, noise_of, select
from search.strategies import best_first, exhaustive, hill_climb

__all__ = ["ALPHA", "DEFAULT_THRESHOLD", "OBJECTIVES", "STRATEGIES", "Estimate", "Evidence",
           "ModelIdentification", "PaperJ", "StatisticalObjective", "apriori_beam",
           "check_sensors", "describe", "identify_model", "load_space", "objective_for",
           "root_of"]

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
            child = Estimate(frame.name, {"mass": mass, "position": None}).frame(kb)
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


@dataclass(frozen=True)
class Estimate:
    """A model of the space at the continuous parameters estimated from one measurement
    (its added mass and position): the one value an estimate is held as.  Its frame (a
    :class:`frames.Trial` child of the model's prototype, in no knowledge base) and its
    beam follow from it."""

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
        """The estimate as a trial child of its model (demons and methods answer as for
        the model, with the estimated values); the knowledge base is left as it is."""
        return Trial(kb[self.model], self.slots(kb))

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
        mass, where = heuristic_estimate(frame, self.measured)
        if self.measured.shapes is None and frame.get("right") != "free":
            mass = _fit_mass(frame, self.measured, self.objective, self.kb)
        estimate = Estimate(frame.name, {"mass": mass, "position": where})
        self.estimates[frame.name] = estimate.added_mass
        return self.objective(estimate.frame(self.kb))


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
    # the noise was read off this judgement's own fits (so the answer's fit is no test)
    untested: bool = field(default=False, repr=False, compare=False)
    testable: bool | None = None  # whether p_value is a test (None: the paper's J)
    untestable_reason: str | None = None  # why not, in one sentence

    KEYS = ("model", "boundary", "added_mass", "J", "evaluations", "exact", "path",
            "strategy", "threshold", "searched", "equivalent", "noise", "chi2", "dof",
            "p_value", "probabilities", "fit_evaluations", "objective", "alpha", "testable",
            "untestable_reason")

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
        mass, where = heuristic_estimate(frame, measured)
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


def shape_pure_error(kb, measured, noise):
    """The shapes' pure error free of every model of the space, when their noise level is
    to be estimated: ``(variance, dof)`` of their residual from the span of the space's
    beam's free-free modes (rigid ones included) at the sensors
    (:func:`gap.localize.pure_shape_error`: any support's shapes are smooth and lie close
    to that span); None when the noise is known or the sensors are too few."""
    if measured.shapes is None or noise.sources["shape"] != "prior":
        return None
    for frame in kb:  # the first model with a beam (the root may lack its ends)
        try:
            beam = frame.get("beam")
        except (SlotMissing, KnowledgeBaseError, ValueError, TypeError):
            continue
        return pure_shape_error(beam.bare().with_ends("free", "free"), measured)
    return None


class Evidence:
    """The statistical judgement (``--objective chi2``, the default): each model at its
    best fit against the measurement's noise (:mod:`search.stats`), the search ordered by
    evidence, the answer by :func:`search.stats.select`, exact when its fit passes at
    ``alpha``.  The noise: the file's, else ``noise_freq`` / ``noise_shape`` (relative),
    else the ``noise`` carried from an earlier estimate (a tracker's), else estimated; the
    first estimate is carried on (:meth:`carry`)."""

    kind = "chi2"

    def __init__(self, *, alpha=ALPHA, noise_freq=None, noise_shape=None, noise=None,
                 noise_prior=None):
        self.alpha, self.stated, self.carried = alpha, (noise_freq, noise_shape), noise
        self.prior = noise_prior

    def noise(self, measured):
        return noise_of(measured, *self.stated, self.prior, otherwise=self.carried)

    def carry(self, identification):
        """Keep the noise estimated in ``identification`` for the measurements after it
        (an instrument's noise: a model judged with a noise read off its own residual
        would always pass, and a change would go unnoticed)."""
        j = identification.judgement
        if self.carried is None and j is not None and j.noise.estimated:
            self.carried = j.noise  # the final one (the gap diagnosis's, when it ran)

    def identify(self, measured, kb, net, strategy, *, previous=None, executor=None):
        """The search by evidence, then the judgement of every model it evaluated."""
        noise = self.noise(measured)
        J = StatisticalObjective(kb, measured, noise)
        if noise.known(measured):
            # the search ends at the first leaf whose fit passes (a model that passes is
            # expanded first, so its children, which contain it, are weighed against it);
            # a leaf that fails is passed over
            def goal(key, value):
                return J.fit(net.frame(key)).p_value(noise, measured) >= self.alpha

            result = STRATEGIES[strategy](net, J, executor=executor, **(
                {} if strategy == "exhaustive" else {"goal": goal}))
        else:
            # a noise still to be estimated cannot stop a search early (the best model
            # seen so far would pass by its own residual): every model of the net is
            # weighed
            result = exhaustive(net, J, executor=executor)
        fits = [J.fit(kb[n]) for n in evaluated_models(result)]  # workers' fits: not shared
        # the answer once the noise is complete (the search's order used provisional
        # levels where they were unknown)
        verdict = select(judge(fits, measured, noise, alpha=self.alpha,
                               pure=shape_pure_error(kb, measured, noise)))
        return self.result(verdict, kb, measured, strategy=strategy, search=result,
                           evaluations=result.evaluations, path=net_path(net, verdict.answer))

    def check(self, kb, net, current, measured, strategy):
        """The current model (an :class:`Estimate`) judged on a new measurement at its
        best fit, with its neighbours in the net (its parent model and its children):
        kept when it is the answer, passes, and that is a test.  (kept,
        ModelIdentification)."""
        name = current.model
        near = [name, *[p for p in net.graph.predecessors(name) if p != net.root],
                *net.graph.successors(name)]
        noise = self.noise(measured)
        J = StatisticalObjective(kb, measured, noise)
        verdict = select(judge([J.fit(kb[n]) for n in near], measured, noise,
                               alpha=self.alpha, pure=shape_pure_error(kb, measured, noise)))
        kept = verdict.answer == name and verdict.passes and verdict.testable
        return kept, self.result(verdict, kb, measured, strategy=strategy,
                                 evaluations=len(near), path=[name], searched=False)

    def gap_noise(self, model, noise_freq, noise_shape):
        """The (frequency, shape) levels the gap diagnosis of ``model``'s misfit uses, or
        None when it is to estimate them afresh (a noise read off the answer's own
        residual leaves its fit untested: a structure outside the space is absorbed into
        the estimate; the diagnosis then reads the noise off the best of its candidates,
        "none" the model as it is, so that one judgement says whether the space lacks an
        effect)."""
        if model.untested:
            return None
        return (model.noise["freq"] or noise_freq, model.noise["shape"] or noise_shape)

    def at_noise(self, model, noise, measured):
        """``model`` (a ModelIdentification of this objective) judged again at ``noise``,
        the final one (the gap diagnosis's, estimated afresh from its candidates): its
        chi-square, p-value, probabilities and equivalents there; the answer stays the
        search's.  A noise read off the answer's own residual (the diagnosis's ``none`` is
        the identified model as it is) leaves its fit no test, and says so."""
        j = judge([r.fitted for r in model.judgement], measured, noise, alpha=self.alpha)
        name = model.model
        rec = j[name]
        why = rec.untestable
        if noise.model == "none" or (noise.discrepancy is not None
                                     and noise.discrepancy.model == "none"):
            what = "noise" if noise.model == "none" else "model discrepancy"
            why = (f"the {what} was estimated from this model's own residual (in the gap "
                   f"diagnosis), so its chi-square equals its degrees of freedom by "
                   f"construction")
        passing = {n: r.bic for n, r in j.records.items() if r.passes(j.alpha)}
        equivalent = ([] if name not in passing else
                      sorted(n for n in within_odds(passing, name) if n != name))
        return replace(model, J=rec.chi2, chi2=rec.chi2, dof=rec.dof, p_value=rec.p_value,
                       exact=rec.passes(j.alpha), equivalent=equivalent,
                       probabilities=j.probabilities, noise=j.noise.to_dict(),
                       threshold=j.critical(name), judgement=j, testable=why is None,
                       untestable_reason=why)

    def result(self, verdict, kb, measured, *, strategy, search=None, evaluations, path,
               searched=True):
        """A :class:`ModelIdentification` of a :class:`search.stats.Verdict`."""
        name, j = verdict.answer, verdict.judgement
        rec = verdict.record
        frame = kb[name]
        boundary, _ = describe(frame, measured)
        added = added_mass_of(frame, rec.fitted, rec.std)
        if verdict.equivalent:  # reported beside the answer, with the probabilities
            log.info("%s: the data cannot tell %s from %s (%s)", measured.source, name,
                     ", ".join(verdict.equivalent), ", ".join(
                         f"P = {j[n].probability:.2f}" for n in [name, *verdict.equivalent]))
        log.info("identified %s (chi2 = %.4g, dof %d, p = %.3g)", name, rec.chi2, rec.dof,
                 rec.p_value)
        return ModelIdentification(
            name, boundary, added, rec.chi2, evaluations, verdict.passes, path, strategy,
            j.critical(name), searched, verdict.equivalent, noise=j.noise.to_dict(),
            chi2=rec.chi2, dof=rec.dof, p_value=rec.p_value, probabilities=j.probabilities,
            fit_evaluations=sum(r.fitted.evaluations for r in j),
            objective=self.kind, alpha=j.alpha, result=search, kb=kb, judgement=j,
            untested=j.estimated_here and self.carried is None, testable=rec.testable,
            untestable_reason=rec.untestable)


class PaperJ:
    """The paper's J (eq. 29, ``--objective relative``; or its kin ``absolute``,
    ``mac``): each model with an added mass at the heuristics' estimate of it, exact when J
    is at most ``threshold``."""

    def __init__(self, kind="relative", *, threshold=DEFAULT_THRESHOLD):
        if kind not in KINDS:
            raise ValueError(f"unknown objective {kind!r}; expected one of {OBJECTIVES}")
        self.kind = kind
        self.threshold = DEFAULT_THRESHOLD if threshold is None else threshold

    def carry(self, identification):
        """Nothing to carry: J knows no noise."""

    def identify(self, measured, kb, net, strategy, *, previous=None, executor=None):
        J = EstimatedObjective(kb, measured, modal_objective(measured, kind=self.kind))
        options = {"threshold": self.threshold, "executor": executor}
        if strategy != "exhaustive" and previous is not None:
            options["previous"] = previous
        result = STRATEGIES[strategy](net, J, **options)
        equivalent = _equivalent(net, result, J, self.threshold, measured)
        boundary, added = describe(result.frame, measured, J.estimates)
        log.info("identified %s (J = %.4g, C = %d)", result.name, result.J,
                 result.evaluations)
        if equivalent:
            log.warning("%s: the data cannot tell %s from %s: each meets the threshold J <= "
                        "%g", measured.source, result.name, ", ".join(equivalent),
                        self.threshold)
        return ModelIdentification(result.name, boundary, added, result.J,
                                   result.evaluations, result.exact, result.path, strategy,
                                   self.threshold, result.searched, equivalent,
                                   objective=self.kind, result=result, kb=kb)

    def check(self, kb, net, current, measured, strategy):
        """The current model at this measurement's heuristic estimate of its added mass:
        kept when its J meets the threshold."""
        name = current.model
        boundary, added = describe(kb[name], measured)
        j = modal_objective(measured, kind=self.kind)(Estimate(name, added).frame(kb))
        kept = j <= self.threshold
        return kept, ModelIdentification(name, boundary, added, j, 1, kept, [name], strategy,
                                         self.threshold, False, [], objective=self.kind,
                                         kb=kb)

    def gap_noise(self, model, noise_freq, noise_shape):
        """J knows no noise: the stated levels (else the gap's defaults)."""
        return (noise_freq, noise_shape)

    def at_noise(self, model, noise, measured):
        """J knows no noise: the identification as it is."""
        return model


def objective_for(kind="chi2", *, threshold=DEFAULT_THRESHOLD, alpha=ALPHA, noise_freq=None,
                  noise_shape=None, noise=None, noise_prior=None):
    """The objective an identification is judged by: :class:`Evidence` for ``"chi2"``,
    else :class:`PaperJ` of that kind."""
    if kind not in OBJECTIVES:
        raise ValueError(f"unknown objective {kind!r}; expected one of {OBJECTIVES}")
    if kind == "chi2":
        return Evidence(alpha=alpha, noise_freq=noise_freq, noise_shape=noise_shape,
                        noise=noise, noise_prior=noise_prior)
    return PaperJ(kind, threshold=threshold)


def identify_model(measured, space="beam", *, strategy="best-first",
                   threshold=DEFAULT_THRESHOLD, kind="chi2", alpha=ALPHA, noise_freq=None,
                   noise_shape=None, noise=None, previous=None, kb=None, executor=None,
                   objective=None):
    """Search the model space for the model that best matches ``measured``.

    ``kind="chi2"`` (the default) judges each model at its best fit against the
    measurement's noise (:class:`Evidence`); the other kinds are the paper's J (eq. 29,
    "relative") judged by ``threshold`` (:class:`PaperJ`).  ``noise`` (a
    :class:`search.stats.Noise`) is used where the file and the statement give none (a
    tracker's carried estimate); ``objective`` (an :class:`Evidence` or :class:`PaperJ`)
    replaces all of those options.

    Returns a :class:`ModelIdentification`.  ``executor`` (any concurrent.futures Executor, a
    Dask client's included) evaluates each expanded node's children concurrently.
    """
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy {strategy!r}; expected one of {list(STRATEGIES)}")
    if objective is None:
        objective = objective_for(kind, threshold=threshold, alpha=alpha,
                                  noise_freq=noise_freq, noise_shape=noise_shape, noise=noise)
    kb = kb if kb is not None else load_space(space)
    root = root_of(kb)
    check_sensors(root, measured)
    check_plausible(kb, measured, space)
    return objective.identify(measured, kb, space_net(kb), strategy, previous=previous,
                              executor=executor)


def evaluated_models(result):
    """Names of the models a search evaluated (from its trace)."""
    names = []
    for step in result.trace:
        names += [n for n, _ in step.get("children", ())]
        if "kept_check" in step:
            names.append(step["kept_check"])
    return list(dict.fromkeys(names))


def net_path(net, name):
    """Model names from the net's root down to ``name``."""
    path = [name]
    while path[0] != net.root:
        path.insert(0, next(iter(net.graph.predecessors(path[0]))))
    return [net.name(k) for k in path]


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
