"""The reference suite of ``tvsid gap-bench``: a change diagnosed from a measured
reference state, against the nominal alone and against the model updating a user would
run instead.

Each case is a beam whose as-built state is off its handbook nominal as real ones are
(E -8..+4%, density -2..+3%, height +-2%; a clamped end on a pad, both springs; a pinned
end on a stiff translational spring), in **both** states.  The reference state has no
effect; the measured state adds one:

- a crack (EI x 0.1-0.4 over 1% of L; transfer matrices) -> local_stiffness_loss;
- a notch (a 2-D plane-stress continuum, scikit-fem; its clamp is the continuum's own,
  which beam theory misses in both states) -> local_stiffness_loss;
- an added mass with some rotary inertia -> added_mass;
- a loosened support (the clamp's springs x 0.1-0.4) -> support_flexibility;
- an axial load of -0.6..+1.5 pinned-pinned loads -> axial_load;
- nothing (controls) -> none.

Both states are measured with independent normal noise (0.2-0.6% on frequencies, 2-4%
on shapes), stated in one case of two.  A case is right as in the independent suite
(:func:`gap.independent.score`).  Beside each diagnosis from the reference:

- the same measurement against the nominal alone (``tvsid gap`` without --reference);
- **sensitivity-based model updating** (Friswell & Mottershead 1995, ch. 6): the
  reference-calibrated beam's EI scaled by one factor per element (``UPDATING_ELEMENTS``
  along the beam), fitted to the same shifted training modes by Gauss-Newton steps
  regularised towards no change (Tikhonov), the regularisation chosen at each step by
  generalized cross-validation (Golub, Heath & Wahba 1979).  Its localization is the
  element of the largest stiffness loss.

Both are measured on the held-out modes: the RMS relative frequency error of the
changed model's prediction (fitted on the training modes only), and the localization
error of the located changes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from models.beam import Beam, elements_for
from models.cache import ModelCache
from models.continuum import plane_stress_modal_data
from models.modal import corrupt
from models.transfer import transfer_modal_data
from search.stats import residuals

from .diagnose import diagnose
from .independent import CONTINUUM_LOSS, MATERIALS, SOFT_ROOT, BenchCase, score
from .reference import calibrate, diagnose_calibrated, shifted

__all__ = ["RefCase", "cases", "format_reference", "run_reference", "update"]

FAMILIES = ("crack", "notch", "mass", "loosened", "axial", "control")
UPDATING_ELEMENTS = 20


@dataclass(frozen=True)
class RefCase(BenchCase):
    reference: Beam  # the as-built beam (transfer matrices), or the continuum's base
    changed: Beam | None  # the measured state (transfer matrices); None: the continuum's
    notch: tuple | None  # the continuum's notch of the measured state
    noise_freq: float
    noise_shape: float
    stated: bool
    n_modes: int
    n_sensors: int
    seed: int


def _as_built(rng, nominal):
    """The nominal's material and section off as handbook values are."""
    return replace(nominal, youngs_modulus=nominal.youngs_modulus * rng.uniform(0.92, 1.04),
                   density=nominal.density * rng.uniform(0.98, 1.03),
                   height=nominal.height * rng.uniform(0.98, 1.02))


def _supports(rng, beam):
    """Each supported end of ``beam`` given the compliance of a real support: a clamp on
    a pad (both springs), a pin on a stiff translational spring."""
    L, EI = beam.length, beam.EI
    out = beam
    for side, x in (("left", 0.0), ("right", L)):
        kind = getattr(beam, side)
        if kind == "clamped":
            kt = 3 * EI / L**3 * 10 ** rng.uniform(2.5, 3.5)
            kr = EI / L * 10 ** rng.uniform(1.3, 2.0)
        elif kind == "pinned":
            kt, kr = 3 * EI / L**3 * 10 ** rng.uniform(3.0, 4.0), 0.0
        else:
            continue
        out = out.with_ends("free" if side == "left" else out.left,
                            "free" if side == "right" else out.right)
        out = out.with_spring(x, translational=kt, rotational=kr)
    return out


def cases(n=42, seed=0):
    """``n`` seeded cases, the families in turn (see the module text)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        family = FAMILIES[i % len(FAMILIES)]
        ends = {"crack": [("clamped", "free"), ("pinned", "pinned")][(i // 6) % 2],
                "axial": [("pinned", "pinned"), ("clamped", "clamped")][(i // 6) % 2]}.get(
                    family, ("clamped", "free"))
        mat = list(MATERIALS)[int(rng.integers(len(MATERIALS)))]
        E, rho = MATERIALS[mat]
        L = float(rng.uniform(0.5, 1.2))
        h = L / float(rng.uniform(45, 55) if family == "notch" else rng.uniform(60, 100))
        nominal = Beam(L, 0.03, h, E, rho, 0.3, *ends)
        built = _as_built(rng, nominal)
        ref = built if family == "notch" else _supports(rng, built)
        changed, notch, location, also = ref, None, None, ()
        if family == "crack":
            x, factor = float(rng.uniform(0.2, 0.8)) * L, float(rng.uniform(0.1, 0.4))
            changed, location = ref.with_segment(x - 0.005 * L, x + 0.005 * L, factor), x
            label, expected = f"{mat} crack EI x{factor:.2f} at {x / L:.2f} L", \
                "local_stiffness_loss"
        elif family == "notch":
            x = float(rng.uniform(0.25, 0.75)) * L
            changed, notch, location = None, (x, 2 * L / 120 * 1.01, h / 3), x
            label, expected = f"{mat} notch h/3 deep at {x / L:.2f} L (2-D)", \
                "local_stiffness_loss"
            also = CONTINUUM_LOSS
        elif family == "mass":
            x = float(rng.uniform(0.2, 0.95)) * L
            m = float(rng.uniform(0.05, 0.3)) * nominal.mass
            r = float(rng.uniform(0.01, 0.03))
            changed, location = ref.with_mass(x, m, rotary_inertia=m * r * r), x
            label, expected = f"{mat} mass {m / nominal.mass:.2f} m at {x / L:.2f} L", \
                "added_mass"
            also = ("rotary_mass",)
        elif family == "loosened":
            factor = float(rng.uniform(0.1, 0.4))
            changed = replace(ref, attachments=tuple(
                replace(a, translational=a.translational * factor,
                        rotational=a.rotational * factor) for a in ref.attachments))
            label, expected = f"{mat} clamp loosened, springs x{factor:.2f}", \
                "support_flexibility"
            also = SOFT_ROOT
        elif family == "axial":
            pcr = math.pi**2 * built.EI / L**2
            p = float(rng.choice([-1, 1]) * rng.uniform(0.2, 0.6)) * pcr
            if p > 0:
                p *= 2.5  # tension: up to 1.5 Pcr
            changed = ref.with_axial_load(p)
            label, expected = f"{mat} {nominal.left}-{nominal.right} under {p / pcr:+.2f} " \
                f"Pcr", "axial_load"
        else:
            label, expected = f"{mat} {nominal.left}-{nominal.right} control", "none"
        out.append(RefCase(i, family, label, expected, location, also, nominal, ref, changed,
                           notch, float(rng.uniform(0.002, 0.006)),
                           float(rng.uniform(0.02, 0.04)), bool(i % 2 == 0),
                           int(rng.integers(5, 7)), int(rng.integers(9, 12)),
                           int(rng.integers(2**31))))
    return out


def measure(case):
    """``(reference, measured, exact reference, exact measured)`` ModalData."""
    rng = np.random.default_rng(case.seed)
    u = np.linspace(0.0, 1.0, case.n_sensors)
    u[1:-1] += rng.uniform(-0.02, 0.02, case.n_sensors - 2)
    x = u * case.nominal.length
    if case.family == "notch":
        a = plane_stress_modal_data(case.reference, case.n_modes, x)
        b = plane_stress_modal_data(case.reference, case.n_modes, x, notch=case.notch)
    else:
        a = transfer_modal_data(case.reference, case.n_modes, x)
        b = transfer_modal_data(case.changed, case.n_modes, x)
    out = []
    for md, s, name in ((a, case.seed, "reference"), (b, case.seed + 1, "measured")):
        noisy = corrupt(md, 100 * case.noise_freq, shape_percent=100 * case.noise_shape,
                        seed=s, distribution="normal")
        out.append(replace(noisy, source=f"case {case.index} {name}"))
    return (*out, a, b)


def _hidden(case, a, b):
    """Whether the noise of the two measurements hides the change: its exact shifts'
    chi-square in the shift's noise below the margin of the test (as
    :func:`gap.independent.hidden`)."""
    from scipy import stats as st

    df = b.frequencies_hz / a.frequencies_hz - 1
    sa = a.shapes / np.max(abs(a.shapes), axis=0)
    sb = b.shapes * np.sum(a.shapes * b.shapes, axis=0) / np.sum(b.shapes**2, axis=0)
    sb = sb / np.max(abs(a.shapes), axis=0)
    chi2 = float(np.sum(df**2) / (2 * case.noise_freq**2)
                 + np.sum((sb - sa) ** 2) / (2 * case.noise_shape**2))
    dof = df.size + sa.size - case.n_modes
    return chi2 < st.chi2.isf(0.01, dof) - dof


def update(beam, measured, train, held, levels, *, n_elements=UPDATING_ELEMENTS,
           iterations=6):
    """Sensitivity-based model updating (the module text): ``beam``'s EI scaled per
    element, fitted to ``measured`` on the ``train`` modes (noise ``levels``: relative
    frequency and shape standard deviations).  Returns ``(factors, element centres (m),
    held-out RMS relative frequency error, model calls)``."""
    L = beam.length
    edges = np.linspace(0.0, L, n_elements + 1)
    cache = ModelCache()
    n_fe = elements_for(beam, measured.n_modes + 2, at_least=2 * n_elements)
    sf, ss = levels

    def model(theta):
        b = beam
        for k in range(n_elements):
            b = b.with_segment(edges[k], edges[k + 1], float(theta[k]))
        return cache.modal_data(b, n_fe, measured.n_modes + 2, measured.positions)

    def r(theta, modes):
        e_f, e_s = residuals(measured, model(theta))
        out = [e_f[modes] / sf]
        if e_s is not None:
            out.append((e_s[:, modes] / ss).ravel())
        return np.concatenate(out)

    theta = np.ones(n_elements)
    calls = 0
    r0 = r(theta, train)
    for _ in range(iterations):
        h = 1e-4
        J = np.column_stack([(r(theta + h * np.eye(n_elements)[k], train) - r0) / h
                             for k in range(n_elements)])
        calls += n_elements
        step, lam = _tikhonov_gcv(J, -r0, theta - 1.0)

        def cost(t, res, lam=lam):
            return float(res @ res) + lam**2 * float((t - 1) @ (t - 1))

        here = cost(theta, r0)
        for _ in range(6):  # the step halved until the regularised misfit falls
            new = np.clip(theta + step, 0.05, 2.0)
            r_new = r(new, train)
            calls += 1
            if cost(new, r_new) < here:
                break
            step = step / 2
        else:
            break
        moved = float(np.max(abs(new - theta)))
        theta, r0 = new, r_new
        if moved < 1e-4:
            break
    e_f, _ = residuals(measured, model(theta))
    held_err = float(np.sqrt(np.mean(e_f[held] ** 2))) if len(held) else None
    return theta, 0.5 * (edges[:-1] + edges[1:]), held_err, calls


def _tikhonov_gcv(J, r, offset):
    """The Gauss-Newton step ``d`` minimising ``|J d - r|^2 + lam^2 |offset + d|^2``
    (regularised towards no change), ``lam`` chosen by generalized cross-validation;
    returns ``(d, lam)``."""
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    b = r + J @ offset  # in z = offset + d: |J z - b|^2 + lam^2 |z|^2
    beta = U.T @ b
    rest = float(b @ b - beta @ beta)
    m = J.shape[0]
    best = None
    for lam in np.logspace(-4, 2, 61) * (s[0] if s.size else 1.0):
        f = s**2 / (s**2 + lam**2)
        res = float(np.sum(((1 - f) * beta) ** 2)) + max(rest, 0.0)
        g = m * res / max(m - float(f.sum()), 1e-12) ** 2
        if best is None or g < best[0]:
            best = (g, lam)
    lam = best[1]
    z = Vt.T @ (s / (s**2 + lam**2) * beta)
    return z - offset, lam


def _held_error(d):
    """The RMS relative frequency error of a diagnosis's answer on its held-out modes."""
    held = [m - 1 for m in d.modes_used["heldout"]]
    if not held:
        return None
    if d.per_mode_after:
        errs = {t[0]: t[1] for t in d.per_mode_after}
    else:  # none: the calibrated model as it is
        errs = {p["mode"] - 1: p["freq_error"] for p in d.where["per_mode"]}
    return float(np.sqrt(np.mean([errs[i] ** 2 for i in held if i in errs])))


def run_case(case, executor=None, baseline=True, alone=True):
    """One case: the diagnosis from the reference, and (``alone``) from the nominal alone
    and (``baseline``) model updating; a row of the suite's table."""
    ref, now, a, b = measure(case)
    hidden = case.expected != "none" and _hidden(case, a, b)
    noise = ({"noise_freq": case.noise_freq, "noise_shape": case.noise_shape}
             if case.stated else {})
    t0 = time.perf_counter()
    cal = calibrate(case.nominal, ref, **noise)  # shared with the updating baseline
    d = diagnose_calibrated(cal, now, ref, executor=executor, **noise)
    t_diag = time.perf_counter() - t0
    with_ref = score(d, case, hidden)
    if alone:
        alone = score(diagnose(case.nominal, now, executor=executor, **noise), case, hidden)
    row = {"case": case.index, "family": case.family, "label": case.label,
           "expected": case.expected, "stated": case.stated, "hidden": hidden,
           **with_ref, "alone": alone, "calibration": d.calibration["chosen"],
           "held_error": _held_error(d), "time": t_diag}
    if baseline:
        t0 = time.perf_counter()
        md, _ = shifted(cal.response, ref, now)
        levels = (d.noise["freq"], d.noise["shape"] or 1.0)
        train = [m - 1 for m in d.modes_used["train"]]
        held = [m - 1 for m in d.modes_used["heldout"]]
        theta, centres, held_err, calls = update(cal.beam, md, train, held, levels)
        k = int(np.argmin(theta))
        loc = (abs(centres[k] - case.location) / case.nominal.length
               if case.location is not None and case.family in ("crack", "notch") else None)
        row["updating"] = {"held_error": held_err, "location_error": loc,
                           "smallest_factor": float(theta[k]), "at": float(centres[k]),
                           "time": time.perf_counter() - t0, "calls": calls}
    return row


def run_reference(n=42, seed=0, *, executor=None, progress=None, baseline=True):
    rows = []
    for case in cases(n, seed):
        rows.append(run_case(case, executor, baseline))
        if progress is not None:
            progress(rows[-1])
    return summarize(rows, n, seed)


def summarize(rows, n, seed):
    from .independent import summarize as base

    out = base(rows, n, seed)
    alone = [{**r["alone"], "expected": r["expected"], "stated": r["stated"]} for r in rows
             if r["alone"]]
    out["suite"] = "reference"
    out["without_reference"] = {k: v for k, v in base(alone, n, seed).items()
                                if k not in ("rows", "misses", "confusion")} if alone else None
    loc = [r["location_error"] for r in rows if r["location_error"] is not None]
    out["median_localization_error"] = float(np.median(loc)) if loc else None
    ups = [r for r in rows if "updating" in r]
    if ups:
        located = [r for r in ups if r["updating"]["location_error"] is not None
                   and r["location_error"] is not None]
        held = [r for r in ups if r["updating"]["held_error"] is not None
                and r["held_error"] is not None]
        out["updating"] = {
            "median_location_error": float(np.median(
                [r["updating"]["location_error"] for r in located])) if located else None,
            "diagnosis_median_location_error": float(np.median(
                [r["location_error"] for r in located])) if located else None,
            "diagnosis_locates_better": sum(r["location_error"] < r["updating"][
                "location_error"] for r in located), "located_cases": len(located),
            "median_held_error": float(np.median([r["updating"]["held_error"]
                                                  for r in held])) if held else None,
            "diagnosis_median_held_error": float(np.median([r["held_error"] for r in held]))
            if held else None,
            "diagnosis_predicts_better": sum(r["held_error"] < r["updating"]["held_error"]
                                             for r in held), "cases": len(held),
            "median_time": float(np.median([r["updating"]["time"] for r in ups])),
            "diagnosis_median_time": float(np.median([r["time"] for r in ups]))}
    return out


def format_reference(result):
    from .independent import format_independent

    w = result["without_reference"]
    head = format_independent(result).replace(
        "gap-bench on independent physics", "gap-bench, changes from a measured reference")
    out = [head, "",
           "median localization error: " + (
               "-" if result["median_localization_error"] is None
               else f"{100 * result['median_localization_error']:.1f}% of L")]
    if w:
        out.append(f"without the reference (the nominal alone): right {100 * w['right']:.1f}% "
                   f"(stated {100 * w['stated']:.1f}%, estimated {100 * w['unstated']:.1f}%); "
                   f"wrong with P >= 0.9: {100 * w['confident_wrong_fraction']:.1f}% of cases")
    u = result.get("updating")
    if u:
        def pct(v):
            return "-" if v is None else f"{100 * v:.2f}%"

        out += ["", "against sensitivity-based model updating (Tikhonov, GCV; "
                f"{UPDATING_ELEMENTS} element factors):",
                "  held-out frequency error, median: diagnosis "
                f"{pct(u['diagnosis_median_held_error'])}, updating "
                f"{pct(u['median_held_error'])}; the diagnosis better in "
                f"{u['diagnosis_predicts_better']} of {u['cases']}",
                f"  localization error (cracks, notches), median: diagnosis "
                f"{pct(u['diagnosis_median_location_error'])}, updating "
                f"{pct(u['median_location_error'])}; the diagnosis better in "
                f"{u['diagnosis_locates_better']} of {u['located_cases']}",
                f"  time per case, median: diagnosis {u['diagnosis_median_time']:.2f} s, "
                f"updating {u['median_time']:.2f} s"]
    return "\n".join(out)
