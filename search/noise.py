"""The measurement's noise: where it comes from, and its levels when no one stated them.

Per mode, the standard deviation of the frequency relative to it, and of each mode-shape
entry relative to the mode's largest measured magnitude (the paper's noise model,
``models.modal.corrupt``).  From the file (``frequency_std`` in Hz, ``shape_std``),
stated, or estimated; :class:`Noise` says which.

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
from scipy import stats as _st

from .evidence import simplest

__all__ = ["MODEL_PRECISION", "Noise", "StatsError", "estimate_noise", "lack_of_fit",
           "noise_of"]

# the models' own numerical error in a frequency, relative, added in quadrature to every
# frequency's noise: the 30- and 40-element FE models of the gap library and the spaces
# are within 7.5e-5 of exact transfer matrices over six modes (tests/models/test_roots.py);
# a frequency read off a stabilization chart to 0.007% would otherwise be judging the
# discretisation, not the structure
MODEL_PRECISION = 1e-4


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
