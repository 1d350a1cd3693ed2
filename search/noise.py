"""The measurement's noise: where it comes from, and its levels when no one stated them.

Per mode, the standard deviation of the frequency relative to it, and of each mode-shape
entry relative to the mode's largest measured magnitude (the paper's noise model,
``models.modal.corrupt``).  From the file (``frequency_std`` in Hz, ``shape_std``),
stated, or estimated under a prior on instrument precision (``"prior"``);
:class:`Noise` says which, per level.

The prior (:class:`NoisePrior`): a relative frequency noise log-uniform on [1e-4, 0.1]
and a shape noise on [1e-3, 0.3] unless the user states other bounds.  A level estimated
from the data is its posterior median given the best-fitting candidate's residual (its
90% interval reported beside it), so no candidate can buy its fit by a noise larger than
an instrument gives.  The candidates' evidence is then Schwarz's criterion at that
level (the profile over the level, not its integral over the prior: integrated per
candidate, with either of the usual parameter priors, it broke equivalences that few
data cannot resolve -- one frequency, a tip mass and a root spring of one spectrum).

An estimated noise is a *single* relative level for frequencies and shapes when neither is
known (the paper's noise model corrupts both at one percentage), unless the best fit's
residuals show the frequencies at least twice as precise (a one-sided variance-ratio F test
at 1%): then each its own.  Why one level: with 3-6 modes a frequency level of its own
has 1-4 degrees of freedom and is off by more than a factor 1.5 in a third of the cases
(chi-square with 3 dof: its 5% point is 0.12 x 3), whereas the pooled level has 15-35.  A
user whose frequencies are more precise than the shapes states ``--noise-freq`` (or
writes ``frequency_std``) and the shapes' level is then estimated alone.  It is estimated
from the candidate with the smallest residual variance per degree of freedom (the
best-fitting one); that candidate's own goodness of fit then cannot be tested (its chi2
equals its dof by construction), and the reports say so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy import special as _sp
from scipy import stats as _st

from .evidence import simplest

__all__ = ["DEFAULT_PRIOR", "DISCREPANCY_AT_BOUND", "MODEL_PRECISION", "Discrepancy", "Noise",
           "NoisePrior", "StatsError", "discrepancy_of", "estimate_discrepancy",
           "estimate_noise", "known_part_test", "lack_of_fit", "noise_of", "posterior_level",
           "replicate_noise"]

# the models' own numerical error in a frequency, relative, added in quadrature to every
# frequency's noise: the 30- and 40-element FE models of the gap library and the spaces
# are within 7.5e-5 of exact transfer matrices over six modes (tests/models/test_roots.py);
# a frequency read off a stabilization chart to 0.007% would otherwise be judging the
# discretisation, not the structure
MODEL_PRECISION = 1e-4


class StatsError(ValueError):
    """The statistics cannot be formed (no degrees of freedom to estimate the noise)."""


@dataclass(frozen=True)
class NoisePrior:
    """Log-uniform priors on the relative noise levels an instrument gives: ``freq``
    (low, high) of a frequency's standard deviation relative to it, ``shape`` of a shape
    entry's relative to the mode's largest.  The defaults span what modal tests report,
    from a stabilization chart's 0.01% to a hammer test's 10% in frequency (Ewins, Modal
    Testing, 2nd ed., ch. 4) and from 0.1% to 30% in shape."""

    freq: tuple = (1e-4, 0.1)
    shape: tuple = (1e-3, 0.3)

    def __post_init__(self):
        for name in ("freq", "shape"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
                raise ValueError(f"noise prior {name} bounds must satisfy 0 < low < high "
                                 f"(relative standard deviations), got ({lo!r}, {hi!r})")
            object.__setattr__(self, name, (float(lo), float(hi)))

    @property
    def pooled(self):
        """The bounds of one level for both frequencies and shapes: within both priors."""
        lo, hi = max(self.freq[0], self.shape[0]), min(self.freq[1], self.shape[1])
        return (lo, hi) if lo < hi else (min(self.freq[0], self.shape[0]), hi)

    def bounds(self, level):
        """(low, high) of ``level``: "freq", "shape" or "pooled"."""
        return self.pooled if level == "pooled" else getattr(self, level)

    def to_dict(self):
        return {"freq": list(self.freq), "shape": list(self.shape)}


DEFAULT_PRIOR = NoisePrior()


def posterior_level(rss, dof, low, high):
    """The posterior (median, 5%, 95%) of a noise level ``s`` log-uniform on [low, high]
    given a residual sum of squares ``rss`` on ``dof`` degrees of freedom (the density
    ``s^(-dof-1) exp(-rss / 2 s^2)``: ``u = rss / 2 s^2`` is a gamma variate of shape
    dof/2 truncated to the prior's range)."""
    if dof <= 0:
        raise StatsError(f"a noise level needs a degree of freedom, got {dof}")
    if rss <= 0.0:  # a perfect fit: the posterior piles at the lower bound
        return low, low, low
    a = 0.5 * dof
    u_lo, u_hi = rss / (2 * high**2), rss / (2 * low**2)
    p_lo, p_hi = _sp.gammainc(a, u_lo), _sp.gammainc(a, u_hi)

    def at(q):  # the level at the posterior's q quantile (s falls as u rises)
        if p_hi - p_lo <= 1e-300:  # the whole posterior at the nearer bound
            return high if u_lo > a else low
        u = _sp.gammaincinv(a, p_lo + (1 - q) * (p_hi - p_lo))
        return float(np.clip(math.sqrt(rss / (2 * max(u, 1e-300))), low, high))

    return at(0.5), at(0.05), at(0.95)


# a discrepancy estimated at this fraction of its prior's upper bound or more is reported
# as reaching it (every tapered solid of the virtual suite: 0.94 and 0.95 of the bounds)
DISCREPANCY_AT_BOUND = 0.9


@dataclass(frozen=True)
class Discrepancy:
    """The nominal model's own discrepancy (Kennedy & O'Hagan 2001, J. R. Stat. Soc. B
    63(3)): how far a beam model of this kind is from a real beam of its section even
    when nothing is missing, as a relative frequency error of standard deviation
    ``sqrt(a^2 + (c s_i)^2)`` per mode, added to the noise in quadrature.  ``a`` is what
    every mode shares (the clamp's detail, the Poisson effect across the width), ``c``
    scales ``s_i = (h k_i)^2``, the growth of the section's shear and rotary inertia with
    the mode (Timoshenko's correction to an Euler-Bernoulli frequency is about 0.17 s_i
    for an isotropic rectangle); ``shape`` is a shape entry's, relative to the mode's
    largest (a solid's section warps, a slot kinks it, a glued block stiffens its
    footprint, a sensor sits within a few mm of where the file says: k dx, 3% at the
    sixth mode of a 0.8 m beam for 2 mm).  Priors log-uniform: ``a`` on ``prior_a``
    (1e-4, the models' numerical precision, to 1e-2), ``c`` on ``prior_c`` (1e-2 to
    0.3), ``shape`` on ``prior_shape`` (1e-4 to 3e-2).
    Estimated from the best-fitting candidate's frequency residuals when the noise is
    known (``model``: which; ``interval``: the 90% intervals); else at its floor."""

    scale: tuple  # s_i = (h k_i)^2 per measured mode
    a: float = MODEL_PRECISION
    c: float = 0.0
    shape: float = 0.0  # a shape entry's, relative to the mode's largest
    prior_a: tuple = (MODEL_PRECISION, 1e-2)
    prior_c: tuple = (1e-2, 0.3)
    prior_shape: tuple = (1e-4, 3e-2)
    model: str | None = None
    interval: dict | None = None

    def sigma(self, n):
        s = np.asarray(self.scale, dtype=float)[:n]
        return np.sqrt(self.a**2 + (self.c * s) ** 2)

    @property
    def estimated(self):
        return self.model is not None

    def at_bound(self):
        """At its priors' upper ends: the largest discrepancy the priors allow."""
        return replace(self, a=self.prior_a[1], c=self.prior_c[1],
                       shape=self.prior_shape[1] if self.shape else 0.0)

    def to_dict(self):
        out = {"a": self.a, "c": self.c, "shape": self.shape,
               "source": "prior" if self.estimated else "floor",
               "prior": {"a": list(self.prior_a), "c": list(self.prior_c),
                         "shape": list(self.prior_shape)},
               "per_mode": [float(v) for v in self.sigma(len(self.scale))]}
        if self.estimated:
            out["model"] = self.model
            out["posterior"] = {k: {"median": v[0], "interval_90": [v[1], v[2]]}
                                for k, v in (self.interval or {}).items()}
            out["at_prior_bound"] = self.at_prior_bound()
        return out

    def at_prior_bound(self):
        """The parts (``"a"``, ``"shape"``) whose estimate lies within
        :data:`DISCREPANCY_AT_BOUND` of its prior's upper bound: the data ask for at least
        the most model error the prior allows a beam theory of this kind."""
        bounds = {"a": (self.a, self.prior_a[1]), "shape": (self.shape, self.prior_shape[1])}
        return [k for k, (v, high) in bounds.items() if v >= DISCREPANCY_AT_BOUND * high]


def discrepancy_of(beam, frequencies_hz):
    """The :class:`Discrepancy` (at its floor) of a beam model of ``beam``'s section at
    the measured frequencies: ``s_i = (h k_i)^2`` with ``k_i^4 = omega_i^2 m / EI``."""
    w = 2 * np.pi * np.asarray(frequencies_hz, dtype=float)
    k = (w**2 * beam.mass_per_length / beam.EI) ** 0.25
    return Discrepancy(tuple(float(v) for v in (beam.height * k) ** 2))


def estimate_discrepancy(fits, noise, measured, alpha, grid=41):
    """``noise`` with its discrepancy estimated from the best-fitting of ``fits`` (the
    smallest chi-square per degree of freedom at the floor, frequencies and shapes) when
    none of them passes at the floor (at significance ``alpha``): the posterior medians of ``a`` and
    ``c`` on a log grid over their priors, the frequencies' likelihood normal with the
    known noise and the discrepancy added in quadrature.  Unchanged when a candidate
    passes at the floor (the data then need no discrepancy, and every p-value stays a
    test), when there is no discrepancy to estimate, or when the frequency noise is not
    known (its estimate then holds the discrepancy: the two are one variance)."""
    d = noise.discrepancy
    if d is None or d.estimated or noise.sources["freq"] == "prior" or (
            noise.freq is None and noise.freq_hz is None):
        return noise
    fits = list(fits)
    if any(f.dof > 0 and f.p_value(noise, measured) >= alpha for f in fits):
        return noise
    n = measured.n_modes
    floor = replace(noise, discrepancy=replace(d, a=d.prior_a[0], c=0.0, model=None))
    sf, _ = floor.sigmas(measured)
    noise_only = np.sqrt(np.maximum(sf**2 - d.prior_a[0] ** 2, 0.0))
    # the best fit over all its data at the floor: a fit that misses the shapes cannot
    # set the discrepancy (its frequencies alone would let the discrepancy absorb an
    # effect the shapes show)
    best = min((f for f in fits if f.e_f.size - f.k > 0 and f.dof > 0),
               key=lambda f: f.chi2(floor, measured) / f.dof, default=None)
    if best is None:
        return noise
    e2 = best.e_f[:n] ** 2
    s = np.asarray(d.scale, dtype=float)[:n]
    la = np.linspace(*np.log(d.prior_a), grid)
    lc = np.linspace(*np.log(d.prior_c), grid)
    A, C = np.exp(la)[:, None, None], np.exp(lc)[None, :, None]
    var = noise_only**2 + A**2 + (C * s) ** 2
    logl = -0.5 * np.sum(np.log(var) + e2 / var, axis=2)
    post = np.exp(logl - logl.max())
    post /= post.sum()

    def quantiles(marginal, axis):
        cdf = np.cumsum(marginal)
        return tuple(float(np.exp(np.interp(q, cdf, axis))) for q in (0.5, 0.05, 0.95))

    qa, qc = quantiles(post.sum(axis=1), la), quantiles(post.sum(axis=0), lc)
    interval, shape = {"a": qa, "c": qc}, 0.0
    _, ss = floor.sigmas(measured)
    if best.e_s is not None and ss is not None and noise.sources["shape"] != "prior":
        e2 = best.e_s ** 2  # (sensors, modes), each mode's own noise
        lq = np.linspace(*np.log(d.prior_shape), 2 * grid)
        var = ss[None, None, :] ** 2 + np.exp(lq)[:, None, None] ** 2
        logl = -0.5 * np.sum(np.log(var) + e2[None] / var, axis=(1, 2))
        p = np.exp(logl - logl.max())
        qs = quantiles(p / p.sum(), lq)
        interval["shape"], shape = qs, qs[0]
    return replace(noise, discrepancy=replace(d, a=qa[0], c=qc[0], shape=shape,
                                              model=best.name, interval=interval))


def discrepancy_evidence(fits, noise, measured, grid=31):
    """{name: -2 ln evidence} of ``fits`` with the model discrepancy of ``noise``
    marginalised over its priors, each fit at its own level: the likelihood of its
    frequency residuals (the known noise and ``sqrt(a^2 + (c s_i)^2)`` in quadrature) and,
    where the shapes' noise is known, of its shape residuals (with the shapes' entry),
    averaged over a log grid of the log-uniform priors, and Schwarz's ``k ln n`` for its
    own parameters (as :meth:`search.stats.Fitted.bic`).  One candidate's discrepancy
    plugged into every other's would favour the one it was read off: a flexible
    candidate that absorbs the beam model's own error then wins over a simpler one that
    fits as well at a level of its own."""
    d = noise.discrepancy
    n = measured.n_modes
    floor = replace(noise, discrepancy=replace(d, a=d.prior_a[0], c=0.0, shape=0.0))
    sf, ss = floor.sigmas(measured)
    s = np.asarray(d.scale, dtype=float)[:n]
    a = np.exp(np.linspace(*np.log(d.prior_a), grid))[:, None, None]
    c = np.exp(np.linspace(*np.log(d.prior_c), grid))[None, :, None]
    var_f = np.maximum(sf**2 - d.prior_a[0] ** 2, 0.0) + a**2 + (c * s) ** 2
    shapes = ss is not None and noise.sources["shape"] != "prior"
    if shapes:  # (grid, 1, modes): the shapes' entry of the discrepancy on its own grid
        q = np.exp(np.linspace(*np.log(d.prior_shape), grid))[:, None, None]
        var_s = ss[None, None, :] ** 2 + q**2

    def log_mean_exp(v):
        top = float(np.max(v))
        return top + math.log(float(np.mean(np.exp(v - top))))

    out = {}
    for f in fits:
        lf = log_mean_exp(-0.5 * np.sum(np.log(2 * np.pi * var_f) + f.e_f**2 / var_f,
                                        axis=2))
        ls = 0.0
        if f.e_s is not None and ss is not None:
            if shapes:
                ls = log_mean_exp(-0.5 * np.sum(np.log(2 * np.pi * var_s)
                                                + f.e_s[None] ** 2 / var_s, axis=(1, 2)))
            else:  # an estimated level, the same for every candidate
                ls = -0.5 * float(np.sum(f.e_s**2 / ss[None, :] ** 2))
        out[f.name] = -2 * (lf + ls) + f.k * max(math.log(f.n), 2.0)
    return out


@dataclass(frozen=True)
class Noise:
    """The measurement's noise: ``freq`` and ``shape`` relative standard deviations (None
    when unknown), per mode ``freq_hz`` / ``shape_per_mode`` when a file gave them, the
    ``source`` ("file", "stated", "prior": estimated under the instrument ``prior``; the
    shapes' own in ``shape_source`` when it differs, the whole then "mixed"), and for an
    estimate its degrees of freedom, the candidate it was read from and ``interval``:
    {level: (median, 5%, 95%)} of its posterior ("pooled" for one level of both)."""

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
    prior: NoisePrior = DEFAULT_PRIOR
    interval: dict | None = None
    count: int | None = None  # replicates averaged: their mean's noise is 1/sqrt(count)
    # the nominal model's discrepancy (:class:`Discrepancy`); None: the models' numerical
    # precision alone, MODEL_PRECISION
    discrepancy: Discrepancy | None = None

    @property
    def sources(self):
        return {"freq": self.source, "shape": self.shape_source or self.source}

    @property
    def estimated(self):
        return "prior" in self.sources.values()

    def at_prior_bound(self):
        """This noise with each estimated level at its prior's upper bound: the noisiest
        an instrument gives, at which a fit rejected is rejected under any such noise."""
        pooled = "pooled" in (self.interval or {})
        src = self.sources

        def high(level):
            return self.prior.bounds("pooled" if pooled else level)[1]

        d = self.discrepancy
        return replace(self, freq=high("freq") if src["freq"] == "prior" else self.freq,
                       shape=high("shape") if src["shape"] == "prior" and self.shape
                       is not None else self.shape,
                       discrepancy=d.at_bound() if d is not None and d.estimated else d)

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
        floor = MODEL_PRECISION if self.discrepancy is None else \
            self.discrepancy.sigma(n)
        sf = np.sqrt(sf**2 + floor**2)
        ss = None
        if measured.shapes is not None:
            if self.shape_per_mode is not None:
                ss = np.asarray(self.shape_per_mode, dtype=float)[:n]
            else:
                level = self.shape if self.shape is not None else (
                    guess_s or (self.freq if self.freq is not None else float(np.median(sf))))
                ss = np.full(n, level)
            if self.discrepancy is not None and self.discrepancy.shape:
                ss = np.sqrt(ss**2 + self.discrepancy.shape**2)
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
        if "replicates" in src.values():
            out["dof"] = self.dof
        if self.discrepancy is not None:
            out["discrepancy"] = self.discrepancy.to_dict()
        if self.estimated:
            out["dof"], out["model"] = self.dof, self.model
            out["prior"] = self.prior.to_dict()
            out["posterior"] = {k: {"median": v[0], "interval_90": [v[1], v[2]]}
                                for k, v in (self.interval or {}).items()}
        return out


def replicate_noise(measurements, *, min_mac=0.8):
    """The noise of replicate measurements of one state, free of every model: the mean
    ModalData (frequencies, and the shapes scaled onto the first's by least squares) and
    a :class:`Noise` (source ``"replicates"``) of the mean, from the pooled relative
    scatter about it (frequencies on ``modes x (R - 1)`` degrees of freedom, shape entries
    on ``(sensors - 1) x modes x (R - 1)``), divided by sqrt(R).  The replicates must have
    the same modes in order (MAC >= ``min_mac`` with the first's shapes, frequencies
    within 10%) at the same sensors; a StatsError names the one that does not."""
    from models.modal import ModalData, mac

    ms = list(measurements)
    if len(ms) < 2:
        raise StatsError(f"replicates need two measurements or more, got {len(ms)}")
    first = ms[0]
    n = first.n_modes
    for m in ms[1:]:
        if m.n_modes != first.n_modes:
            raise StatsError(f"{m.source}: {m.n_modes} modes, where {first.source} has "
                             f"{first.n_modes}; replicates of one state have the same modes")
        if (m.shapes is None) != (first.shapes is None) or (
                m.positions is not None and first.positions is not None and (
                    m.positions.shape != first.positions.shape
                    or not np.allclose(m.positions, first.positions))):
            raise StatsError(f"{m.source}: not at the sensors of {first.source}; "
                             f"replicates are measured at the same sensors")
        far = np.flatnonzero(abs(m.frequencies_hz / first.frequencies_hz - 1) > 0.1)
        if far.size:
            i = int(far[0])
            raise StatsError(f"{m.source}: mode {i + 1} at {m.frequencies_hz[i]:.6g} Hz, "
                             f"more than 10% from {first.source}'s {first.frequencies_hz[i]:.6g}"
                             f" Hz; replicates of one state have the same modes in order")
        if m.shapes is not None:
            bad = np.flatnonzero(np.diag(mac(m.shapes, first.shapes)) < min_mac)
            if bad.size:
                raise StatsError(f"{m.source}: mode {int(bad[0]) + 1}'s shape has MAC < "
                                 f"{min_mac} with {first.source}'s; replicates of one state "
                                 f"have the same modes in order")
    R = len(ms)
    f = np.array([m.frequencies_hz[:n] for m in ms])  # (R, modes)
    f_mean = f.mean(axis=0)
    dof_f = n * (R - 1)
    s_f = math.sqrt(float(np.sum((f / f_mean - 1) ** 2)) / dof_f)
    shapes = s_s = dof_s = None
    if first.shapes is not None:
        ref = first.shapes[:, :n]
        aligned = []
        for m in ms:
            phi = m.shapes[:, :n]
            a = np.sum(phi * ref, axis=0) / np.sum(phi * phi, axis=0)
            aligned.append(phi * a)
        aligned = np.array(aligned)  # (R, sensors, modes)
        shapes = aligned.mean(axis=0)
        peak = np.max(abs(shapes), axis=0)
        dof_s = (ref.shape[0] - 1) * n * (R - 1)
        if dof_s < 1:
            raise StatsError(f"{first.source}: one sensor leaves the shapes' scatter no "
                             f"degree of freedom")
        s_s = math.sqrt(float(np.sum(((aligned - shapes) / peak) ** 2)) / dof_s)
    names = ", ".join(m.source for m in ms)
    mean = ModalData(f_mean, shapes, first.positions, source=f"mean of {R} replicates "
                     f"({names})")
    root = math.sqrt(R)
    noise = Noise(max(s_f, 1e-12) / root, None if s_s is None else max(s_s, 1e-12) / root,
                  "replicates", dof=float(dof_f if dof_s is None else dof_f + dof_s),
                  count=R)
    return mean, noise


def noise_of(measured, freq=None, shape=None, prior=None, otherwise=None):
    """The noise of ``measured``: the file's ``frequency_std`` / ``shape_std`` when it has
    them, else the stated relative levels ``freq`` / ``shape``, else ``otherwise`` (a
    :class:`Noise` from elsewhere: replicates', or one a tracker carries) when given, else
    unknown (to be estimated under ``prior``, a :class:`NoisePrior`, default
    :data:`DEFAULT_PRIOR`: :func:`search.stats.judge` does it)."""
    prior = DEFAULT_PRIOR if prior is None else prior
    noise = replace(_noise_of(measured, freq, shape), prior=prior)
    if otherwise is not None and not noise.known(measured):
        return otherwise
    return noise


def _noise_of(measured, freq, shape):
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
    return Noise(None, None, "prior")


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
    var, dof, model = best
    prior = noise.prior
    if noise.pooled:
        two = _two_levels(fits, noise, measured)
        if two is None:
            split = _split_levels(next(f for f in fits if f.name == model), noise, measured)
            if split is not None:
                two = (*split, dof, model)
        if two is not None:
            s_f, s_s = (posterior_level(v, d, *prior.bounds(k))
                        for v, d, k in ((two[0], two[1], "freq"), (two[2], two[3], "shape")))
            return replace(noise, freq=s_f[0], shape=s_s[0], source="prior",
                           dof=float(two[4]), model=two[5],
                           interval={"freq": s_f, "shape": s_s})
        kind = "freq" if measured.shapes is None else "pooled"
        s = posterior_level(var * dof, dof, *prior.bounds(kind))
        return replace(noise, freq=s[0], shape=None if measured.shapes is None else s[0],
                       source="prior", dof=float(dof), model=model, interval={kind: s})
    if noise.freq is None and noise.freq_hz is None:
        s = posterior_level(var * dof, dof, *prior.freq)
        return replace(noise, freq=s[0], source="prior", dof=float(dof), model=model,
                       shape_source=noise.sources["shape"], interval={"freq": s})
    s = posterior_level(var * dof, dof, *prior.shape)
    return replace(noise, shape=s[0], shape_source="prior", dof=float(dof), model=model,
                   interval={"shape": s})


def _two_levels(fits, noise, measured):
    """Frequency and shape levels read off the simplest of the candidates within odds 10
    of the one that fits best when each has its own level (the least
    ``n_f ln s_f^2 + n_s ln s_s^2 + k ln n``, the profile likelihood of two unknown
    variances with Schwarz's penalty), when its residuals show the frequencies
    significantly more precise (:func:`_split_levels`); else None.  Why not the smallest
    pooled variance: it favours a candidate that fits the many shape entries a little
    better and the few frequencies worse, and its one level then hides a frequency misfit
    in the shapes' noise."""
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
    # the simplest of those the data cannot tell from the best: a few frequencies are
    # fitted closer by chance by a candidate with one parameter more
    by_name = {r[2]: r for r in rows}
    _, _, _, f, dof = by_name[simplest({n: r[0] for n, r in by_name.items()},
                                       lambda n: by_name[n][1])]
    split = _split_levels(f, noise, measured)
    if split is None:
        return None
    return (*split, dof, f.name)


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
    return var_f * dof_f, dof_f, var_s * dof_s, dof_s


def known_part_test(f, noise, measured):
    """The p-value of a candidate's residuals in the levels of ``noise`` that were *not*
    estimated (a file's frequency_std beside an estimated shape level, say): their
    chi-square on their count less the parameters' leverage in them.  None when both
    levels were estimated, or neither, or no degree of freedom is left."""
    src = noise.sources
    if measured.shapes is None or (src["freq"] == "prior") == (src["shape"] == "prior"):
        return None
    r, _ = f.weighted(noise, measured)
    n_f = f.e_f.size
    lev_f, lev_s = _leverage(f, noise, measured)
    if src["freq"] != "prior":
        part, dof = r[:n_f], n_f - lev_f
    else:
        part, dof = r[n_f:], r.size - n_f - f.scales - lev_s
    if dof < 0.5:
        return None
    return float(_st.chi2.sf(float(part @ part), dof))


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
