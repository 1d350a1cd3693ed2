"""The statistical judgement of a candidate (a model of a space, an effect of the gap
library) against one measurement: its noise, its best fit, its chi-square and its evidence.

Glossary (SI, f in Hz):

- **noise**: per mode, the standard deviation of the frequency relative to it, and of each
  mode-shape entry relative to the mode's largest measured magnitude (the paper's noise
  model, ``models.modal.corrupt``).  From the file (``frequency_std`` in Hz, ``shape_std``),
  stated, or estimated; :class:`Noise` says which.
- **residuals** (relative): ``e_f = f / f^m - 1`` per mode, ``e_s = (a phi - phi^m) /
  max|phi^m|`` per sensor, with ``a`` the least-squares scale of the model's shape onto the
  measured one (one nuisance parameter per mode); modes paired by MAC when both have
  shapes.  In noise units they are divided by the noise.
- **fit**: a candidate with continuous parameters (an added mass and its position, a
  spring) is judged at the bounded least-squares minimum of its residuals in noise units
  (``scipy.optimize.least_squares``), started from the heuristics' seeds and a coarse
  grid; ``evaluations`` counts the solver's calls of the model.
- **chi2** = sum of squared residuals in noise units at the fit, ``dof = n - scales - k``;
  ``p_value = P(chi2_dof >= chi2)``; a candidate *passes* at significance ``alpha`` when
  ``p_value >= alpha``.
- **evidence**: the Schwarz (BIC) approximation of the log evidence used in Bayesian model
  class selection (Beck & Yuen 2004, J. Eng. Mech. 130(2)): ``BIC = -2 ln L + k ln n``
  with ``-2 ln L = chi2`` (+ a constant common to all candidates), the noise known or
  estimated (a profile likelihood over the noise level was tried first: a candidate with
  as many parameters as data fits them exactly and its profile is unbounded).
  Probabilities: ``exp(-BIC / 2)`` normalised over the candidates (equal prior odds).
- **standard errors**: ``sqrt(diag((J^T J)^-1))`` of the Jacobian in noise units at the
  fit (the Laplace approximation's curvature).

The estimated noise is a *single* relative level for frequencies and shapes when neither
is known (the paper's noise model corrupts both at one percentage), unless the best fit's
residuals show the frequencies at least twice as precise (a one-sided variance-ratio F test
at 1%): then each its own.
Justification of the single level: with 3-6 modes a frequency level of its own has 1-4
degrees of freedom and is off by more than a factor 1.5 in a third of the cases (chi-
square with 3 dof: its 5% point is 0.12 x 3), whereas the pooled level has 15-35. A user
whose frequencies are more precise than the shapes states ``--noise-freq`` (or writes
``frequency_std``) and the shapes' level is then estimated alone. It is estimated from the
candidate with the smallest residual variance per degree of freedom (the best-fitting
one); that candidate's own goodness of fit then cannot be tested (its chi2 equals its dof
by construction), and the reports say so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import stats as _st
from scipy.optimize import least_squares

from .objectives import _shapes_at, pair

__all__ = ["ALPHA", "Fit", "Judgement", "Noise", "StatsError", "fit", "judge", "lack_of_fit",
           "noise_of", "residuals"]

ALPHA = 0.01  # the default significance of the goodness-of-fit test
# the models' own numerical error in a frequency, relative, added in quadrature to every
# frequency's noise: the 30- and 40-element FE models of the gap library and the spaces
# are within 7.5e-5 of exact transfer matrices over six modes (tests/models/test_roots.py);
# a frequency read off a stabilization chart to 0.007% would otherwise be judging the
# discretisation, not the structure
MODEL_PRECISION = 1e-4
MISSING = 1.0  # relative residual of a measured mode the model has no partner for
# least squares stops when a step changes the cost (a chi-square) or the parameters (in
# their unit box) by less than this, relatively: 1e-4 of a chi-square of 60 is far below
# any difference the judgement draws, and a position to 1e-4 of the beam below its error
FTOL = 1e-4
EQUIVALENT_ODDS = 10.0  # posterior odds below which the data cannot tell two candidates apart


class StatsError(ValueError):
    """The statistics cannot be formed (no degrees of freedom to estimate the noise)."""


@dataclass(frozen=True)
class Noise:
    """The measurement's noise: ``freq`` and ``shape`` relative standard deviations (None
    when unknown), per mode ``freq_hz`` / ``shape_per_mode`` when a file gave them, the
    ``source`` ("file", "stated", "estimated"; the shapes' own in ``shape_source`` when it
    differs, the whole then "mixed"), and for an estimate its degrees of freedom and the
    candidate it was read from."""

    freq: float | None
    shape: float | None
    source: str
    freq_hz: tuple | None = None
    shape_per_mode: tuple | None = None
    dof: float | None = None
    model: str | None = None
    shape_source: str | None = None  # when the shapes' level came from elsewhere
    # provisional (frequency, shape) levels weighting the fits while a level is unknown
    # (an earlier estimate); the judgement still estimates the unknown levels afresh
    guess: tuple | None = None

    @property
    def sources(self):
        return {"freq": self.source, "shape": self.shape_source or self.source}

    @property
    def estimated(self):
        return "estimated" in self.sources.values()

    @property
    def pooled(self):
        """Neither level known: one relative level for both."""
        return self.freq is None and self.shape is None and self.freq_hz is None

    def known(self, measured):
        has_f = self.freq is not None or self.freq_hz is not None
        has_s = (measured.shapes is None or self.shape is not None
                 or self.shape_per_mode is not None)
        return has_f and has_s

    def sigmas(self, measured):
        """(relative frequency std per mode, relative shape std per mode or None); an
        unknown level is taken as the other's (or 1%) -- a provisional value, for fits
        whose weights then depend only on the ratio."""
        n = measured.n_modes
        f_m = measured.frequencies_hz
        guess_f, guess_s = self.guess or (None, None)
        if self.freq_hz is not None:
            sf = np.asarray(self.freq_hz, dtype=float)[:n] / f_m
        else:
            level = self.freq if self.freq is not None else (guess_f or self.shape or 0.01)
            sf = np.full(n, level)
        sf = np.sqrt(sf**2 + MODEL_PRECISION**2)
        ss = None
        if measured.shapes is not None:
            if self.shape_per_mode is not None:
                ss = np.asarray(self.shape_per_mode, dtype=float)[:n]
            else:
                level = self.shape if self.shape is not None else (
                    guess_s or (self.freq if self.freq is not None else float(np.median(sf))))
                ss = np.full(n, level)
        return sf, ss

    def to_dict(self):
        src = self.sources
        out = {"freq": self.freq, "shape": self.shape,
               "source": src["freq"] if src["freq"] == src["shape"] else "mixed",
               "sources": src}
        if self.freq_hz is not None:
            out["freq_hz"] = [float(v) for v in self.freq_hz]
        if self.shape_per_mode is not None:
            out["shape_per_mode"] = [float(v) for v in self.shape_per_mode]
        if self.estimated:
            out["dof"], out["model"] = self.dof, self.model
        return out


def noise_of(measured, freq=None, shape=None):
    """The noise of ``measured``: the file's ``frequency_std`` / ``shape_std`` when it has
    them, else the stated relative levels ``freq`` / ``shape``, else unknown (to be
    estimated: :func:`judge` does it)."""
    if measured.frequency_std is not None:
        f_hz = tuple(float(v) for v in measured.frequency_std)
        s_pm = None if measured.shape_std is None else tuple(float(v) for v in measured.shape_std)
        rel = float(np.median(np.asarray(f_hz) / measured.frequencies_hz))
        s = None if s_pm is None else float(np.median(s_pm))
        other = None
        if s is None and shape is not None:
            s, other = float(shape), "stated"
        return Noise(rel, s, "file", freq_hz=f_hz, shape_per_mode=s_pm, shape_source=other)
    if freq is not None or shape is not None:
        return Noise(None if freq is None else float(freq),
                     None if shape is None else float(shape), "stated")
    return Noise(None, None, "estimated")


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
    for i, j, _ in pair(measured, model, n_modes=n):
        e_f[i] = model.frequencies_hz[j] / f_m[i] - 1.0
        if e_s is not None and shapes is not None:
            phi_m = measured.shapes[:, i]
            phi = shapes[:, j]
            a = float(phi @ phi_m) / max(float(phi @ phi), 1e-300)
            e_s[:, i] = (a * phi - phi_m) / np.max(np.abs(phi_m))
    return e_f, e_s


@dataclass(frozen=True)
class Fit:
    """A candidate at its best fit: parameter ``values`` (by name), the relative residuals
    there, their Jacobian (relative units per parameter unit), the model's calls."""

    name: str
    values: dict
    e_f: np.ndarray = field(repr=False)
    e_s: np.ndarray | None = field(repr=False)
    jac: np.ndarray = field(repr=False)  # (n residuals, k): d e / d theta
    evaluations: int = 1
    at_bound: tuple = ()
    bounds: dict = field(default_factory=dict, repr=False)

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
        for i, name in enumerate(self.values):
            v = float(cov[i, i])
            out[name] = math.sqrt(v) if np.isfinite(v) and v > 0 else None
            lo, hi = self.bounds.get(name, (-math.inf, math.inf))
            if out[name] is not None and out[name] > (hi - lo):  # nothing learnt
                out[name] = None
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


def fit(name, evaluate, measured, noise, parameters=(), seeds=(), *, max_nfev=40,
        modes=None, grid=True, starts=2, jacobian=True, sensitivity=None):
    """Fit a candidate: ``evaluate(values) -> ModalData`` (values a tuple in the order of
    ``parameters``, each ``(name, low, high)`` or ``(name, low, high, "log")``), seeded at
    ``seeds`` (tuples) and a three-point grid per parameter, its residuals weighted by
    ``noise`` (provisional levels where unknown).  The seeds are screened with one call
    each and the ``starts`` best refined by bounded least squares; the result never scores
    worse than its best seed, so a child whose parameters reach its parent (a mass of zero)
    never fits worse than the parent.  ``modes`` (indices) restricts the residuals fitted
    to those modes (the gap diagnosis's training modes); the Fit holds every mode's.
    ``grid=False`` starts from the seeds alone; ``jacobian=False`` leaves the Fit's
    Jacobian (its standard errors) empty, for a fit that is only scored.  ``sensitivity``
    (values -> ``(ModalData, dF, dS)``, :func:`models.sensitivity.modal_sensitivities`,
    or None where no response exists) gives the residuals' Jacobian analytically: one
    model call per least-squares iteration instead of ``1 + k``."""
    calls = [0]
    sf, ss = noise.sigmas(measured)
    w_s = None if ss is None else np.broadcast_to(1.0 / ss, measured.shapes.shape).ravel()
    keep = None
    if modes is not None:
        n = measured.n_modes
        rows = np.zeros(n, bool)
        rows[list(modes)] = True
        keep = rows if ss is None else np.concatenate(
            [rows, np.broadcast_to(rows, measured.shapes.shape).ravel()])

    sens = {}

    def rel(values):
        calls[0] += 1
        if sensitivity is None:
            return residuals(measured, evaluate(tuple(values)))
        out = sensitivity(tuple(values))
        key = tuple(np.round(np.asarray(values, dtype=float), 15))
        if out is None:
            sens[key] = None
            return residuals(measured, None)
        model, derivatives = out
        e_f, e_s = residuals(measured, model)
        sens[key] = (model, derivatives)
        return e_f, e_s

    def vector(e_f, e_s):
        r = e_f / sf
        r = r if e_s is None else np.concatenate([r, e_s.ravel() * w_s])
        return r if keep is None else r[keep]

    if not parameters:
        e_f, e_s = rel(())
        return Fit(name, {}, e_f, e_s, np.zeros((e_f.size + (0 if e_s is None else e_s.size),
                                                  0)), calls[0])
    lo = np.array([p[1] for p in parameters], dtype=float)
    hi = np.array([p[2] for p in parameters], dtype=float)
    logs = np.array([len(p) > 3 and p[3] == "log" for p in parameters])
    lo_u = np.where(logs, np.log(np.where(logs, lo, 1.0)), lo)
    hi_u = np.where(logs, np.log(np.where(logs, hi, 1.0)), hi)

    def to_theta(u):  # u in [0, 1] per parameter
        x = lo_u + np.clip(u, 0.0, 1.0) * (hi_u - lo_u)
        return np.where(logs, np.exp(np.where(logs, x, 0.0)), x)

    def to_u(theta):
        theta = np.clip(np.asarray(theta, dtype=float), lo, hi)
        x = np.where(logs, np.log(np.where(logs, theta, 1.0)), theta)
        return (x - lo_u) / (hi_u - lo_u)

    cache = {}

    def r_of(u):
        key = tuple(np.round(u, 12))
        if key not in cache:
            cache[key] = vector(*rel(to_theta(np.asarray(key))))
        return cache[key]

    def d_theta(theta):
        """The relative residuals' Jacobian in the parameters' units at ``theta`` (from
        the sensitivities of the call there), or None."""
        key = tuple(np.round(np.asarray(theta, dtype=float), 15))
        if key not in sens:
            rel(theta)
        got = sens[key]
        if got is None:
            return None
        if len(got) == 2 and callable(got[1]):  # the derivatives, computed when asked
            try:
                got = sens[key] = _residual_derivatives(measured, got[0], *got[1]())[2:]
            except (ValueError, np.linalg.LinAlgError):  # no response beside this point
                sens[key] = None
                return None
        de_f, de_s = got
        return de_f if de_s is None else np.concatenate([de_f, de_s.reshape(-1, theta.size)])

    def jac_u(u):
        """The Jacobian of ``r_of`` in the unit box (the chain rule through to_theta)."""
        u = np.asarray(np.round(u, 12))
        r_of(u)
        theta = to_theta(u)
        d = d_theta(theta)
        if d is None:
            return np.zeros((r_of(u).size, u.size))
        scale = (hi_u - lo_u) * np.where(logs, theta, 1.0)
        cols = d * scale[None, :]
        w = 1.0 / sf
        w = w if w_s is None else np.concatenate([w, w_s])
        cols = cols * w[:, None]
        return cols if keep is None else cols[keep]

    points = [to_u(s) for s in seeds]
    if grid or not points:
        points += [np.array(g) for g in np.stack(np.meshgrid(
            *[[0.15, 0.5, 0.85]] * len(parameters), indexing="ij"), -1).reshape(
                -1, len(parameters))]
    scored = sorted(((float(r_of(u) @ r_of(u)), i, u) for i, u in enumerate(points)),
                    key=lambda t: (t[0], t[1]))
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
        res = least_squares(r_of, u, bounds=(0.0, 1.0), method="trf", diff_step=1e-4,
                            x_scale=1.0, max_nfev=max_nfev, ftol=FTOL, xtol=FTOL,
                            jac="2-point" if sensitivity is None else jac_u)
        c = float(r_of(res.x) @ r_of(res.x))
        ends.append(np.clip(res.x, 0.0, 1.0))
        if c < best_cost:
            best_cost, best_u = c, np.clip(res.x, 0.0, 1.0)
    theta = to_theta(best_u)
    e_f, e_s = rel(theta)
    size = e_f.size + (0 if e_s is None else e_s.size)
    if not jacobian:
        jac = np.full((size, theta.size), np.nan)
    elif sensitivity is not None and d_theta(theta) is not None:
        jac = d_theta(theta)
    else:
        jac = _jacobian(lambda t: np.concatenate(
            [x.ravel() for x in rel(t) if x is not None]), theta, lo, hi)
    names = [p[0] for p in parameters]
    span = 1e-6
    at = tuple(nm for nm, u in zip(names, best_u, strict=True) if u < span or u > 1 - span)
    return Fit(name, dict(zip(names, (float(t) for t in theta), strict=True)), e_f, e_s, jac,
               calls[0], at, {nm: (float(a), float(b)) for nm, a, b in zip(names, lo, hi,
                                                                          strict=True)})


def _residual_derivatives(measured, model, dF, dS):
    """:func:`residuals` of ``model`` and their derivatives from its modal sensitivities
    (``dF`` (model modes, k) Hz per unit, ``dS`` (sensors, model modes, k)); the pairing
    is held fixed.  The shape residual's scale ``a`` is differentiated too."""
    e_f, e_s = residuals(measured, model)
    k = dF.shape[1]
    de_f = np.zeros((e_f.size, k))
    de_s = None if e_s is None else np.zeros(e_s.shape + (k,))
    shapes = _shapes_at(model, measured.positions)
    if e_s is not None and (shapes is not model.shapes or shapes is None):
        raise StatsError("sensitivities need the model's shapes at the measured positions")
    f_m = measured.frequencies_hz
    for i, j, _ in pair(measured, model, n_modes=e_f.size):
        de_f[i] = dF[j] / f_m[i]
        if de_s is not None:
            phi_m, phi, dphi = measured.shapes[:, i], shapes[:, j], dS[:, j, :]
            pp, pm = float(phi @ phi), float(phi @ phi_m)
            a = pm / max(pp, 1e-300)
            da = (dphi.T @ phi_m) / pp - 2 * pm * (dphi.T @ phi) / pp**2
            de_s[:, i, :] = (np.outer(phi, da) + a * dphi) / np.max(np.abs(phi_m))
    return e_f, e_s, de_f, de_s


def _jacobian(f, theta, lo, hi):
    """Central differences of the relative residuals in the parameters' own units (one
    side at a bound)."""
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


def estimate_noise(fits, noise, measured):
    """The unknown levels of ``noise`` from the best-fitting of ``fits`` (the smallest
    residual variance per degree of freedom)."""
    if noise.known(measured):
        return noise
    best = None
    for f in fits:
        if noise.pooled:
            e = np.concatenate([f.e_f, np.zeros(0) if f.e_s is None else f.e_s.ravel()])
            dof = f.dof
        elif noise.freq is None and noise.freq_hz is None:
            e, dof = f.e_f, f.e_f.size - _leverage(f, noise, measured)[0]
        else:
            e, dof = f.e_s.ravel(), f.e_s.size - f.scales - _leverage(f, noise, measured)[1]
        if dof <= 0.5:
            continue
        var = float(e @ e) / dof
        if best is None or var < best[0]:
            best = (var, dof, f.name)
    if best is None:
        n = measured.n_modes
        raise StatsError(f"{measured.source}: {n} mode(s) leave no degree of freedom to "
                         f"estimate the noise from; state it (--noise-freq, --noise-shape) "
                         f"or give frequency_std in the file")
    level = math.sqrt(best[0])
    if noise.pooled:
        two = _two_levels(fits, noise, measured)
        if two is not None:
            return two
        split = _split_levels(next(f for f in fits if f.name == best[2]), noise, measured)
        if split is not None:
            return Noise(split[0], split[1], "estimated", dof=float(best[1]), model=best[2])
        return Noise(level, None if measured.shapes is None else level, "estimated",
                     dof=float(best[1]), model=best[2])
    if noise.freq is None and noise.freq_hz is None:
        return replace(noise, freq=level, source="estimated", dof=float(best[1]),
                       model=best[2], shape_source=noise.sources["shape"])
    return replace(noise, shape=level, shape_source="estimated", dof=float(best[1]),
                   model=best[2])


def _two_levels(fits, noise, measured):
    """Frequency and shape levels read off the simplest of the candidates within odds 10
    of the one that fits best when each has its own level (the least
    ``n_f ln s_f^2 + n_s ln s_s^2 + k ln n``, the profile likelihood of two unknown
    variances with Schwarz's penalty), when its residuals show the frequencies
    significantly more precise (:func:`_split_levels`); else None.  The
    smallest pooled variance would pick a candidate that fits the many shape entries a
    little better and the few frequencies worse: a clamped-clamped beam under tension,
    its frequencies measured to 0.9% and shapes to 3.9%, read 3.3% off a pair of springs,
    and ``axial_load`` (0.8% on the frequencies) no longer stood out from ``none``."""
    if measured.shapes is None:
        return None
    rows = []
    for f in fits:
        if f.e_s is None:
            continue
        lev_f, lev_s = _leverage(f, noise, measured)
        dof_f = f.e_f.size - lev_f
        dof_s = f.e_s.size - f.scales - lev_s
        if dof_f < 1 or dof_s < 1:
            continue
        var_f = max(float(f.e_f @ f.e_f) / dof_f, MODEL_PRECISION**2)
        var_s = max(float(f.e_s.ravel() @ f.e_s.ravel()) / dof_s, MODEL_PRECISION**2)
        crit = (f.e_f.size * math.log(var_f) + f.e_s.size * math.log(var_s)
                + f.k * max(math.log(f.n), 2.0))
        rows.append((crit, f.k, f.name, f, dof_f + dof_s))
    if not rows:
        return None
    # the simplest of those the data cannot tell from the best (odds below 10): a few
    # frequencies are fitted closer by chance by a candidate with one parameter more
    low = min(r[0] for r in rows)
    _, _, _, f, dof = min((r for r in rows if r[0] <= low + 2 * math.log(EQUIVALENT_ODDS)),
                          key=lambda r: (r[1], r[0]))
    split = _split_levels(f, noise, measured)
    if split is None:
        return None
    return Noise(split[0], split[1], "estimated", dof=float(dof), model=f.name)


def _split_levels(f, noise, measured, significance=0.01, ratio=2.0):
    """Separate frequency and shape levels when the residuals of ``f`` show frequencies
    at least ``ratio`` times more precise than the shapes, significantly (the one-sided
    variance-ratio F test at ``significance``): a modal test's frequencies are often ten
    times more precise than its shapes, and a pooled level then hides a frequency misfit
    in the shapes' noise.  None when one level will do."""
    if f.e_s is None:
        return None
    lev_f, lev_s = _leverage(f, noise, measured)
    dof_f = f.e_f.size - lev_f
    dof_s = f.e_s.size - f.scales - lev_s
    if dof_f < 1 or dof_s < 1:
        return None
    var_f = float(f.e_f @ f.e_f) / dof_f
    var_s = float(f.e_s.ravel() @ f.e_s.ravel()) / dof_s
    if var_f <= 0 or var_s <= 0:
        return None
    F = var_s / var_f
    if F < ratio**2 or _st.f.sf(F, dof_s, dof_f) >= significance:
        return None
    return math.sqrt(var_f), math.sqrt(var_s)


def lack_of_fit(f, noise, measured, pure):
    """The lack-of-fit F test of a candidate's shapes: the p-value of their residual
    variance (per degree of freedom left by its parameters) against the ``pure``
    ``(variance, dof)`` of the shapes' noise estimated without any candidate (Draper &
    Smith, Applied Regression Analysis, sec. 2.1); 1 where either has no degree of
    freedom."""
    if f.e_s is None or pure is None:
        return 1.0
    dof = f.e_s.size - f.scales - _leverage(f, noise, measured)[1]
    if dof < 1 or pure[1] < 1 or pure[0] <= 0:
        return 1.0
    F = float(f.e_s.ravel() @ f.e_s.ravel()) / dof / pure[0]
    return float(_st.f.sf(F, dof, pure[1]))


def _leverage(f, noise, measured):
    """The parameters' leverage in the frequency and shape residuals (trace of the hat
    matrix over each group)."""
    if not f.k:
        return 0.0, 0.0
    _, Jw = f.weighted(noise, measured)
    H = Jw @ np.linalg.pinv(Jw.T @ Jw) @ Jw.T
    d = np.diag(H)
    n_f = f.e_f.size
    return float(d[:n_f].sum()), float(d[n_f:].sum())


@dataclass(frozen=True)
class Judgement:
    """The candidates judged together: the answer (highest evidence), the noise used,
    each candidate's chi2, dof, p-value, probability and standard errors, and the
    candidates the data cannot tell from the answer."""

    best: str
    noise: Noise
    alpha: float
    fits: dict  # name -> Fit
    chi2: dict
    dof: dict
    p_value: dict
    probabilities: dict
    std: dict
    equivalent: list
    estimated_here: bool = False  # the noise was estimated from these very fits

    @property
    def passes(self):
        return self.p_value[self.best] >= self.alpha

    @property
    def testable(self):
        """Whether the answer's goodness of fit is a test (not when the noise was estimated
        from the answer's own residual in this judgement)."""
        return not (self.estimated_here and self.noise.model == self.best)

    def critical(self, name=None):
        """The chi2 value at which a candidate stops passing."""
        return float(_st.chi2.isf(self.alpha, max(self.dof[name or self.best], 1)))


def judge(fits, measured, noise, *, alpha=ALPHA, prefer=None):
    """Judge candidate fits together: complete the noise (estimate the unknown levels),
    then chi2 and p-value per candidate, BIC probabilities, standard errors, and the
    ``equivalent`` list: candidates that pass and whose posterior odds against the answer
    are below 10 (Jeffreys' "strong").  ``prefer`` names the answer when given (the
    search's); otherwise the most probable candidate."""
    fits = {f.name: f for f in fits}
    if not fits:
        raise StatsError("no candidates to judge")
    full = estimate_noise(fits.values(), noise, measured)
    chi2 = {n: f.chi2(full, measured) for n, f in fits.items()}
    dof = {n: f.dof for n, f in fits.items()}
    p = {n: f.p_value(full, measured) for n, f in fits.items()}
    bic = {n: f.bic(full, measured) for n, f in fits.items()}
    low = min(bic.values())
    weights = {n: math.exp(-0.5 * (b - low)) for n, b in bic.items()}
    total = sum(weights.values())
    prob = {n: w / total for n, w in weights.items()}
    best = prefer if prefer in fits else max(prob, key=prob.get)
    std = {n: f.std(full, measured) for n, f in fits.items()}
    equivalent = sorted(n for n in fits if n != best and p[n] >= alpha
                        and prob[n] * EQUIVALENT_ODDS >= prob[best])
    return Judgement(best, full, alpha, fits, chi2, dof, p, prob, std, equivalent,
                     not noise.known(measured))
