"""Which unmodelled effect causes the gap, and how far it shrinks once added.

Read top-down; each step is public, takes records and returns one::

    prepare(nominal, measured, ...)       -> Problem        the checked inputs, the noise
    localize(problem)                     -> Localization   where the nominal misses
    candidates(problem, localization)     -> [Effect]       the effects that apply here
    fit(problem, effects, localization)   -> Fits           each fitted (pairs when needed)
    judge(problem, fits)                  -> GapJudgement   the search.stats judgement
    select(judged)                        -> GapVerdict     the one odds rule
    report(problem, localization, fits, verdict) -> Diagnosis

Each candidate effect of the library is fitted on the training modes (the lower ones) and
scored on the held-out modes (by default the highest third): an effect that is real
predicts modes it was not fitted to.  The candidates are judged by the statistics of
identification (:mod:`search.stats`): each one's chi-square over every mode in the
measurement's noise (the file's, stated, or estimated from the best-fitting candidate),
its p-value, and BIC probabilities over all candidates.  ``none`` when the nominal model
passes at significance ``alpha``; otherwise the simplest of the most probable candidates
that pass (:func:`search.stats.select`); when no single effect passes (or the noise is
estimated: a noise read off the best single would absorb a second effect), pairs are
fitted with all their parameters free together (started from the singles' fits and from
the localization); ``unexplained`` when none passes.  With the noise estimated, an effect
must also predict its held-out modes (Chow's predictive F test, free of the noise level)
and its shapes must pass the lack-of-fit test against their pure error (the measured
shapes' residual from the nominal model's modes); frequencies more precise than shapes
get a level of their own, and the fits are then redone in those weights.  With fewer
than three modes nothing is held out: the evidence alone decides, and the report says
so.  Candidates the data cannot tell apart (frequency-only data: a tip mass and a root
spring) are listed as ``equivalent``, with their probabilities.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import stats as _st
from scipy.optimize import minimize_scalar

from models.beam import Beam, elements_for
from models.cache import ModelCache
from models.measured.bending import set_aside
from models.modal import ModalData, aliased_modes, mismatch_message, scale_mismatch
from models.sensitivity import modal_sensitivities
from search.evidence import EQUIVALENT_ODDS, within_odds
from search.forked import forked_map
from search.noise import MODEL_PRECISION, Noise, discrepancy_of, lack_of_fit, noise_of
from search.stats import ALPHA, Candidate, Fitted, Judgement, from_unit, respond
from search.stats import fit as fit_candidate
from search.stats import judge as judge_fits
from search.stats import select as select_answer

from .effects import EFFECTS, effect_space, effects_of
from .localize import gap_terms, pure_shape_error, residual_forces, strain_energy_change

__all__ = ["NONE_LEVEL", "Diagnosis", "DiagnosisError", "Fits", "GapJudgement", "GapVerdict",
           "Localization", "Problem", "Trained", "candidates", "check_nominal", "diagnose",
           "fit", "judge", "localize", "needs_pairs", "prepare", "report", "select"]

log = logging.getLogger(__name__)

NONE_LEVEL = 2.0  # a nominal gap below 2 noise units is "within measurement noise"
# the scan a training fit starts from, in each parameter's unit box: a located effect at
# eleven positions (the ends included) by LEVELS of its second parameter, any other at
# SCAN of its first; least squares refines the best two points
LEVELS = (0.1, 0.3, 0.5, 0.7, 0.9)
SCAN = tuple(np.linspace(0.02, 0.98, 9))
# where a frequency-only diagnosis reads its models' shapes (fractions of the length):
# the ends and three points at irrational fractions, so that no mode is zero at them all
FREQUENCY_ONLY_POINTS = np.array([0.0, 1 / math.e, 1 / math.pi + 0.3, 1 / math.sqrt(2) + 0.2,
                                  1.0])


class DiagnosisError(ValueError):
    """A diagnosis that the data or the options given cannot support."""


@dataclass
class Diagnosis:
    """The answer of :func:`diagnose`; :meth:`to_dict` is ``tvsid gap --json``.

    - ``nominal``: the nominal beam, described; ``length`` its length (m);
    - ``modes_used``: ``{"train": [...], "heldout": [...]}``, 1-based mode numbers;
    - ``gap_before`` / ``gap_after``: the RMS gap (noise units) on the training and the
      held-out modes, of the nominal and of the answer's model;
    - ``where``: the localization (``modes`` carrying the gap, the residual-force
      ``position`` ``{"x", "uncertainty"}`` in m, ``per_mode`` errors, ``aliased`` mode
      pairs);
    - ``effect``: the vocabulary's name (``none``, ``unexplained``, an effect or ``a+b``);
      ``location`` (m) where it acts, ``parameters`` its fitted values (SI, by name; an
      end effect's ``end``), ``uncertainty`` their standard errors, ``location_interval``
      a two-sigma interval of a located effect's position, ``location_alternatives`` the
      mirrored positions (m) the data cannot tell from it (a crack at x and at L - x of
      a beam whose ends are alike: within posterior odds 10), ``at_bound`` whether a
      parameter ended at its bound;
    - ``shrink_heldout``: 1 - held-out gap after / before;
    - ``ranking``: every candidate, most probable first: ``effect`` (label),
      ``heldout_after``, ``parameters``, ``probability``, ``p_value``, ``passes``;
    - ``noise``: the noise used (:meth:`search.noise.Noise.to_dict`); ``probabilities``
      by candidate label; ``equivalent``: the passing labels the data cannot tell from the
      answer; ``p_value``: the answer's; ``evidence_only``: nothing was held out;
      ``testable``: whether that p-value is a test, ``untestable_reason`` why not;
      ``location_likelihood``: with fewer than three modes or frequencies alone, per
      located candidate, ``[[x (m), relative likelihood], ...]`` along the beam;
    - ``set_aside``: the measured modes that are not bending modes, each
      ``{"mode", "frequency_hz", "kind", "reason"}``, ``mode`` its number in the
      measurement given (:func:`models.measured.bending.set_aside`);
    - ``verdict`` (the :class:`GapVerdict`), ``beam`` (the nominal grown by the effect,
      None when none explains), ``profile`` (x, residual-force profile, growth) and
      ``strain_energy`` (element mid-points, change) for plots.
    """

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
    noise: dict | None = None
    probabilities: dict = field(default_factory=dict)
    uncertainty: dict = field(default_factory=dict)
    location_interval: list | None = None
    location_alternatives: list = field(default_factory=list)
    at_bound: bool = False
    p_value: float | None = None
    evidence_only: bool = False
    testable: bool = True
    untestable_reason: str | None = None
    location_likelihood: dict = field(default_factory=dict)
    verdict: GapVerdict | None = field(default=None, repr=False)
    beam: Beam | None = None
    profile: tuple | None = None
    strain_energy: tuple | None = None
    length: float | None = None
    calibration: dict | None = None  # a change from a reference: what it fixed
    reference: dict | None = None  # ... its file, the mode pairs used
    set_aside: list = field(default_factory=list)  # modes that are not bending modes

    def to_dict(self):
        """The JSON object of ``tvsid gap --json`` (exactly its keys)."""
        return {"nominal": self.nominal, "modes_used": self.modes_used,
                "gap_before": self.gap_before, "where": self.where, "effect": self.effect,
                "location": self.location, "parameters": self.parameters,
                "gap_after": self.gap_after, "shrink_heldout": self.shrink_heldout,
                "ranking": self.ranking, "noise": self.noise,
                "probabilities": self.probabilities, "equivalent": self.equivalent,
                "uncertainty": self.uncertainty, "location_interval": self.location_interval,
                "location_alternatives": self.location_alternatives,
                "at_bound": self.at_bound, "p_value": self.p_value,
                "evidence_only": self.evidence_only, "testable": self.testable,
                "untestable_reason": self.untestable_reason,
                "location_likelihood": self.location_likelihood,
                "set_aside": self.set_aside,
                **({} if self.calibration is None else {"calibration": self.calibration,
                                                         "reference": self.reference})}


def diagnose(nominal, measured, *, holdout=None, noise_freq=None, noise_shape=None,
             alpha=ALPHA, pairs=True, n_elements=30, executor=None, effects=None,
             library=EFFECTS, cache=None, noise_prior=None, noise=None, reference=None,
             offsets=None):
    """Diagnose the gap between the ``nominal`` Beam and ``measured`` ModalData.

    Only bending modes are diagnosed: a measured mode that is not one (torsion, a shape
    no bending mode of the nominal has, a second mode where the bending sequence holds
    one) is set aside first, with its reason (:func:`models.measured.bending.set_aside`;
    ``offsets``: the sensors' y across the width, m, when some are off the centreline).

    ``reference``: a measurement (ModalData) of the structure's reference state (as built,
    intact): the change since then is diagnosed instead, from the nominal calibrated on it
    (:func:`gap.reference.diagnose_change`; ``noise`` is then the reference's).

    The noise: the file's, else ``noise_freq`` / ``noise_shape`` (relative standard
    deviations), else estimated under ``noise_prior`` (a :class:`search.noise.NoisePrior`;
    default the instrument prior, :data:`search.noise.DEFAULT_PRIOR`); ``noise`` (a
    :class:`search.noise.Noise`, replicates': :func:`search.noise.replicate_noise`) is
    used where the file and the statement give none.  Returns a :class:`Diagnosis`.
    ``executor`` (a concurrent.futures Executor) fits the candidates concurrently.
    ``library``: the candidate effects (:class:`gap.Effect`; default :data:`EFFECTS`;
    add one's own as ``EFFECTS + (mine,)``), taken from the frames of their net
    (:func:`gap.effect_space`).  ``effects`` (names or labels) limits them.
    ``n_elements`` is the fewest elements of every FE model of the diagnosis (the
    localization's too): the mesh grows with the modes measured so that its error stays
    within the model-precision floor (:func:`models.beam.elements_for`).  ``cache``: a
    :class:`models.beam.ModelCache` to share the responses through (one per diagnosis by
    default).  A measurement every frequency of which lies more than a factor 2 from the
    nominal's is refused (:func:`models.modal.scale_mismatch`).
    """
    if reference is not None:
        from .reference import diagnose_change  # calibrates, then diagnoses the shifts

        return diagnose_change(nominal, measured, reference, noise_freq=noise_freq,
                               noise_shape=noise_shape, noise_prior=noise_prior, noise=noise,
                               alpha=alpha, n_elements=n_elements, library=library,
                               holdout=holdout, pairs=pairs, executor=executor,
                               effects=effects, cache=cache)
    measured, aside = bending_modes(nominal, measured, offsets, cache)
    problem = prepare(nominal, measured, holdout=holdout, noise_freq=noise_freq,
                      noise_shape=noise_shape, alpha=alpha, pairs=pairs,
                      n_elements=n_elements, effects=effects, library=library, cache=cache,
                      noise_prior=noise_prior, noise=noise)
    found = localize(problem)
    effects = candidates(problem, found)
    fits = fit(problem, effects, found, executor=executor)
    judged = judge(problem, fits)
    full = judged.judgement.noise
    if problem.noise.pooled and full.shape is not None and full.freq != full.shape:
        # the levels estimated apart (frequencies more precise than shapes): the fits,
        # weighted 1:1 while the levels were unknown, are redone in the estimated weights
        # and the levels estimated again; a misfit of the few frequencies would otherwise
        # hide in the many shapes' noise
        problem = problem.reweighted(full)
        fits = fit(problem, effects, found, executor=executor, earlier=fits)
        judged = judge(problem, fits)
    d = report(problem, found, fits, select(judged))
    d.set_aside = aside
    return d


def bending_modes(nominal, measured, offsets=None, cache=None):
    """``(measured's bending modes, the others set aside with their reasons)``, against the
    nominal's bending modes over the measured band and past it; a ModalDataError when no
    mode is left."""
    if measured.shapes is None:
        return measured, []
    x = measured.positions
    n = measured.n_modes + 3
    try:
        base = (cache if cache is not None else ModelCache()).modal_data(
            nominal, elements_for(nominal, n, at_least=30, error=MODEL_PRECISION), n, x)
    except ValueError:  # a nominal past buckling: prepare says so
        return measured, []
    if scale_mismatch(measured.frequencies_hz, [base.frequencies_hz]) is not None:
        return measured, []  # no measurement of this beam: check_nominal says so
    return set_aside(measured, base, offsets=offsets)


@dataclass(frozen=True)
class Problem:
    """The checked inputs of a diagnosis: the ``nominal`` beam, the ``measured`` modes
    split into ``train`` and ``held`` (held-out) indices, the measurement's ``noise``
    (provisional levels weighting the fits where unknown), the candidate ``library``
    (Effects), the model size (``n_model`` modes, ``n_elements``), the shapes' pure error
    ``(variance, dof)`` when the noise is to be estimated, and the response ``cache``."""

    nominal: Beam
    measured: ModalData
    train: tuple
    held: tuple
    noise: Noise
    library: tuple
    n_model: int
    n_elements: int
    alpha: float = ALPHA
    pairs: bool = True
    pure: tuple | None = None
    cache: ModelCache = field(default_factory=ModelCache, repr=False, compare=False)

    @property
    def levels(self):
        """(frequency, shape) noise levels, relative, in which gaps are measured."""
        sf, ss = self.noise.sigmas(self.measured)
        return float(np.median(sf)), 1.0 if ss is None else float(np.median(ss))

    @property
    def positions(self):
        """Where responses are read: the sensors (with frequencies alone, the ends and
        points that no mode of any supports has a node at all of: a clamped-clamped
        beam's ends alone would read every shape as zero)."""
        x = self.measured.positions
        return FREQUENCY_ONLY_POINTS * self.nominal.length if x is None else x

    def response(self, beam, theory="euler"):
        """The FE modal data of ``beam`` at the sensors (raises where it has none)."""
        return self.cache.modal_data(beam, self.n_elements, self.n_model, self.positions,
                                     theory=theory)

    def gap(self, md, modes):
        """The RMS gap (noise units) of ModalData ``md`` on ``modes``; None on no modes."""
        if not list(modes):
            return None
        terms = gap_terms(self.measured, md, modes, *self.levels)
        return math.sqrt(np.mean([t[3] for t in terms])) if terms else math.inf

    def gap_of(self, beam, theory, modes):
        """The gap of ``beam`` on ``modes``; inf where it has no response."""
        md = respond(self.response, beam, theory)
        return math.inf if md is None else self.gap(md, modes)

    def candidate(self, name, make_beam, parameters, theory, parts=1):
        """A :class:`search.stats.Candidate` of the beam ``make_beam(values)``, with its
        eigen-sensitivities (:func:`models.sensitivity.modal_sensitivities`)."""
        def evaluate(values):
            return self.response(make_beam(values), theory)

        def sensitivity(values):
            return modal_sensitivities(make_beam, values, self.n_model, self.positions,
                                       parameters=parameters, theory=theory,
                                       n_elements=self.n_elements, lazy=True,
                                       cache=self.cache)

        return Candidate(name, tuple(parameters), evaluate,
                         sensitivity=sensitivity if parameters else None, parts=parts)

    def reweighted(self, full):
        """This problem weighted by the levels of the completed noise ``full`` (still to
        be estimated afresh by the judgement)."""
        return replace(self, noise=replace(self.noise, guess=(full.freq, full.shape)))


def prepare(nominal, measured, *, holdout=None, noise_freq=None, noise_shape=None,
            alpha=ALPHA, pairs=True, n_elements=30, effects=None, library=EFFECTS,
            cache=None, noise_prior=None, noise=None, discrepancy=True):
    """The :class:`Problem` of a diagnosis, or DiagnosisError for inputs it cannot use:
    the effects known, the noise levels positive, the sensors on the beam, enough modes
    to hold some out, the nominal beam measured (:func:`check_nominal`)."""
    try:
        net = effect_space(tuple(library))
    except ValueError as exc:
        raise DiagnosisError(str(exc)) from None
    known = effects_of(net)
    names = {e.name for e in known} | {e.label for e in known}
    if effects is not None and not set(effects) <= names:
        raise DiagnosisError(f"unknown effects {sorted(set(effects) - names)}; expected "
                             f"some of {sorted(names)}")
    for name, value in (("noise_freq", noise_freq), ("noise_shape", noise_shape)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise DiagnosisError(f"{name} must be a positive finite fraction (the gap is "
                                 f"measured in units of the noise), got {value!r}")
    measured.check_layout(nominal.length)
    train, held = _split(measured, holdout)
    n = measured.n_modes
    try:  # the mesh follows the modes: its error within the model-precision floor
        n_elements = elements_for(nominal, n, at_least=n_elements, error=MODEL_PRECISION)
    except ValueError as exc:  # a nominal past buckling has no modes to judge
        raise DiagnosisError(f"the nominal beam has no response: {exc}") from None
    noise = noise_of(measured, noise_freq, noise_shape, noise_prior, otherwise=noise)
    if discrepancy and noise.sources["freq"] != "prior" and noise.discrepancy is None:
        # the nominal beam theory's own error, estimated beside a known noise (with the
        # noise estimated, its level absorbs it: the two are one variance then)
        noise = replace(noise, discrepancy=discrepancy_of(nominal, measured.frequencies_hz))
    pure = (pure_shape_error(nominal, measured, n_elements=n_elements)
            if not noise.known(measured) else None)
    chosen = tuple(e for e in known if effects is None or e.name in effects
                   or e.label in effects)
    problem = Problem(nominal, measured, tuple(train), tuple(held), noise, chosen, n + 2,
                      n_elements, alpha, pairs, pure,
                      ModelCache() if cache is None else cache)
    check_nominal(nominal, measured, problem.response(nominal))
    return problem


def check_nominal(nominal, measured, response=None):
    """The measurement is of the nominal beam: some frequency lies within a factor 2 of
    the nominal's of the same order (:func:`models.modal.scale_mismatch`), else a
    DiagnosisError naming the likely cause (a beam spec in millimetres says so).
    ``response``: the nominal's ModalData, when it is at hand (else an FE solve)."""
    if response is None:
        response = ModelCache().modal_data(
            nominal, elements_for(nominal, measured.n_modes, at_least=30), measured.n_modes,
            FREQUENCY_ONLY_POINTS * nominal.length)
    factor = scale_mismatch(measured.frequencies_hz, [response.frequencies_hz])
    if factor is not None:
        what = "the nominal beam"
        if nominal.length > 100 or max(nominal.width, nominal.height) > nominal.length:
            what += (f" (length {nominal.length:g} m, width {nominal.width:g} m, height "
                     f"{nominal.height:g} m: millimetres?)")
        raise DiagnosisError(mismatch_message(measured.source, factor, what))


@dataclass(frozen=True)
class Localization:
    """Where the nominal model misses: its gaps (noise units) ``before`` on the training
    and held-out modes and in ``total``, ``where`` (the Diagnosis's), the residual-force
    ``profile`` (x, profile, growth of the error with the mode) and the
    ``strain_energy`` change; ``seeds``: positions (m) to start located effects at."""

    before: tuple
    total: float
    where: dict
    profile: tuple | None
    strain_energy: tuple | None
    seeds: tuple = ()


def localize(problem):
    """The :class:`Localization` of the nominal's misfit: the modes that carry the gap,
    the residual-force location, the strain-energy change, the aliased mode pairs."""
    nominal, measured = problem.nominal, problem.measured
    n = measured.n_modes
    base = problem.response(nominal)
    terms = gap_terms(measured, base, range(n), *problem.levels)
    per_mode = [{"mode": i + 1, "freq_error": e, "mac": m} for i, e, m, _ in terms]
    carrying = [i + 1 for i, *_, c in terms if c > NONE_LEVEL**2]
    rf = residual_forces(nominal, measured, n_elements=problem.n_elements)
    # the nominal's modes that the sensors alias (MAC > 0.9 between them): their pairing
    # with the measurement leans on the frequencies
    aliased = ([] if base.shapes is None or measured.shapes is None else
               [[j + 1, k + 1] for j, k in aliased_modes(base.shapes)])
    where = {"modes": carrying, "position": None if rf is None else
             {"x": rf[2], "uncertainty": rf[3]}, "per_mode": per_mode, "aliased": aliased}
    errs = np.abs([p["freq_error"] for p in per_mode])  # how the gap grows with the mode
    growth = (float(np.polyfit(np.arange(1, len(errs) + 1), errs, 1)[0]) if len(errs) > 1
              else 0.0)
    return Localization((problem.gap(base, problem.train), problem.gap(base, problem.held)),
                        problem.gap(base, range(n)), where,
                        None if rf is None else (rf[0], rf[1], growth),
                        strain_energy_change(nominal, measured, n_elements=problem.n_elements),
                        () if rf is None else (rf[2],))


def candidates(problem, localization):
    """The library's effects that apply to this nominal and measurement (a sensor effect
    needs the sensors' positions); a user's effect whose bounds are bad is refused
    before any fit."""
    measured, nominal = problem.measured, problem.nominal
    out = [e.at_sensors(measured.positions) for e in problem.library
           if not (e.sensors and measured.positions is None)]
    out = [e for e in out if e.applicable(nominal)]
    for e in out:
        try:
            e.parameters_on(nominal)
        except (ValueError, TypeError) as exc:
            raise DiagnosisError(str(exc)) from None
    return out


@dataclass(frozen=True)
class Trained:
    """A candidate (one effect, or a pair: ``effects`` in the order applied) at its fit
    to the training modes: all its ``values``, its ``beam`` (the nominal grown by them),
    its ``train`` and ``heldout`` gaps (noise units)."""

    name: str
    effects: tuple
    values: tuple
    beam: Beam
    train: float
    heldout: float | None = None
    # the search.stats Fitted of that training fit (every mode's residuals at ``values``),
    # when this problem's fit made it: judged as it is, not computed again
    fitted: Fitted | None = field(default=None, repr=False, compare=False)
    # its refit on every mode (:func:`_refitted`), when the task that trained it made that
    refitted: Fitted | None = field(default=None, repr=False, compare=False)

    @property
    def theory(self):
        return "timoshenko" if any(e.theory == "timoshenko" for e in self.effects) else "euler"

    @property
    def label(self):
        return self.effects[-1].label

    def parameters(self, nominal):
        """The :class:`search.stats.Parameter` box on ``nominal`` (a pair's names
        prefixed with each effect's label)."""
        out, beam = [], nominal
        k = 0
        for e in self.effects:
            box = e.parameters_on(beam)
            if len(self.effects) > 1:
                box = tuple(replace(p, name=f"{e.label}: {p.name}") for p in box)
            out += box
            beam = e.apply(beam, list(self.values[k:k + len(box)]))
            k += len(box)
        return tuple(out)

    def apply(self, nominal, values):
        """The beam of this candidate at ``values``."""
        beam, k = nominal, 0
        for e in self.effects:
            m = len(e.parameters)
            beam = e.apply(beam, list(values[k:k + m]))
            k += m
        return beam

    def rank(self):
        """Held-out first; below the noise floor the training fit decides."""
        return (max(self.heldout if self.heldout is not None else self.train, NONE_LEVEL),
                self.train)

    def by_name(self, nominal):
        """The fitted values by parameter name (SI)."""
        return {p.name: float(v) for p, v in zip(self.parameters(nominal), self.values,
                                                 strict=True)}

    @property
    def location(self):
        """Where on the beam the effect acts (m from the left end), or None: the last
        effect's end or position, else the first's."""
        for e, start in reversed(list(zip(self.effects, self._starts(), strict=True))):
            if e.where in ("left", "right"):
                return 0.0 if e.where == "left" else float(self.beam.length)
            if e.located and not e.where:
                return float(self.values[start])
        return None  # along the whole beam, or at both ends: no one place

    def _starts(self):
        out, k = [], 0
        for e in self.effects:
            out.append(k)
            k += len(e.parameters)
        return out


@dataclass(frozen=True)
class Fits:
    """The candidates fitted: ``trained`` (:class:`Trained`, by name) and, per name (and
    "none", the nominal), the :class:`search.stats.Fitted` at the training fit
    (``at_train``) and at the fit to every mode (``full``)."""

    trained: dict[str, Trained]
    at_train: dict[str, Fitted]
    full: dict[str, Fitted]


def fit(problem, effects, localization, *, executor=None, earlier=None):
    """The candidates fitted: each effect on the training modes, then on every mode from
    there; pairs, jointly, when no single one passes (and, the noise estimated, whenever
    the nominal fails: a noise read off the best single would absorb a second effect).
    ``earlier`` (a previous call's :class:`Fits`, in other weights): its singles refitted
    from their scans and their fits, its pairs from their fits."""
    starts = None if earlier is None else {
        n: t.values for n, t in earlier.trained.items() if len(t.effects) == 1}
    singles = sorted(_train_singles(problem, effects, localization, executor, starts),
                     key=Trained.rank)
    fits = _judged_fits(problem, singles, localization.seeds, with_nominal=True)
    earlier_pairs = [] if earlier is None else [t for t in earlier.trained.values()
                                                  if len(t.effects) > 1]
    if earlier_pairs:
        paired = [t for ts in _fan_out(None, lambda t: [_refitted(problem, _joint(
            problem, t, ()), ())], earlier_pairs, {t.name: t.effects for t in earlier_pairs})
                  for t in ts]
    else:
        paired = []
        if needs_pairs(problem, judge(problem, fits).passing):
            paired = _train_pairs(problem, singles, effects, localization.seeds)
    if not paired:
        return fits
    more = _judged_fits(problem, paired, ())
    return Fits({**fits.trained, **more.trained}, {**fits.at_train, **more.at_train},
                {**fits.full, **more.full})


def needs_pairs(problem, passing):
    """Whether pairs are fitted, given the names that pass among the singles: when the
    nominal fails and no single passes -- or, the noise estimated, whenever the nominal
    fails (a noise read off the best single would absorb a second effect).  Never when
    the data leave a pair no degree of freedom (two parameters or more and a scale per
    measured shape: one or two frequencies alone), which it would fit exactly and
    untested."""
    m = problem.measured
    data = m.n_modes * (1 if m.shapes is None else 1 + m.shapes.shape[0])
    scales = 0 if m.shapes is None else m.n_modes
    return problem.pairs and "none" not in passing and data - scales > 2 and (
        problem.noise.estimated or not [n for n in passing if n != "none"])


@dataclass(frozen=True)
class GapJudgement:
    """The candidates judged (:class:`search.stats.Judgement`) and the names that pass."""

    judgement: Judgement
    passing: tuple


def judge(problem, fits):
    """The fits judged together (:func:`search.stats.judge`), and which pass: at
    ``alpha``, its chi-square in the noise and -- the noise estimated (in part), an effect
    and modes held out -- Chow's predictive test too (the noise level cancels): the rise
    of the residual sum of squares from the training fit to the fit of every mode, per
    held-out degree of freedom, against the training fit's per degree of freedom, an F
    variate when the candidate is right (Chow 1960, Econometrica 28(3)).  The candidate
    the noise was read from has its chi-square by construction and takes Chow's test
    alone; with nothing held out it takes none.  The shapes' level estimated, every
    candidate also takes the lack-of-fit test of its shapes against their pure error
    (:func:`search.noise.lack_of_fit`): the noise read off the best of candidates that all
    misfit the shapes would excuse them all."""
    j = judge_fits(list(fits.full.values()), problem.measured, problem.noise,
                   alpha=problem.alpha)
    return GapJudgement(j, tuple(n for n in fits.full if _passes(problem, j, fits, n)))


@dataclass(frozen=True)
class GapVerdict:
    """The diagnosis's answer: the candidate ``chosen`` (a label, or "none"), the
    vocabulary's ``effect`` ("none", "unexplained", a name or "a+b"), the passing
    candidates the data cannot tell from it, and the judgement."""

    chosen: str
    effect: str
    equivalent: list
    judged: GapJudgement

    @property
    def judgement(self):
        return self.judged.judgement

    @property
    def explained(self):
        return self.effect not in ("none", "unexplained")


def select(judged):
    """The answer (:func:`search.stats.select` over the passing candidates): ``none``
    when the nominal passes; else the simplest of the most probable passing effects;
    ``unexplained`` (the most probable effect, which fails) when none passes."""
    j = judged.judgement
    if "none" in judged.passing:  # the others the data cannot tell from it
        criteria = {n: j[n].bic for n in judged.passing}
        return GapVerdict("none", "none", [n for n in within_odds(criteria, "none")
                                           if n != "none"], judged)
    effects = [n for n in judged.passing if n != "none"]
    if not effects:
        best = max((n for n in j.records if n != "none"), key=lambda n: j[n].probability)
        return GapVerdict(best, "unexplained", [], judged)
    v = select_answer(j, passing=effects)
    return GapVerdict(v.answer, _vocabulary(v.answer), v.equivalent, judged)


def report(problem, localization, fits, verdict):
    """The :class:`Diagnosis` of a verdict: the gaps before and after in the completed
    noise, the ranking of every candidate, the answer's parameters and uncertainty."""
    j = verdict.judgement
    measured = problem.measured
    done = problem if j.noise is problem.noise else replace(problem, noise=j.noise)
    base = done.response(problem.nominal)
    before = (done.gap(base, done.train), done.gap(base, done.held))
    ranking = sorted(({"effect": n, "heldout_after": t.heldout,
                       "parameters": t.by_name(problem.nominal),
                       "probability": j[n].probability, "p_value": j[n].p_value,
                       "passes": n in verdict.judged.passing}
                      for n, t in fits.trained.items()), key=lambda r: -r["probability"])
    common = dict(nominal=_describe(problem.nominal),
                  modes_used={"train": [i + 1 for i in problem.train],
                              "heldout": [i + 1 for i in problem.held]},
                  gap_before={"train": before[0], "heldout": before[1]},
                  where=localization.where, profile=localization.profile,
                  strain_energy=localization.strain_energy, length=problem.nominal.length,
                  noise=j.noise.to_dict(), probabilities=j.probabilities,
                  evidence_only=not problem.held, verdict=verdict, ranking=ranking,
                  equivalent=verdict.equivalent, p_value=j[verdict.chosen].p_value,
                  testable=j[verdict.chosen].testable,
                  untestable_reason=_untestable(problem, j, verdict.chosen),
                  location_likelihood=_location_likelihood(problem, j, fits))
    if verdict.chosen == "none":
        return Diagnosis(**common, effect="none", location=None, parameters={},
                         gap_after={"train": before[0], "heldout": before[1]},
                         shrink_heldout=0.0)
    t = fits.trained[verdict.chosen]
    after_md = done.response(t.beam, t.theory)
    after = (done.gap(after_md, done.train), done.gap(after_md, done.held))
    rec = j[verdict.chosen]
    shrink = None if after[1] is None or not before[1] else 1 - after[1] / before[1]
    extra = {}
    if verdict.explained:
        parameters = t.by_name(problem.nominal)
        ends = [e.where for e in t.effects if e.where]
        if ends:
            parameters["end"] = ends[-1] if len(ends) == 1 else ends
        located = [p.name for p in t.parameters(problem.nominal) if p.located]
        interval = None
        if located and rec.std[located[0]] is not None:
            x, s = rec.values[located[0]], rec.std[located[0]]
            interval = [max(0.0, x - 2 * s), min(problem.nominal.length, x + 2 * s)]
        extra = dict(parameters=parameters, location=t.location, beam=t.beam,
                     uncertainty=rec.std, location_interval=interval,
                     location_alternatives=_mirrored(problem, t, rec, j))
    return Diagnosis(**{"parameters": {}, "location": None, **common, **extra},
                     effect=verdict.effect, gap_after={"train": after[0], "heldout": after[1]},
                     shrink_heldout=shrink, at_bound=bool(rec.at_bound),
                     per_mode_after=gap_terms(measured, after_md, range(measured.n_modes),
                                              *done.levels))


# -- the steps' parts, in the order the steps above use them -------------------------------

LIKELIHOOD_POINTS = 41  # positions along the beam of a location likelihood, ends included
LIKELIHOOD_REFINE = 12  # evaluations refining each dip of it


def _location_likelihood(problem, j, fits):
    """Where a located effect could be when the data are few (fewer than three modes, or
    frequencies alone): per located single, its profile likelihood along the beam,
    ``exp(-(chi2(x) - min chi2) / 2)`` in the judgement's noise, its second parameter
    refitted at each position and any further ones held at its fit's values (two
    frequency shifts place a crack on a contour, Cawley & Adams 1979, J. Strain Anal.
    14(2); with one parameter fitted per position they can).  Empty otherwise."""
    if problem.held and problem.measured.shapes is not None:
        return {}
    nominal, out = problem.nominal, {}
    xs = np.linspace(0.0, nominal.length, LIKELIHOOD_POINTS)
    for name, t in fits.trained.items():
        e = t.effects[0]
        if len(t.effects) > 1 or not e.located or len(e.parameters) < 2:
            continue
        box = e.parameters_on(nominal)
        rest = list(t.values[2:])

        def make(values, x=0.0, e=e, rest=rest):
            return e.apply(nominal, [x, values[0], *rest])

        def chi2_at(x, name=name, box=box, make=make, t=t, e=e):
            c = problem.candidate(name, lambda v: make(v, x), box[1:2], e.theory)
            f = fit_candidate(c, problem.measured, j.noise, seeds=[(t.values[1],)],
                              grid=True, starts=1, jacobian=False)
            return f.chi2(j.noise, problem.measured)

        chi2 = [chi2_at(x) for x in xs]
        # each dip of the grid refined to its bottom: few precise frequencies place a
        # crack on a contour crossing far narrower than the grid's spacing
        points = dict(zip(xs.tolist(), chi2, strict=True))
        for i in range(1, len(xs) - 1):
            if chi2[i] <= chi2[i - 1] and chi2[i] <= chi2[i + 1]:
                r = minimize_scalar(chi2_at, bounds=(xs[i - 1], xs[i + 1]), method="bounded",
                                    options={"maxiter": LIKELIHOOD_REFINE,
                                             "xatol": 1e-3 * nominal.length})
                points[float(r.x)] = float(r.fun)
        low = min(points.values())
        out[name] = [[float(x), float(math.exp(-0.5 * (c - low)))]
                     for x, c in sorted(points.items())]
    return out


def _mirrored(problem, trained, rec, j):
    """The mirrored position of a located single effect, refitted there, when the data
    cannot tell it from the fit (its chi-square within 2 ln of the posterior odds
    :data:`search.evidence.EQUIVALENT_ODDS`: the same parameters, so the same penalty);
    on a beam whose ends are alike a crack at x and at L - x give one spectrum, and
    noisy shapes may not tell them apart either.  [] otherwise."""
    nominal = problem.nominal
    if len(trained.effects) != 1 or not trained.effects[0].located or \
            nominal.left != nominal.right:
        return []
    x = trained.location
    if abs(nominal.length - 2 * x) < 0.1 * nominal.length:
        return []  # mid-span: its own mirror
    values = list(rec.fitted.values[p.name] for p in trained.parameters(nominal))
    values[0] = nominal.length - x
    mirror = replace(trained, values=tuple(values), beam=trained.apply(nominal, values))
    f = _refit(problem, mirror)
    if abs(f.values[rec.fitted.parameters[0].name] - (nominal.length - x)) > \
            0.1 * nominal.length:
        return []  # the refit went back to the first position
    chi2 = f.chi2(j.noise, problem.measured)
    return [float(f.values[rec.fitted.parameters[0].name])] \
        if chi2 - rec.chi2 < 2 * math.log(EQUIVALENT_ODDS) else []


def _split(measured, holdout):
    """The (train, held-out) mode indices: the highest third held out by default; with
    fewer than three modes nothing (the evidence alone decides)."""
    n = measured.n_modes
    if n < 3:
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


def _train_singles(problem, effects, localization, executor, starts):
    """Each effect fitted on the training modes (over the machine's cores, or through
    ``executor`` when given), scored on the held-out ones and refitted on every mode
    (:func:`_refitted`); ``starts``: {label: values} of earlier fits to refit from.  An
    effect that extends another (rotary_mass: added_mass's position and mass, and a
    radius) starts where that one ended, its further parameters at their lower quarter,
    instead of a scan of its own, and is refitted from that one's refit too: the two are
    one task."""
    parent = _parents(effects)
    chains = _chains(effects, parent)
    seeds = localization.seeds

    def train(effect, first=None):  # first: the fit of the effect it extends
        if starts is not None:
            return _train(problem, effect, seeds, starts.get(effect.label))
        if first is None:
            return _train(problem, effect, seeds)
        return _train(problem, effect, scan=False,
                      start=_extended(problem.nominal, effect, first.values))

    def chain(members):
        first = train(members[0])
        out = [first, *(train(k, first) for k in members[1:])]
        out = [replace(t, heldout=problem.gap_of(t.beam, t.theory, problem.held)) for t in out]
        return _refitted_chain(problem, out, seeds, parent)

    costs = [sum(_model_calls(problem, e, seeds, starts is not None or e.label not in parent)
                 for e in c) for c in chains]
    done = {t.name: t for ts in _fan_out(executor, chain, chains,
                                         {e.label: (e,) for e in effects}, costs) for t in ts}
    return [done[e.label] for e in effects]


def _judged_fits(problem, trained, seeds, with_nominal=False):
    """:class:`Fits` of ``trained`` candidates: each at its training fit and on every mode
    (its ``refitted``, else refitted here: :func:`_refitted`, an effect and the one
    extending it in turn, as one task of a forked map)."""
    at_train, full = {}, {}
    if with_nominal:
        md = problem.response(problem.nominal)
        at_train["none"] = full["none"] = fit_candidate(
            Candidate("none", (), lambda v: md), problem.measured, problem.noise)
    for t in trained:
        at_train[t.name] = t.fitted or _refit(problem, t, refit=False)
    parent = _parents([t.effects[-1] for t in trained if len(t.effects) == 1])

    todo = [t for t in trained if t.refitted is None]
    chains = _chains(todo, parent, name=lambda t: t.name)
    done = {t.name: t.refitted for t in trained if t.refitted is not None}
    done.update((t.name, t.refitted) for ts in _fan_out(
        None, lambda c: _refitted_chain(problem, c, seeds, parent), chains,
        {t.name: t.effects for t in todo}) for t in ts)
    # the parents first, then the candidates that extend them (the judgement's order)
    for children in (False, True):
        full.update((t.name, done[t.name]) for t in trained if (t.name in parent) == children)
    return Fits({t.name: t for t in trained}, at_train, full)


def _train_pairs(problem, singles, effects, seeds, firsts=3):
    """Each of the best ``firsts`` singles grown by a second effect (any: a root spring
    alone ranks near the bottom beside a tip mass), both effects' parameters fitted
    together on the training modes from the two singles' own fits and from ``seeds``."""
    nominal = problem.nominal
    out, seen = [], set()
    by_label = {t.name: t for t in singles}
    for first in sorted(singles, key=Trained.rank)[:firsts]:
        f_effect = first.effects[0]
        for e in effects:
            # the same end's flexibility twice is a second spring there (a clamped end
            # made pinned on a rotational spring, then free on a translational one)
            again = (e.label == f_effect.label and e.name == "support_flexibility"
                     and getattr(first.beam, e.where) != getattr(nominal, e.where))
            if (e.label == f_effect.label and not again) or not e.applicable(first.beam) \
                    or (e.theory != "euler" and f_effect.theory != "euler"):
                continue
            key = (f_effect.label, e.label) if again else frozenset([f_effect.label, e.label])
            if key in seen:
                continue  # the same pair the other way round: one joint fit
            seen.add(key)
            own = by_label.get(e.label)
            box = e.parameters_on(first.beam)
            guess = tuple(own.values) if own is not None and not again else \
                tuple(from_unit(box, [0.5] * len(box)))
            out.append(Trained(f"{f_effect.label}+{e.label}", (f_effect, e),
                               (*first.values, *guess), e.apply(first.beam, list(guess)),
                               math.inf))
    # a joint fit's cost grows with its parameters, and more for a located effect's
    costs = [sum(len(e.parameters) + 2 * e.located for e in pair.effects) for pair in out]
    return [t for ts in _fan_out(None, lambda pair: [_refitted(problem, _joint(
        problem, pair, seeds), ())], out, {pair.name: pair.effects for pair in out}, costs)
            for t in ts]


def _chains(items, parent, name=lambda x: x.label):
    """``items`` in tasks: each one extending none, followed by those that extend it
    (``parent``: {name: the item's parent effect})."""
    return [[x, *(k for k in items if name(k) in parent and parent[name(k)].label == name(x))]
            for x in items if name(x) not in parent]


def _fan_out(executor, fn, items, effects, costs=None):
    """``[fn(x) for x in items]``, each a list of :class:`Trained`: through ``executor``
    when given, else over the machine's cores (:func:`search.forked.forked_map`, ``costs``
    balancing the shares).  A forked child's Trained travel without their effects (they
    hold the library's closures, which do not pickle) and get them back by name from
    ``effects`` ({name: effects})."""
    if executor is not None:
        return list(executor.map(fn, items))
    bare = forked_map(lambda x: [replace(t, effects=()) for t in fn(x)], items, costs=costs)
    return [[replace(t, effects=effects[t.name]) for t in ts] for ts in bare]


def _model_calls(problem, effect, seeds, scan):
    """About how many model calls :func:`_train` makes for ``effect`` (what balances the
    shares of a forked map): its scan's points and a few of least squares (as counted:
    the scan's dominate, a located effect's five levels at each place)."""
    extra = 10 if effect.located else 3
    if not scan:
        return extra
    if effect.located:
        return 5 * (11 + len(seeds)) + extra
    return (len(SCAN) if effect.parameters_on(problem.nominal) else 1) + extra


def _refitted_chain(problem, members, seeds, parent):
    """A task's Trained (one extending none, then those extending it: ``parent``, {name:
    its parent effect}) each refitted (:func:`_refitted`), the extending ones from the
    first's refit too."""
    head = _refitted(problem, members[0], seeds)
    return [head, *(_refitted(problem, t, seeds, parent[t.name], head.refitted)
                    for t in members[1:])]


def _refitted(problem, t, seeds, parent=None, before=None):
    """``t`` with its fit on every mode (``refitted``): bounded least squares from its
    training fit, from the localization's ``seeds`` for a located parameter and -- for a
    candidate extending ``parent``, whose refit was ``before`` -- from that refit too, so
    that it never fits worse than the parent it contains.  A candidate that cannot pass
    however it is refitted (:func:`_hopeless`) keeps its training fit."""
    at_train = t.fitted or _refit(problem, t, refit=False)
    also = [] if before is None else [_extended(
        problem.nominal, t.effects[-1],
        [before.values[q.name] for q in parent.parameters_on(problem.nominal)])]
    full = at_train if _hopeless(problem, at_train) and not also \
        else _refit(problem, t, seeds=seeds, also=also)
    return replace(t, fitted=at_train, refitted=full)


def _passes(problem, j, fits, name):
    """Whether candidate ``name`` passes (see :func:`judge`)."""
    noise, alpha = j.noise, j.alpha
    full = fits.full[name]
    if noise.sources["shape"] == "prior" and lack_of_fit(
            full, noise, problem.measured, problem.pure) < alpha:
        return False
    # the noise (or the model discrepancy) read off this fit, and the prior cannot
    # reject it: no test of its own
    read_off = (j.estimated_here and noise.model == name) or (
        noise.discrepancy is not None and noise.discrepancy.model == name)
    own = read_off and not j[name].testable
    test_chow = noise.estimated and problem.held and name != "none"
    if own and not test_chow:
        return True
    if not own and j[name].p_value < alpha:
        return False
    if not test_chow:
        return True
    f = fits.at_train[name]
    train_rows = f.rows(problem.train)
    r_t, _ = f.weighted(noise, problem.measured)
    r_a, _ = full.weighted(noise, problem.measured)
    scales = 0 if f.e_s is None else 1
    dof_t = int(train_rows.sum()) - f.k - scales * len(problem.train)
    dof_h = int((~train_rows).sum()) - scales * len(problem.held)
    if dof_t <= 0 or dof_h <= 0:
        return True
    rss_t = float(r_t[train_rows] @ r_t[train_rows])
    F = max(float(r_a @ r_a) - rss_t, 0.0) / dof_h / max(rss_t / dof_t, 1e-300)
    return bool(_st.f.sf(F, dof_h, dof_t) >= alpha)


def _untestable(problem, j, name):
    """Why the p-value of candidate ``name`` is no test (one sentence), or None; what tests
    it instead when something does."""
    why = j[name].untestable
    if why is not None and j.noise.estimated and problem.held and name != "none":
        why += "; its held-out modes test it instead (Chow's predictive test)"
    return why


def _vocabulary(label):
    """The vocabulary's name of a candidate label ("support_flexibility@right" ->
    "support_flexibility")."""
    return "+".join(part.split("@")[0] for part in label.split("+"))


def _describe(beam):
    return f"{beam.left}-{beam.right} Euler-Bernoulli beam, L = {beam.length:g} m"


def _train(problem, effect, seeds=(), start=None, scan=True):
    """``effect`` on the nominal fitted to the training modes: bounded least squares
    (:func:`search.stats.fit`) from the best two points of a scan (a located effect's
    position at eleven places, the ends included, and at each of ``seeds``, by five
    levels of its second parameter; any further one at its lower quarter) and from
    ``start`` (values: an earlier fit's, in other weights; ``scan=False``: from it alone);
    a :class:`Trained`."""
    nominal = problem.nominal
    box = effect.parameters_on(nominal)
    k = len(box)
    if effect.located:  # the ends too: a tip mass is the commonest of all
        xs = [*np.linspace(0.0, 1.0, 11), *(s / nominal.length for s in seeds)]
        grid = [[x, v, *[0.15] * (k - 2)] for x in xs for v in LEVELS]
    else:
        grid = [[v, *[0.5] * (k - 1)] for v in SCAN] if k else [[]]
    points = [tuple(from_unit(box, u)) for u in grid] if scan or start is None else []
    if start is not None:
        points.insert(0, tuple(p.clip(v) for p, v in zip(box, start, strict=True)))
    c = problem.candidate(effect.label, lambda v: effect.apply(nominal, list(v)), box,
                          effect.theory)
    f = fit_candidate(c, problem.measured, problem.noise, seeds=points, modes=problem.train,
                      grid=False, starts=2, jacobian=False)
    values = tuple(f.values[p.name] for p in box)
    beam = effect.apply(nominal, list(values))
    return Trained(effect.label, (effect,), values, beam,
                   problem.gap_of(beam, effect.theory, problem.train), fitted=f)


def _parents(effects):
    """{label: the effect it extends} (:func:`_extends`), the parents extending none."""
    return {e.label: p for e in effects for p in effects
            if _extends(e, p) and not any(_extends(p, q) for q in effects)}


def _extended(nominal, effect, values):
    """A parent's ``values`` extended to ``effect``'s parameters, the further ones at their
    lower quarter (a radius of gyration of 0.025 of the mass's block size: the parent's
    point mass)."""
    box = effect.parameters_on(nominal)
    k = len(values)
    start = list(from_unit(box, [0.5] * k + [0.15] * (len(box) - k)))
    start[:k] = values
    return start


def _refit(problem, trained, *, refit=True, seeds=(), also=()):
    """The search.stats Fitted of a trained candidate: its best fit to every mode
    (bounded least squares started at its training fit, at ``also`` (values) and, for a
    located parameter, at each of the localization's positions ``seeds``), with the
    Jacobian in the parameters' units; ``refit=False``: at the training fit's values."""
    nominal = problem.nominal
    box = trained.parameters(nominal)
    starts = [tuple(trained.values)]
    located = [i for i, p in enumerate(box) if p.located]
    for x in seeds if refit and located else ():
        guess = list(starts[0])
        for i in located:
            guess[i] = box[i].clip(x)
        starts.append(tuple(guess))
    if refit:
        starts += [tuple(p.clip(v) for p, v in zip(box, values, strict=True))
                   for values in also]
    c = problem.candidate(trained.name, lambda v: trained.apply(nominal, v), box,
                          trained.theory, parts=len(trained.effects))
    return fit_candidate(c, problem.measured, problem.noise, seeds=starts,
                         modes=None if refit else problem.train, grid=False,
                         starts=len(starts) if refit else 0, jacobian=refit)


def _hopeless(problem, at_train):
    """Whether a candidate cannot pass however it is refitted: the noise known, its
    training residuals alone exceed the critical chi-square of every mode (the refit's
    chi-square is at least the training minimum); it is then judged at its training fit."""
    noise = problem.noise
    if not noise.known(problem.measured):
        return False
    if noise.discrepancy is not None:  # at the largest discrepancy the priors allow
        noise = replace(noise, discrepancy=noise.discrepancy.at_bound())
    r, _ = at_train.weighted(noise, problem.measured)
    rows = at_train.rows(problem.train)
    return float(r[rows] @ r[rows]) > _st.chi2.isf(problem.alpha, max(at_train.dof, 1))


def _joint(problem, pair, seeds):
    """A pair with all its parameters fitted together on the training modes, from its
    values and, for the located parameters, from the localization's ``seeds``."""
    nominal = problem.nominal
    box = pair.parameters(nominal)
    start = [tuple(p.clip(v) for p, v in zip(box, pair.values, strict=True))]
    for x in seeds:
        start.append(tuple(p.clip(x) if p.located else v for p, v in zip(box, start[0],
                                                                         strict=True)))
    c = problem.candidate(pair.name, lambda v: pair.apply(nominal, v), box, pair.theory,
                          parts=len(pair.effects))
    f = fit_candidate(c, problem.measured, problem.noise, seeds=start, modes=problem.train,
                      grid=False, jacobian=False)
    values = tuple(f.values[p.name] for p in box)
    beam = pair.apply(nominal, values)
    return replace(pair, values=values, beam=beam,
                   train=problem.gap_of(beam, pair.theory, problem.train),
                   heldout=problem.gap_of(beam, pair.theory, problem.held), fitted=f)


def _extends(effect, other):
    """Whether ``effect``'s parameters are ``other``'s and more, in one family and theory
    (rotary_mass of added_mass)."""
    k = len(other.parameters)
    return (effect is not other and effect.family == other.family and effect.located
            == other.located and effect.theory == other.theory and 0 < k < len(
                effect.parameters) and tuple(effect.parameters[:k]) == tuple(other.parameters))
