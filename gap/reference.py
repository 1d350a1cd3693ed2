"""A change diagnosed from a measured reference state: the reference calibrates the
nominal, the change is read on the shifts between the two measurements.

Two steps, each public::

    calibrate(nominal, reference, ...)          -> Calibration   what the reference fixed
    diagnose_change(nominal, measured, reference, ...) -> Diagnosis  what changed since

**Calibration** fits the nominal to the reference with the smallest set of calibration
parameters the judgement of :mod:`search.stats` accepts (the one odds rule, simplest
among equivalents): a factor on Young's modulus, a factor on the density (only where a
mass on the beam separates it from E: a spectrum alone depends on E/rho), and the
flexibility of each supported end (a clamp made a rotational spring, a pin a
translational one: :func:`gap.effects.support_flexibility`'s rule).  Every subset of
them is a :class:`search.stats.Candidate`, fitted and judged in the reference's noise.

**The change** is judged on the shifts, which cancel the model error the two states share
(the clamp's detail, the real section, sensors and exciter: Salawu 1997, Shock Vib. Dig.
29(5); Friswell & Mottershead 1995, ch. 6).  Each measured mode i paired with the
reference's mode k, and that with the calibrated model's mode j, gives the shifted
mode ``f_j^cal * f_i / f_k^ref`` with the shape ``phi_j^cal + (phi_i - phi_k^ref)``
(each scaled onto the reference's by least squares).  A candidate's residual on it is
then its predicted shift less the measured shift, to first order.  The shift's noise is
both measurements': per mode, the relative variances added (a level known for one of
the two is taken for the other: one instrument); unknown, it is estimated under the
instrument prior widened by sqrt(2) (a difference of two measurements).  The diagnosis
(:func:`gap.diagnose`) then runs on the calibrated beam, with each end the calibration
made springs free to stiffen or loosen (``support_flexibility`` there: a factor on each
of its springs).

Reference and measurement must be of one structure: the same sensors, the same ends
(an end that stands still in one and moves in the other), a fundamental within a factor
2; otherwise a DiagnosisError names the difference.
"""

from __future__ import annotations

import hashlib
import itertools
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from models.beam import Beam
from models.modal import ModalData
from search.noise import DEFAULT_PRIOR, Noise, NoisePrior, noise_of
from search.objectives import pair
from search.stats import ALPHA
from search.stats import fit as fit_candidate
from search.stats import judge as judge_fits
from search.stats import select as select_answer

from .diagnose import DiagnosisError, diagnose, prepare
from .effects import EFFECTS, Effect, support_flexibility

__all__ = ["Calibration", "calibrate", "calibration_effects", "change_library",
           "diagnose_calibrated", "diagnose_change", "same_structure", "shifted"]

# an end sensor moving by less than this fraction of a mode's peak stands still (a
# support), by more than MOVING it moves (a free end); between the two it is a support
# that may have loosened, which a change can be
STILL, MOVING = 0.1, 0.5
SENSOR_TOLERANCE = 1e-3  # of the length: sensors this close are the same sensor


def calibration_effects(nominal):
    """The calibration parameters that apply to ``nominal``, as groups of Effects tried
    together or not at all: a factor on E; a factor on the density where a mass on the
    beam tells it from E; each supported end's flexibility -- a pin's translational
    spring, a clamp's rotational spring or both its springs (a clamp gives in rotation
    first, and in both on a pad)."""
    out = [(Effect("youngs_modulus", "calibration", "", ("factor on E",),
                   lambda b: [(0.5, 2.0)], (False,),
                   lambda b, v: replace(b, youngs_modulus=b.youngs_modulus * v[0])),)]
    if any(a.mass > 0 for a in nominal.attachments):
        out.append((Effect("density", "calibration", "", ("factor on density",),
                           lambda b: [(0.5, 2.0)], (False,),
                           lambda b, v: replace(b, density=b.density * v[0])),))
    for side in ("left", "right"):
        kind = getattr(nominal, side)
        if kind == "pinned":
            out.append((support_flexibility(side),))
        elif kind == "clamped":
            out.append((support_flexibility(side), _clamp(side)))
    return out


def _clamp(side):
    """A clamped end on both springs: it gives in translation and rotation (a pad)."""
    def apply(beam, values):
        b = beam.with_ends("free" if side == "left" else beam.left,
                           "free" if side == "right" else beam.right)
        return b.with_spring(0.0 if side == "left" else beam.length,
                             translational=values[0], rotational=values[1])

    def bounds(b):
        return [(1e-1 * 3 * b.EI / b.length**3, 1e6 * 3 * b.EI / b.length**3),
                (1e-3 * b.EI / b.length, 1e5 * b.EI / b.length)]

    return Effect("clamp_flexibility", "calibration", side,
                  ("translational stiffness (N/m)", "rotational stiffness (N m/rad)"),
                  bounds, (True, True), apply)


def _sets(groups):
    """Every choice of at most one effect per group (a group left out included)."""
    return [tuple(e for e in pick if e is not None)
            for pick in itertools.product(*[(None, *g) for g in groups])]


@dataclass(frozen=True)
class Calibration:
    """What a reference measurement fixed: the ``nominal`` and calibrated ``beam``, the
    candidate ``chosen`` (its calibration parameters' labels joined by "+", "nominal"
    for none), the fitted ``parameters`` (SI, by name) and their standard errors
    (``uncertainty``), chi-square, dof, p-value, whether it ``passes`` at alpha and is
    ``testable`` (with the reason when not), every candidate's ``probabilities``, the
    ones the data cannot tell from it (``equivalent``), the reference's ``noise``, its
    ``source`` and that file's ``sha256`` (None when it is no file), and the ``effects``
    applied, in order (for :func:`change_library`)."""

    nominal: Beam
    beam: Beam
    chosen: str
    parameters: dict
    uncertainty: dict
    chi2: float
    dof: int
    p_value: float
    passes: bool
    testable: bool
    untestable_reason: str | None
    probabilities: dict
    equivalent: list
    noise: dict
    source: str
    sha256: str | None
    effects: tuple = field(default=(), repr=False)
    response: ModalData | None = field(default=None, repr=False)  # at the sensors

    def to_dict(self):
        """The JSON object of ``tvsid calibrate --json`` (and ``calibration`` of a change
        diagnosis)."""
        return {"chosen": self.chosen, "parameters": self.parameters,
                "uncertainty": self.uncertainty, "chi2": self.chi2, "dof": self.dof,
                "p_value": self.p_value, "passes": self.passes, "testable": self.testable,
                "untestable_reason": self.untestable_reason,
                "probabilities": self.probabilities, "equivalent": self.equivalent,
                "noise": self.noise, "source": self.source, "sha256": self.sha256,
                "beam": _beam_dict(self.beam)}

    def provenance(self):
        """The ``[calibration]`` table of the calibrated beam's TOML."""
        out = {"source": self.source, "chosen": self.chosen, "chi2": self.chi2,
               "dof": self.dof, "p_value": self.p_value}
        if self.sha256:
            out["sha256"] = self.sha256
        out["parameters"] = dict(self.parameters)
        out["uncertainty"] = {k: v for k, v in self.uncertainty.items() if v is not None}
        return out


def calibrate(nominal, reference, *, noise_freq=None, noise_shape=None, noise_prior=None,
              noise=None, alpha=ALPHA, n_elements=30, cache=None):
    """The nominal Beam fitted to the ``reference`` ModalData with the smallest set of
    calibration parameters (:func:`calibration_effects`) the judgement accepts; a
    :class:`Calibration`.  The noise as in :func:`gap.diagnose`.  When no set passes,
    the most probable one is returned, ``passes`` False."""
    problem = prepare(nominal, reference, noise_freq=noise_freq, noise_shape=noise_shape,
                      alpha=alpha, n_elements=n_elements, cache=cache,
                      noise_prior=noise_prior, noise=noise, pairs=False)
    sets = sorted(_sets(calibration_effects(nominal)), key=len)
    fits, made = [], {}
    for chosen in sets:
        name = "+".join(e.label for e in chosen) or "nominal"
        box = _box(nominal, chosen)
        c = problem.candidate(name, lambda v, chosen=chosen: _apply(nominal, chosen, v),
                              box, "euler", parts=len(chosen))
        stiff = [tuple(p.clip(1.0) if not p.log else p.high / 10 for p in box)]
        fits.append(fit_candidate(c, reference, problem.noise, seeds=stiff))
        made[name] = chosen
    j = judge_fits(fits, reference, problem.noise, alpha=alpha, pure=problem.pure)
    v = select_answer(j)
    rec = j[v.answer]
    chosen = made[v.answer]
    values = [rec.values[p.name] for p in _box(nominal, chosen)]
    src = str(reference.source)
    beam = _apply(nominal, chosen, values)
    return Calibration(nominal, beam, v.answer,
                       dict(rec.values), dict(rec.std), float(rec.chi2), int(rec.dof),
                       float(rec.p_value),
                       v.passes, rec.testable, rec.untestable, j.probabilities,
                       v.equivalent, j.noise.to_dict(), src, _sha256(src), tuple(chosen),
                       problem.response(beam))


def _box(nominal, effects):
    """The Parameter box of calibration ``effects`` on ``nominal``, named by label."""
    return tuple(replace(p, name=f"{e.label}: {p.name}") for e in effects
                 for p in e.parameters_on(nominal))


def _apply(nominal, effects, values):
    beam, k = nominal, 0
    for e in effects:
        m = len(e.parameters)
        beam = e.apply(beam, list(values[k:k + m]))
        k += m
    return beam


def _sha256(path):
    p = Path(path)
    if not p.is_file():
        return None
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _beam_dict(beam):
    return {"youngs_modulus": beam.youngs_modulus, "density": beam.density,
            "left": beam.left, "right": beam.right,
            "springs": [{"position": a.position, "translational": a.translational,
                         "rotational": a.rotational} for a in beam.attachments
                        if a.translational or a.rotational]}


def change_library(calibration, library=EFFECTS):
    """The candidate effects of a change from a calibrated reference: the library's,
    with each end the calibration made springs free to change their stiffness
    (``support_flexibility`` there: a factor from 1e-3 to 1e2 on each calibrated spring)
    instead of the nominal end's effects, which no longer apply to it."""
    sprung = {e.where for e in calibration.effects if e.where in ("left", "right")}
    out = [e for e in library if not (e.where in sprung or (e.where == "both" and sprung))]
    for side in ("left", "right"):
        if side in sprung:
            x = 0.0 if side == "left" else calibration.beam.length
            kt, kr = calibration.beam.end_attachment(side)[:2]
            kinds = tuple(k for k, v in (("translational", kt), ("rotational", kr)) if v)
            out.append(_respring(side, x, getattr(calibration.beam, side), kinds))
    return tuple(out)


def _respring(side, x, end, kinds):
    """The calibrated springs of an end (at ``x``; ``kinds``: "translational",
    "rotational" or both) each scaled by a factor of its own: a support loosened or
    tightened since the reference (a clamp's two springs need not change alike)."""
    def apply(beam, values):
        at = [a for a in beam.attachments if a.position == x and not a.mass
              and (a.translational or a.rotational)]
        out = replace(beam, attachments=tuple(a for a in beam.attachments if a not in at))
        factor = dict(zip(kinds, values, strict=True))
        for a in at:
            out = out.with_spring(x, translational=a.translational * factor.get(
                "translational", 1.0), rotational=a.rotational * factor.get("rotational", 1.0))
        return out

    return Effect("support_flexibility", "boundary", side,
                  tuple(f"factor on the {k} spring" for k in kinds),
                  lambda b: [(1e-3, 1e2)] * len(kinds), (True,) * len(kinds), apply,
                  applies=lambda b: getattr(b, side) == end)


def same_structure(reference, measured, length):
    """None when ``reference`` and ``measured`` are of one structure, else the
    difference in one sentence: other sensors, an end that stands still in one and moves
    in the other, a fundamental more than a factor 2 apart."""
    a, b = reference, measured
    if (a.positions is None) != (b.positions is None) or (
            a.positions is not None and (a.positions.shape != b.positions.shape or not
                                         np.allclose(a.positions, b.positions, rtol=0,
                                                     atol=SENSOR_TOLERANCE * length))):
        def where(m):
            return "no sensors" if m.positions is None else \
                f"{m.positions.size} sensors at " + ", ".join(f"{x:.4g}" for x in
                                                              m.positions) + " m"
        return (f"{b.source} has {where(b)}, the reference {a.source} {where(a)}: a change "
                f"is read between measurements at the same sensors")
    ratio = b.frequencies_hz[0] / a.frequencies_hz[0]
    if not 0.5 <= ratio <= 2.0:
        return (f"{b.source}'s first mode ({b.frequencies_hz[0]:.4g} Hz) is {ratio:.3g} "
                f"times the reference's ({a.frequencies_hz[0]:.4g} Hz): not one structure")
    if a.shapes is not None and b.shapes is not None:
        for side, row in (("left", 0), ("right", -1)):
            if abs(a.positions[row] - (0.0 if side == "left" else length)) > \
                    SENSOR_TOLERANCE * length:
                continue  # no sensor at that end
            ma, mb = _end_motion(a, row), _end_motion(b, row)
            if (ma < STILL) != (mb < STILL) and max(ma, mb) > MOVING:
                still, moves = (a, b) if ma < mb else (b, a)
                return (f"the {side} end stands still in {still.source} and moves in "
                        f"{moves.source} ({max(ma, mb):.2f} of the shapes' peak): not the "
                        f"same boundary")
    return None


def _end_motion(m, row):
    """The median over modes of the end sensor's motion, of each mode's peak."""
    s = np.abs(m.shapes)
    return float(np.median(s[row] / s.max(axis=0)))


def shifted(calibrated, reference, measured):
    """The measured modes moved onto the calibrated model by the shifts from the
    reference (see the module text): ``(ModalData, pairs)`` with ``pairs`` the
    (measured, reference, calibrated) mode indices used, 0-based.  ``calibrated``: the
    calibrated model's ModalData at the sensors."""
    shapes = reference.shapes is not None and measured.shapes is not None
    ref = reference if shapes else reference.without_shapes()
    now = measured if shapes else measured.without_shapes()
    to_ref = {i: k for i, k, _ in pair(now, ref)}
    to_cal = {k: j for k, j, _ in pair(ref, calibrated)}
    rows = [(i, k, to_cal[k]) for i, k in sorted(to_ref.items()) if k in to_cal]
    if not rows:
        raise DiagnosisError(f"{measured.source}: no mode pairs with the reference's")
    f = np.array([calibrated.frequencies_hz[j] * now.frequencies_hz[i]
                  / ref.frequencies_hz[k] for i, k, j in rows])
    phi = None
    if shapes:
        from search.objectives import _shapes_at

        cal = _shapes_at(calibrated, ref.positions)
        cols = []
        for i, k, j in rows:
            r = ref.shapes[:, k] / np.max(np.abs(ref.shapes[:, k]))
            cols.append(_onto(cal[:, j], r) + _onto(now.shapes[:, i], r) - r)
        phi = np.column_stack(cols)
    order = np.argsort(f, kind="stable")
    rows = [rows[i] for i in order]
    md = ModalData(f[order], None if phi is None else phi[:, order], measured.positions,
                   source=f"{measured.source} shifted from the reference {reference.source}")
    return md, rows


def _onto(phi, ref):
    """``phi`` scaled onto ``ref`` by least squares."""
    return phi * float(phi @ ref) / max(float(phi @ phi), 1e-300)


def shift_noise(reference, measured, rows, shifted_md, *, noise_freq=None,
                noise_shape=None, noise_prior=None, noise=None):
    """The noise of the shifted modes (the module text): a :class:`search.noise.Noise`
    with per-mode levels where both measurements' are known (one's taken for the
    other's where only one is), else None with the prior to estimate it under (the
    instrument prior widened by sqrt(2)); returns ``(noise or None, prior)``.
    ``noise``: the reference's from elsewhere (replicates: the measurement, one of the
    instrument's, then has sqrt(count) times their mean's)."""
    prior = DEFAULT_PRIOR if noise_prior is None else noise_prior
    wide = NoisePrior(freq=tuple(v * math.sqrt(2) for v in prior.freq),
                      shape=tuple(v * math.sqrt(2) for v in prior.shape))
    single = None
    if noise is not None and noise.count:
        root = math.sqrt(noise.count)
        single = replace(noise, freq=None if noise.freq is None else noise.freq * root,
                         shape=None if noise.shape is None else noise.shape * root, count=None)
    a = noise_of(reference, noise_freq, noise_shape, prior, otherwise=noise)
    b = noise_of(measured, noise_freq, noise_shape, prior, otherwise=single or noise)
    fa, sa = _levels(a, reference)
    fb, sb = _levels(b, measured)
    ka, kb = [r[1] for r in rows], [r[0] for r in rows]

    def both(x, y, ix, iy):
        if x is None and y is None:
            return None
        x = y[iy] if x is None else x[ix]
        y = x if y is None else y[iy]
        return np.sqrt(x**2 + y**2)

    sf = both(fa, fb, ka, kb)
    ss = both(sa, sb, ka, kb) if shifted_md.shapes is not None else None
    if sf is None and ss is None:
        return None, wide
    src = b.sources  # the measured state's, where the two states' sources differ
    f_hz = None if sf is None else tuple(float(v) for v in sf * shifted_md.frequencies_hz)
    return Noise(None if sf is None else float(np.median(sf)),
                 None if ss is None else float(np.median(ss)),
                 src["freq"] if sf is not None else "prior", freq_hz=f_hz,
                 shape_per_mode=None if ss is None else tuple(float(v) for v in ss),
                 shape_source=None if ss is None else src["shape"], prior=wide), wide


def _levels(noise, measured):
    """Per mode (relative frequency std or None, relative shape std or None): the known
    levels of ``noise`` only."""
    f = s = None
    if noise.freq_hz is not None:
        f = np.asarray(noise.freq_hz, dtype=float) / measured.frequencies_hz
    elif noise.freq is not None and noise.sources["freq"] != "prior":
        f = np.full(measured.n_modes, noise.freq)
    if measured.shapes is not None:
        if noise.shape_per_mode is not None:
            s = np.asarray(noise.shape_per_mode, dtype=float)
        elif noise.shape is not None and noise.sources["shape"] != "prior":
            s = np.full(measured.n_modes, noise.shape)
    return f, s


def diagnose_change(nominal, measured, reference, *, noise_freq=None, noise_shape=None,
                    noise_prior=None, noise=None, alpha=ALPHA, n_elements=30, library=EFFECTS,
                    **options):
    """What changed between the ``reference`` and ``measured`` ModalData of the
    ``nominal`` Beam's structure: :func:`calibrate` on the reference, then
    :func:`gap.diagnose` of the shifted modes (:func:`shifted`) against the calibrated
    beam, with :func:`change_library`.  Returns the :class:`gap.Diagnosis`, its
    ``calibration`` and ``reference`` (the pairs used, the files) filled in.  ``noise``:
    the reference's from elsewhere (replicates of the reference state).  ``options`` go
    to :func:`gap.diagnose` (holdout, pairs, executor, effects, cache)."""
    why = same_structure(reference, measured, nominal.length)
    if why is not None:
        raise DiagnosisError(why)
    cal = calibrate(nominal, reference, noise_freq=noise_freq, noise_shape=noise_shape,
                    noise_prior=noise_prior, noise=noise, alpha=alpha, n_elements=n_elements,
                    cache=options.get("cache"))
    return diagnose_calibrated(cal, measured, reference, noise_freq=noise_freq,
                               noise_shape=noise_shape, noise_prior=noise_prior, noise=noise,
                               alpha=alpha, n_elements=n_elements, library=library, **options)


def diagnose_calibrated(cal, measured, reference, *, noise_freq=None, noise_shape=None,
                        noise_prior=None, noise=None, alpha=ALPHA, n_elements=30,
                        library=EFFECTS, **options):
    """:func:`diagnose_change` from a :class:`Calibration` already made on ``reference``
    (a tracker's, for every epoch after the reference; a bench's, shared with its
    baseline)."""
    why = same_structure(reference, measured, cal.nominal.length)
    if why is not None:
        raise DiagnosisError(why)
    md, rows = shifted(cal.response, reference, measured)
    shift, prior = shift_noise(reference, measured, rows, md, noise_freq=noise_freq,
                               noise_shape=noise_shape, noise_prior=noise_prior, noise=noise)
    d = diagnose(cal.beam, md, alpha=alpha, n_elements=n_elements, noise_prior=prior,
                 noise=shift, library=change_library(cal, library), **options)
    d.calibration = cal.to_dict()
    d.reference = {"source": str(reference.source), "sha256": cal.sha256,
                   "measured": str(measured.source),
                   "pairs": [{"mode": i + 1, "reference_mode": k + 1} for i, k, _ in rows],
                   "unpaired": [i + 1 for i in range(measured.n_modes)
                                if i not in {r[0] for r in rows}]}
    d.nominal = f"{d.nominal}, calibrated on the reference ({cal.chosen})"
    return d
