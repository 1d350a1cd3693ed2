"""The judgement core: a candidate, fitted and judged against one measurement.

Every answer tvsid gives -- a model of a space (identify, track), an effect of the gap
library or a pair of them (gap), a nominal calibrated to a reference -- is a
:class:`Candidate` taken through the same four steps::

    fit(candidate, measured, noise)  -> Fitted     its best fit, residuals, Jacobian
    judge(fitted, measured, noise)   -> Judgement  one Judged record per candidate
    select(judgement)                -> Verdict    the answer, the equivalents, the test

Glossary (SI, f in Hz):

- **residuals** (relative): ``e_f = f / f^m - 1`` per mode, ``e_s = (a phi - phi^m) /
  max|phi^m|`` per sensor, with ``a`` the least-squares scale of the model's shape onto the
  measured one (one nuisance parameter per mode); modes paired on shape and frequency
  (:func:`search.objectives.pair`).  In noise units (:mod:`search.noise`) they are divided
  by the noise.
- **fit**: the bounded least-squares minimum of the residuals in noise units over the
  candidate's :class:`Parameter` box (``scipy.optimize.least_squares``), started from the
  caller's seeds and a coarse grid; ``evaluations`` counts the model's calls.
- **chi2** = sum of squared residuals in noise units at the fit, ``dof = n - scales - k``;
  ``p_value = P(chi2_dof >= chi2)``; a candidate *passes* at significance ``alpha`` when
  ``p_value >= alpha``.
- **evidence**: the Schwarz (BIC) approximation of the log evidence of Bayesian model
  class selection (Beck & Yuen 2004, J. Eng. Mech. 130(2)): ``BIC = chi2 + k ln n`` (the
  noise known or estimated); probabilities and the odds rule are :mod:`search.evidence`'s.
  (A profile likelihood over the noise level is unbounded for a candidate with as many
  parameters as data, which fits them exactly.)
- **standard errors**: ``sqrt(diag((J^T J)^-1))`` of the Jacobian in noise units at the
  fit (the Laplace approximation's curvature).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import stats as _st
from scipy.optimize import least_squares

from .evidence import EQUIVALENT_ODDS, probabilities, simplest, within_odds
from .noise import (
    MODEL_PRECISION,
    Noise,
    StatsError,
    discrepancy_evidence,
    estimate_discrepancy,
    estimate_noise,
    known_part_test,
    lack_of_fit,
    noise_of,
)
from .objectives import _shapes_at, pair

__all__ = ["ALPHA", "EQUIVALENT_ODDS", "MODEL_PRECISION", "NO_RESPONSE", "Candidate",
           "Fitted", "Judged", "Judgement", "Noise", "Parameter", "StatsError", "Verdict",
           "fit", "from_unit", "judge", "noise_of", "residuals", "respond", "select",
           "to_unit"]

ALPHA = 0.01  # the default significance of the goodness-of-fit test
MISSING = 1.0  # relative residual of a measured mode the model has no partner for
# least squares stops when a step changes the cost (a chi-square) or the parameters (in
# their unit box) by less than this, relatively: 1e-4 of a chi-square of 60 is far below
# any difference the judgement draws, and a position to 1e-4 of the beam below its error
FTOL = 1e-4
# what a model raises where it has no response: a beam compressed past buckling (K not
# positive definite), a singular system, parameters no beam can take.  Such a point
# misses every mode (MISSING): the fit moves away from it
NO_RESPONSE = (ValueError, RuntimeError, np.linalg.LinAlgError)


@dataclass(frozen=True)
class Parameter:
    """A continuous parameter of a candidate: its ``name`` (with its unit), its physical
    bounds ``low < high``, fitted in log space when ``log`` (a stiffness, a mass: low > 0),
    and ``located`` when it is a position along the structure (m)."""

    name: str
    low: float
    high: float
    log: bool = False
    located: bool = False

    def __post_init__(self):
        if not (isinstance(self.name, str) and self.name):
            raise ValueError(f"a parameter needs a name, got {self.name!r}")
        lo, hi = self.low, self.high
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"parameter {self.name!r}: bounds must be finite with low < "
                             f"high, got ({lo!r}, {hi!r})")
        if self.log and not lo > 0:
            raise ValueError(f"parameter {self.name!r}: a log-scaled parameter needs "
                             f"low > 0, got {lo!r}")

    def clip(self, value):
        return float(min(max(value, self.low), self.high))


def _box(parameters):
    """Per parameter: the lower and upper ends in fitting units (log where log), and the
    log flags."""
    logs = np.array([p.log for p in parameters], dtype=bool)
    lo = np.array([math.log(p.low) if p.log else p.low for p in parameters], dtype=float)
    hi = np.array([math.log(p.high) if p.log else p.high for p in parameters], dtype=float)
    return lo, hi, logs


def from_unit(parameters, u, box=None):
    """Physical values of the point ``u`` of the unit box (each in [0, 1], clipped);
    ``box``: the parameters' :func:`_box`, when held."""
    lo, hi, logs = _box(parameters) if box is None else box
    x = lo + np.minimum(np.maximum(np.asarray(u, dtype=float), 0.0), 1.0) * (hi - lo)
    return np.where(logs, np.exp(np.where(logs, x, 0.0)), x)


def to_unit(parameters, values):
    """The unit-box point of physical ``values`` (clipped to the bounds)."""
    lo, hi, logs = _box(parameters)
    low = np.array([p.low for p in parameters], dtype=float)
    high = np.array([p.high for p in parameters], dtype=float)
    v = np.clip(np.asarray(values, dtype=float), low, high)
    x = np.where(logs, np.log(np.where(logs, v, 1.0)), v)
    return (x - lo) / (hi - lo)


@dataclass(frozen=True)
class Candidate:
    """One answer to judge: a ``name``, its continuous :class:`Parameter` s, and
    ``evaluate(values) -> ModalData`` (values a tuple in the parameters' order; raising
    one of :data:`NO_RESPONSE` where no response exists).  ``parent``: the name of the
    candidate it contains (its parameters at a limit: a mass of zero), whose fit seeds
    its own.  ``sensitivity(values) -> (ModalData, derivatives)`` with ``derivatives()``
    giving ``(dF, dS)`` (:func:`models.sensitivity.modal_sensitivities`, lazy) gives the
    residuals' Jacobian analytically: one model call per least-squares iteration instead
    of ``1 + k``.  ``parts``: how many effects it combines (a pair: 2), for the
    simplicity order of :func:`select`."""

    name: str
    parameters: tuple = ()
    evaluate: Callable = field(default=None, repr=False)
    parent: str | None = None
    sensitivity: Callable | None = field(default=None, repr=False)
    parts: int = 1

    def respond(self, values=()):
        """The candidate's ModalData at ``values``, or None where it has none."""
        return respond(self.evaluate, tuple(values))


def respond(model, *args):
    """``model(*args)``, or None where the model has no response (:data:`NO_RESPONSE`)."""
    try:
        return model(*args)
    except NO_RESPONSE:
        return None


def residuals(measured, model, n_modes=None):
    """Relative residuals ``(e_f, e_s)`` of a model's ModalData against ``measured``:
    ``e_f`` per measured mode, ``e_s`` (sensors x modes, or None without shapes); a model
    of None (no response) misses every mode."""
    n = measured.n_modes if n_modes is None else min(n_modes, measured.n_modes)
    f_m = measured.frequencies_hz[:n]
    e_f = np.full(n, MISSING)
    e_s = None if measured.shapes is None else np.full((measured.shapes.shape[0], n), MISSING)
    if model is None:  # a response that cannot be computed (a beam past buckling)
        return e_f, e_s
    shapes = _shapes_at(model, measured.positions)
    paired = _paired(measured, model, n)
    if paired is None:
        return e_f, e_s
    i, j = paired
    e_f[i] = model.frequencies_hz[j] / f_m[i] - 1.0
    if e_s is not None and shapes is not None:  # each shape scaled onto its measured one
        phi_m, phi = measured.shapes[:, i], shapes[:, j]
        a = np.einsum("ij,ij->j", phi, phi_m) / np.maximum(np.einsum("ij,ij->j", phi, phi),
                                                            1e-300)
        e_s[:, i] = (a * phi - phi_m) / np.max(np.abs(phi_m), axis=0)
    return e_f, e_s


def _paired(measured, model, n_modes):
    """The measured and model mode indices (two arrays) of the first ``n_modes`` measured
    modes' pairs (:func:`search.objectives.pair`), or None when none pairs."""
    pairs = pair(measured, model, n_modes=n_modes)
    if not pairs:
        return None
    return tuple(np.array(k) for k in zip(*((p[0], p[1]) for p in pairs), strict=True))


@dataclass(frozen=True)
class Fitted:
    """A candidate at its best fit: parameter ``values`` (by name), the relative residuals
    there (every mode's), their Jacobian (relative units per parameter unit; NaN when only
    scored), the model's calls, the parameters at a bound."""

    name: str
    values: dict
    e_f: np.ndarray = field(repr=False)
    e_s: np.ndarray | None = field(repr=False)
    jac: np.ndarray = field(repr=False)  # (n residuals, k): d e / d theta
    evaluations: int = 1
    at_bound: tuple = ()
    parameters: tuple = field(default=(), repr=False)
    parts: int = 1

    @property
    def k(self):
        return len(self.values)

    @property
    def scales(self):
        return 0 if self.e_s is None else self.e_s.shape[1]

    @property
    def n(self):
        return self.e_f.size + (0 if self.e_s is None else self.e_s.size)

    @property
    def dof(self):
        return self.n - self.scales - self.k

    def weighted(self, noise, measured):
        """Residual vector and Jacobian in noise units."""
        sf, ss = noise.sigmas(measured)
        n = self.e_f.size
        w = 1.0 / sf[:n]
        r = self.e_f * w
        if self.e_s is not None:
            ws = np.broadcast_to(1.0 / ss[:n], self.e_s.shape).ravel()
            w = np.concatenate([w, ws])
            r = np.concatenate([r, self.e_s.ravel() * ws])
        return r, self.jac * w[:, None]

    def chi2(self, noise, measured):
        r, _ = self.weighted(noise, measured)
        return float(r @ r)

    def std(self, noise, measured):
        """Standard errors of the parameters (None where the data do not determine one)."""
        if not self.k:
            return {}
        _, Jw = self.weighted(noise, measured)
        if not np.all(np.isfinite(Jw)):  # a fit only scored (no Jacobian): unknown
            return dict.fromkeys(self.values)
        cov = np.linalg.pinv(Jw.T @ Jw)
        out = {}
        spans = {p.name: p.high - p.low for p in self.parameters}
        for i, name in enumerate(self.values):
            v = float(cov[i, i])
            out[name] = math.sqrt(v) if np.isfinite(v) and v > 0 else None
            if out[name] is not None and out[name] > spans.get(name, math.inf):
                out[name] = None  # wider than the bounds: nothing learnt
        return out

    def p_value(self, noise, measured):
        """P(chi2_dof >= chi2): 1 with no degree of freedom left (the data cannot reject a
        candidate that fits them all)."""
        if self.dof <= 0:
            return 1.0
        return float(_st.chi2.sf(self.chi2(noise, measured), self.dof))

    def bic(self, noise, measured):
        """Schwarz's criterion ``chi2 + k ln n`` with the noise known (or estimated); the
        penalty per parameter is at least AIC's 2, so that a candidate with as many
        parameters as data (which fits them exactly) never wins on so few."""
        return self.chi2(noise, measured) + self.k * max(math.log(self.n), 2.0)

    def rows(self, modes):
        """The residual rows (frequencies, then shapes by sensor and mode) of ``modes``."""
        return _rows(self.e_f.size, None if self.e_s is None else self.e_s.shape, modes)


def _rows(n_modes, shapes, modes):
    """A mask over the residual vector (``n_modes`` frequencies, then the ``shapes``
    (sensors, modes) entries, or none) selecting the rows of ``modes``."""
    rows = np.zeros(n_modes, bool)
    rows[list(modes)] = True
    if shapes is None:
        return rows
    return np.concatenate([rows, np.broadcast_to(rows, shapes).ravel()])


class _Residuals:
    """The residuals of one candidate against one measurement, in noise units and in the
    parameters' unit box, with the model's calls counted and each point computed once."""

    def __init__(self, candidate, measured, noise, modes):
        self.candidate, self.measured = candidate, measured
        self.parameters = tuple(candidate.parameters)
        self.box = _box(self.parameters)
        self.calls = 0
        sf, ss = noise.sigmas(measured)
        w = 1.0 / sf
        if ss is not None:
            w = np.concatenate([w, np.broadcast_to(1.0 / ss, measured.shapes.shape).ravel()])
        self.w = w
        self.keep = None
        if modes is not None:
            self.keep = _rows(measured.n_modes, None if ss is None else measured.shapes.shape,
                              modes)
        self._at_u = {}
        self._relative = {}  # values -> (e_f, e_s)
        self._sens = {}  # values -> (model, derivatives thunk), or the derivatives, or None

    def relative(self, values, screen=False):
        """(e_f, e_s) at physical ``values``, each point computed once; with
        sensitivities, their thunk kept, unless ``screen`` (a point only scored, whose
        derivatives are computed when first asked: a lone response is half the cost)."""
        key = tuple(np.round(np.asarray(values, dtype=float), 15))
        if key in self._relative:
            return self._relative[key]
        self.calls += 1
        c = self.candidate
        if screen or c.sensitivity is None or not self.parameters:
            out = residuals(self.measured, c.respond(values))
        else:
            got = self._sens[key] = respond(c.sensitivity, tuple(values))
            out = residuals(self.measured, None if got is None else got[0])
        for a in out:
            if a is not None:
                a.flags.writeable = False  # shared by every caller of this point
        self._relative[key] = out
        return out

    def vector(self, e_f, e_s):
        r = e_f if e_s is None else np.concatenate([e_f, e_s.ravel()])
        r = r * self.w
        return r if self.keep is None else r[self.keep]

    def at_u(self, u, screen=False):
        key = tuple(np.round(u, 12))
        if key not in self._at_u:
            theta = from_unit(self.parameters, key, self.box)
            self._at_u[key] = self.vector(*self.relative(theta, screen))
        return self._at_u[key]

    def derivatives(self, values):
        """The relative residuals' Jacobian in the parameters' units at ``values`` (from
        the sensitivities of the call there), or None."""
        key = tuple(np.round(np.asarray(values, dtype=float), 15))
        if key not in self._sens:
            self.relative(values)
        if key not in self._sens:  # a screened point
            self._sens[key] = respond(self.candidate.sensitivity, tuple(values))
        got = self._sens[key]
        if got is not None and callable(got[1]):  # computed when first asked
            model, thunk = got
            got = self._sens[key] = respond(lambda: _residual_derivatives(
                self.measured, model, *thunk()))  # None: no response beside it
        if got is None:
            return None
        de_f, de_s = got
        return de_f if de_s is None else np.concatenate([de_f, de_s.reshape(-1, len(values))])

    def jac_u(self, u):
        """The Jacobian of :meth:`at_u` (the chain rule through :func:`from_unit`)."""
        u = np.asarray(np.round(u, 12))
        self.at_u(u)
        theta = from_unit(self.parameters, u, self.box)
        d = self.derivatives(theta)
        if d is None:
            return np.zeros((self.at_u(u).size, u.size))
        lo, hi, logs = self.box
        cols = d * ((hi - lo) * np.where(logs, theta, 1.0))[None, :] * self.w[:, None]
        return cols if self.keep is None else cols[self.keep]

    def jacobian(self, theta):
        """The relative residuals' Jacobian at ``theta``: analytic where the candidate
        has sensitivities, else central differences."""
        if self.candidate.sensitivity is not None:
            d = self.derivatives(theta)
            if d is not None:
                return d
        return _jacobian(lambda t: np.concatenate(
            [x.ravel() for x in self.relative(t) if x is not None]), theta, self.parameters)


def fit(candidate, measured, noise, *, seeds=(), modes=None, grid=True, starts=2,
        jacobian=True, max_nfev=40):
    """``candidate`` at its best fit to ``measured``: a :class:`Fitted`.

    The residuals are weighted by ``noise`` (provisional levels where unknown).  The
    ``seeds`` (values) and, with ``grid``, a three-point grid per parameter are screened
    with one call each and the ``starts`` best refined by bounded least squares; the
    result never scores worse than its best seed, so a child seeded at its parent's point
    (a mass of zero) never fits worse than the parent.  ``modes`` (indices) restricts the
    residuals fitted to those modes (the gap diagnosis's training modes); the Fitted holds
    every mode's.  ``jacobian=False`` leaves the Jacobian (the standard errors) empty, for
    a fit that is only scored."""
    res = _Residuals(candidate, measured, noise, modes)
    params = res.parameters
    if not params:
        e_f, e_s = res.relative(())
        n = e_f.size + (0 if e_s is None else e_s.size)
        return Fitted(candidate.name, {}, e_f, e_s, np.zeros((n, 0)), res.calls,
                      parts=candidate.parts)
    k = len(params)
    points = [to_unit(params, s) for s in seeds]
    if grid or not points:
        points += list(np.stack(np.meshgrid(*[[0.15, 0.5, 0.85]] * k, indexing="ij"),
                                -1).reshape(-1, k))
    scored = sorted(((float(res.at_u(u, True) @ res.at_u(u)), i, u)
                     for i, u in enumerate(points)), key=lambda t: (t[0], t[1]))
    best_cost, _, best_u = scored[0]
    tried, ends = [], []
    for _, _, u in scored:
        if len(tried) == starts:
            break
        if any(np.max(abs(u - t)) < 0.05 for t in tried):
            continue
        tried.append(u)
        if any(np.max(abs(u - t)) < 0.15 for t in ends):
            continue  # beside where an earlier start ended (in the unit box): ends there
        out = least_squares(res.at_u, u, bounds=(0.0, 1.0), method="trf", diff_step=1e-4,
                            x_scale=1.0, max_nfev=max_nfev, ftol=FTOL, xtol=FTOL,
                            jac="2-point" if candidate.sensitivity is None else res.jac_u)
        end = np.clip(out.x, 0.0, 1.0)
        ends.append(end)
        c = float(res.at_u(end) @ res.at_u(end))
        if c < best_cost:
            best_cost, best_u = c, end
    theta = from_unit(params, np.round(best_u, 12))  # the point at_u computed
    e_f, e_s = res.relative(theta)
    size = e_f.size + (0 if e_s is None else e_s.size)
    jac = res.jacobian(theta) if jacobian else np.full((size, k), np.nan)
    span = 1e-6
    at = tuple(p.name for p, u in zip(params, best_u, strict=True) if u < span or u > 1 - span)
    return Fitted(candidate.name, {p.name: float(t) for p, t in zip(params, theta, strict=True)},
                  e_f, e_s, jac, res.calls, at, params, candidate.parts)


def _residual_derivatives(measured, model, dF, dS):
    """The derivatives of :func:`residuals` of ``model`` from its modal sensitivities
    (``dF`` (model modes, k) Hz per unit, ``dS`` (sensors, model modes, k)), ``(de_f,
    de_s)``; the pairing is held fixed.  The shape residual's scale ``a`` is
    differentiated too."""
    k = dF.shape[1]
    de_f = np.zeros((measured.n_modes, k))
    de_s = None if measured.shapes is None else np.zeros(measured.shapes.shape + (k,))
    shapes = _shapes_at(model, measured.positions)
    if de_s is not None and (shapes is not model.shapes or shapes is None):
        raise StatsError("sensitivities need the model's shapes at the measured positions")
    paired = _paired(measured, model, measured.n_modes)
    if paired is None:
        return de_f, de_s
    i, j = paired
    de_f[i] = dF[j] / measured.frequencies_hz[i, None]
    if de_s is not None:  # d(a phi - phi_m) with a = phi.phi_m / phi.phi
        phi_m, phi, dphi = measured.shapes[:, i], shapes[:, j], dS[:, j, :]
        pp, pm = np.einsum("sp,sp->p", phi, phi), np.einsum("sp,sp->p", phi, phi_m)
        a = pm / np.maximum(pp, 1e-300)
        da = (np.einsum("spk,sp->pk", dphi, phi_m) / pp[:, None]
              - 2 * (pm / pp**2)[:, None] * np.einsum("spk,sp->pk", dphi, phi))
        de_s[:, i, :] = (phi[:, :, None] * da[None] + a[None, :, None] * dphi) / np.max(
            np.abs(phi_m), axis=0)[None, :, None]
    return de_f, de_s


def _jacobian(f, theta, parameters):
    """Central differences of the relative residuals in the parameters' own units (one
    side at a bound)."""
    lo = np.array([p.low for p in parameters], dtype=float)
    hi = np.array([p.high for p in parameters], dtype=float)
    theta = np.asarray(theta, dtype=float)
    base = f(theta)
    cols = []
    for i in range(theta.size):
        h = 1e-4 * max(abs(theta[i]), 1e-3 * (hi[i] - lo[i]))
        up, down = theta.copy(), theta.copy()
        up[i] = min(theta[i] + h, hi[i])
        down[i] = max(theta[i] - h, lo[i])
        fu = f(up) if up[i] > theta[i] else base
        fd = f(down) if down[i] < theta[i] else base
        cols.append((fu - fd) / max(up[i] - down[i], 1e-300))
    return np.column_stack(cols)


@dataclass(frozen=True)
class Judged:
    """One candidate judged in the completed noise: its fit, chi-square and degrees of
    freedom, p-value, ``bic`` (-2 ln evidence), posterior ``probability`` among the
    candidates judged with it, parameter standard errors (by name; None where the data do
    not determine one), the parameters at a bound, and ``untestable``: why its p-value is
    no test (one sentence), or None when it is one."""

    name: str
    fitted: Fitted = field(repr=False)
    chi2: float
    dof: int
    p_value: float
    bic: float
    probability: float
    std: dict
    at_bound: tuple = ()
    untestable: str | None = None
    lack_of_fit: float | None = None  # its shapes against their pure error, when given

    @property
    def testable(self):
        return self.untestable is None

    @property
    def values(self):
        return self.fitted.values

    def passes(self, alpha):
        return self.p_value >= alpha and (self.lack_of_fit is None or self.lack_of_fit >= alpha)


@dataclass(frozen=True)
class Judgement:
    """Candidates judged together: the completed ``noise`` (unknown levels estimated from
    the candidates' fits when ``estimated_here``), ``alpha``, and one :class:`Judged`
    record per candidate, by name."""

    noise: Noise
    alpha: float
    records: dict
    estimated_here: bool = False

    def __getitem__(self, name):
        return self.records[name]

    def __contains__(self, name):
        return name in self.records

    def __iter__(self):
        return iter(self.records.values())

    @property
    def probabilities(self):
        return {n: r.probability for n, r in self.records.items()}

    @property
    def best(self):
        """The most probable candidate."""
        return max(self.records, key=lambda n: self.records[n].probability)

    def critical(self, name):
        """The chi2 value at which candidate ``name`` stops passing."""
        return float(_st.chi2.isf(self.alpha, max(self.records[name].dof, 1)))


def judge(fitted, measured, noise, *, alpha=ALPHA, pure=None):
    """Judge candidates' fits together: complete the noise (estimate the unknown levels,
    :func:`search.noise.estimate_noise`), then per candidate its chi2, p-value, BIC
    probability and standard errors; a :class:`Judgement`.  ``pure``: the shapes' pure
    error ``(variance, dof)``, free of every candidate; with the shapes' level estimated,
    each candidate's shapes then also take the lack-of-fit test against it
    (:func:`search.noise.lack_of_fit`), which tests even the candidate the level was read
    off: its ``p_value`` is then that test's.  Likewise, the candidate a level was read off
    is tested in the level that was not estimated (:func:`search.noise.known_part_test`:
    frequencies from the file beside shapes estimated)."""
    fitted = {f.name: f for f in fitted}
    if not fitted:
        raise StatsError("no candidates to judge")
    full = estimate_discrepancy(fitted.values(), estimate_noise(fitted.values(), noise,
                                                                measured), measured, alpha)
    here = not noise.known(measured)
    disc = full.discrepancy is not None and full.discrepancy.estimated
    # the discrepancy estimated: each candidate's evidence at a discrepancy of its own
    bic = discrepancy_evidence(fitted.values(), full, measured) if disc else {
        n: f.bic(full, measured) for n, f in fitted.items()}
    prob = probabilities(bic)
    bound = full.at_prior_bound() if here or disc else None
    shapes_estimated = full.sources["shape"] == "prior" and measured.shapes is not None
    records = {}
    for n, f in fitted.items():
        lof = lack_of_fit(f, full, measured, pure) if pure and shapes_estimated else None
        read_off = (here and full.model == n) or (disc and full.discrepancy.model == n)
        own = read_off and f.p_value(bound, measured) >= alpha
        p = f.p_value(full, measured)
        if own:  # its chi-square is no test; its shapes' misfit against their pure
            # error is, and so is its misfit in a level that was not estimated (Bonferroni
            # over the two when both are at hand)
            tests = [t for t in (lof, known_part_test(f, full, measured)) if t is not None]
            if tests:
                p, own = min(1.0, len(tests) * min(tests)), False
        records[n] = Judged(n, f, f.chi2(full, measured), f.dof, p, bic[n], prob[n],
                            f.std(full, measured), f.at_bound,
                            _untestable(f, own, "noise" if here and full.model == n
                                        else "model discrepancy"), lof)
    return Judgement(full, alpha, records, here)


def _untestable(f, own_noise, what="noise"):
    """Why the fit ``f``'s p-value is no test, or None.  ``own_noise``: the noise (or the
    model discrepancy: ``what``) was read off this fit and its fit would pass at the
    prior's largest level (a fit rejected even there is rejected by the prior, not by its
    own residual: a test)."""
    if own_noise:
        return (f"the {what} was estimated from this candidate's own residual, so its "
                f"chi-square equals its degrees of freedom by construction")
    if f.dof <= 0:
        return (f"no degree of freedom is left: {f.k} parameter(s) and {f.scales} shape "
                f"scale(s) for {f.n} data")
    return None


@dataclass(frozen=True)
class Verdict:
    """The answer of a :class:`Judgement`: its name, whether it ``passes`` (its fit at the
    judgement's ``alpha``), whether that is a test (``testable``), and the passing
    candidates the data cannot tell from it (``equivalent``)."""

    answer: str
    passes: bool
    testable: bool
    equivalent: list
    judgement: Judgement = field(repr=False)

    @property
    def record(self):
        return self.judgement[self.answer]


def select(judgement, passing=None):
    """The answer by the one odds rule (:mod:`search.evidence`): among the candidates that
    pass (``passing``: names; default those whose fit passes at the judgement's alpha),
    the most probable, then the simplest of those within posterior odds
    :data:`EQUIVALENT_ODDS` of it (fewest parts, then fewest parameters); the other
    passing ones within those odds are its equivalents.  When none passes, the most
    probable candidate, which does not pass, with no equivalents."""
    records = judgement.records
    if passing is None:
        passing = [n for n, r in records.items() if r.passes(judgement.alpha)]
    ok = [n for n in records if n in set(passing)]
    if not ok:
        best = judgement.best
        return Verdict(best, False, records[best].testable, [], judgement)
    criteria = {n: records[n].bic for n in ok}
    answer = simplest(criteria, lambda n: (records[n].fitted.parts, records[n].fitted.k))
    top = min(criteria, key=criteria.get)
    return Verdict(answer, True, records[answer].testable,
                   sorted(n for n in within_odds(criteria, top) if n != answer), judgement)
