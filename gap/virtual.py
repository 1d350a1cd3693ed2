"""The virtual modal test suite of ``tvsid gap-bench --suite virtual``: the whole chain,
records -> modes -> diagnosis, on truths no beam model is -- 3-D solids.

Each case is a beam of steel or aluminium, 0.6-1.0 m long, 30-50 mm wide, L/h 80-110,
built as a **3-D solid** (:func:`models.solid.solid_modes`, 27-node hexahedra) with
features modelled as they are made:

- a control (the plain solid) -> none;
- a clamp through a soft pad (the first 1-2 cells of about 17 mm with E x 0.02-0.1) ->
  support_flexibility (or a local stiffness loss within 0.1 L of the root: the same
  compliance);
- a clamp that holds the lower 40-70% of the root face only -> support_flexibility (or a
  local stiffness loss at the root);
- a slot cut by removing the top elements over 2 cells of about 17 mm, a quarter or half of
  the height deep, at 0.2-0.7 L -> local_stiffness_loss;
- a glued block of 5-20% of the beam's mass over 4% of L at 0.3-0.9 L -> added_mass;
- a linear taper of the height to 60-80% at the tip (outside the library) -> unexplained;
- a free-free beam with a block of 5-15% of its mass at one end -> added_mass there;
- the paper's beam (its aluminium strip and sensors, miniature accelerometers), plain
  and with a 50-150 g block over its last 2% -> none and added_mass; these two are also
  identified (records -> modes -> ``identify`` on the paper's space: ``cantilever`` and
  ``cantilever_tip_mass``), on a band of 0-200 Hz (ambient at 512 Hz).

Every case carries its accelerometers as glued blocks of unequal mass (1.5-4 g, 10 mm
long) on the top surface; the nominal a user would write holds them as point masses at the
sensors (their data-sheet masses) and the handbook's E and density, while the truth's E
and density are drawn off those by up to 1.5% and 0.5% (so ``stiffness_scale`` is right
beside ``none`` for a control, and beside each effect).  Nine sensors on the top surface,
two of them 3-8 mm off the centreline (the set-aside sees torsion there); a hammer off the
centreline at 0.98 L (it excites torsion; no mode has a node there).

Two inputs per case, both written through pyuff as UFF 58 and read back as a user would:

- **FRF**: accelerance by modal superposition of every mode of the solid to 1.6 times the
  band, modal damping 0.3-1%, 0.125 Hz lines on 0-1000 Hz (a real test's 8000 lines),
  complex noise of 1% of each line's magnitude -> :func:`models.measured.ema.extract`;
- **ambient**: the solid's modes driven by white noise (:func:`ambient_records`), 120 s
  at 2560 Hz with 5% sensor noise -> :func:`models.measured.ambient.modes_from_records`.

Scored per input: the truth's bending modes in the band found (a kept mode within 3% and
MAC > 0.8), the found frequencies' errors in units of their reported ``frequency_std``,
the non-bending modes of the truth passed on as bending, and the diagnosis
(:func:`gap.independent.score`).  The solids' modes are cached on disk (keyed by every
input of the solve), so a rerun is fast.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from models.beam import Beam
from models.modal import mac
from models.solid import SolidModes, solid_modes
from models.space import PAPER_BEAM, SENSOR_FRACTIONS

from .diagnose import diagnose
from .independent import CONTINUUM_LOSS, CONTINUUM_MASS, SOFT_ROOT, BenchCase, score

__all__ = ["VirtualCase", "cases", "format_virtual", "run_virtual", "truth_modes",
           "validate"]

FAMILIES = ("control", "pad", "partial clamp", "slot", "block", "taper", "free-free",
            "paper", "paper tip mass")
MATERIALS = {"aluminium": (69e9, 2700.0, 0.33), "steel": (205e9, 7850.0, 0.29)}
BAND = (0.0, 1000.0)  # Hz
LINES = 0.125  # Hz between FRF lines
FS, DURATION = 2560.0, 120.0  # ambient sampling (Hz) and length (s)
PAPER_BAND, PAPER_FS = (0.0, 200.0), 512.0  # the paper's beam: its first five modes
NX_PER_M = 60  # cells of the features' grid per metre: a pad or a slot spans whole cells
# the solid's mesh: elements along per cell, and across the width and the height.  The
# truth's own discretisation error must stay near the extraction's noise (FRF frequencies
# to 0.015%, shapes to 0.06%) or the diagnosis is asked to explain the truth's mesh: one
# element per cell and 2 x 2 across (the mesh before) was 0.08-0.19% off in frequency and
# 1.3% in the seventh mode's shape against 4 per cell and 2 x 2; 4 per cell and 3 x 3 is
# 0.011-0.016% and 0.14% off a mesh of 8 per cell and 4 x 4 (an aluminium cantilever of
# seed 1, L/h 108, its seven bending modes to 1 kHz, shapes as the largest difference
# relative to the mode's largest entry)
MESH_ALONG, MESH_ACROSS = 4, 3
CACHE_VERSION = 2  # bump when solid_modes changes what it returns (2: exact block masses)


# a compliant root: a soft clamp is a stiffness lost at the root (located there)
ROOT = (*SOFT_ROOT, "support_flexibility+stiffness_scale", "local_stiffness_loss",
        "local_stiffness_loss+stiffness_scale", "support_flexibility+local_stiffness_loss")


@dataclass(frozen=True)
class VirtualCase(BenchCase):
    """A case of the suite: its ``nominal`` holds the accelerometers as point masses."""

    truth: Beam  # the solid's material and section (no attachments)
    features: dict  # solid_modes keywords: slot, pad, blocks, taper, clamp_fraction
    sensors: np.ndarray  # (n, 2): x, y on the top surface (m)
    hammer: tuple  # (x, y) of the force
    seed: int
    band: tuple = BAND  # Hz: the FRFs' axis and the ambient extraction's band
    identify: str | None = None  # the paper's structures: the model identify must name


def cases(n=18, seed=0):
    """``n`` seeded cases, the families in turn (see the module text)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        family = FAMILIES[i % len(FAMILIES)]
        name = list(MATERIALS)[int(rng.integers(len(MATERIALS)))]
        E, rho, nu = MATERIALS[name]
        L = float(rng.uniform(0.6, 1.0))
        b = float(rng.uniform(0.03, 0.05))
        h = L / float(rng.uniform(80, 110))
        ends = ("free", "free") if family == "free-free" else ("clamped", "free")
        nominal = Beam(L, b, h, E, rho, nu, *ends)
        paper = family.startswith("paper")
        if paper:  # the paper's aluminium strip, its sensors (not the clamp's)
            name, nominal = "the paper's beam", Beam(**PAPER_BEAM)
            L, b, h = nominal.length, nominal.width, nominal.height
        truth = replace(nominal, youngs_modulus=E * (1 + float(rng.uniform(-0.015, 0.015))),
                        density=rho * (1 + float(rng.uniform(-0.005, 0.005))))
        u = np.linspace(0.1, 0.99, 9)  # the tip sensor's block on the beam
        u[:-1] += rng.uniform(-0.02, 0.02, 8)
        if family == "free-free":
            u = np.linspace(0.0, 1.0, 9)
            u[1:-1] += rng.uniform(-0.02, 0.02, 7)
            u[0], u[-1] = 0.01, 0.99  # on the surface, inside the end block's footprint
        if paper:
            u = np.asarray(SENSOR_FRACTIONS[1:])
            u[-1] = 0.99
        x = u * L
        y = np.zeros(x.size)
        off = rng.choice(np.arange(1, x.size - 1), 2, replace=False)
        y[off] = rng.choice([-1, 1], 2) * rng.uniform(0.003, min(0.008, 0.35 * b), 2)
        # miniature accelerometers (0.2-0.5 g) on the paper's 0.29 kg strip
        masses = rng.uniform(0.0002, 0.0005, x.size) if paper else \
            rng.uniform(0.0015, 0.004, x.size)
        blocks = [(float(xi), 0.01, float(mi)) for xi, mi in zip(x, masses, strict=True)]
        for xi, mi in zip(x, masses, strict=True):
            nominal = nominal.with_mass(float(xi), float(mi))
        nx = int(round(NX_PER_M * L / 2)) * 2  # cells along the beam
        # the truth's material is off the handbook's: a stiffness scale is right too
        features = {"nx": MESH_ALONG * nx, "ny": MESH_ACROSS, "nz": MESH_ACROSS}
        location, also = None, ("stiffness_scale",)
        expected = "none"
        label = f"{name} {ends[0]}-{ends[1]} control"
        if family == "pad":
            length = float(rng.choice([1, 2])) * L / nx * 1.01
            factor = float(rng.uniform(0.02, 0.1))
            features["pad"] = (length, factor)
            label, expected = f"{name} clamp through a pad (E x {factor:.2f})", \
                "support_flexibility"
            also, location = ROOT, 0.0
        elif family == "partial clamp":
            frac = float(rng.uniform(0.4, 0.7))
            features["clamp_fraction"] = frac
            label, expected = f"{name} clamp holding {100 * frac:.0f}% of the root face", \
                "support_flexibility"
            also, location = ROOT, 0.0
        elif family == "slot":
            at = float(rng.uniform(0.2, 0.7)) * L
            depth = float(rng.choice([0.25, 0.5])) * h
            width = 2 * L / nx * 1.01
            near = x[np.argmin(abs(x - at))]
            if abs(near - at) < width / 2 + 0.01:  # no accelerometer on the cut
                at = float(near + np.copysign(width / 2 + 0.012, at - near))
            features |= {"slot": (at, width, depth * 1.01), "nz": 4}
            location = at
            label, expected = f"{name} slot {depth / h:.2f} h deep at {at / L:.2f} L", \
                "local_stiffness_loss"
            also = CONTINUUM_LOSS
        elif family == "block":
            at = float(rng.uniform(0.3, 0.9)) * L
            m = float(rng.uniform(0.05, 0.2)) * nominal.mass
            blocks.append((at, 0.04 * L, m))
            location = at
            label, expected = f"{name} glued block {m / nominal.mass:.2f} m at {at / L:.2f} L", \
                "added_mass"
            also = CONTINUUM_MASS
        elif family == "taper":
            ratio = float(rng.uniform(0.6, 0.8))
            features["taper"] = ratio
            label, expected = f"{name} tapered to {ratio:.2f} h", "unexplained"
            also = ()
        elif family == "free-free":
            m = float(rng.uniform(0.05, 0.15)) * nominal.mass
            blocks.append((L - 0.02 * L, 0.04 * L, m))
            location = L
            label, expected = f"{name} free-free, a block {m / nominal.mass:.2f} m at one end", \
                "added_mass"
            also = ("rotary_mass", "added_mass+stiffness_scale", "rotary_mass+stiffness_scale")
        elif family == "paper":
            label, expected = "the paper's beam, control", "none"
        elif family == "paper tip mass":
            m = float(rng.uniform(0.05, 0.15))  # kg, a block over the last 2% of L
            blocks.append((L - 0.01 * L, 0.02 * L, m))
            location = L
            label, expected = f"the paper's beam with a {1e3 * m:.0f} g tip block", \
                "added_mass"
            also = CONTINUUM_MASS
        features["blocks"] = tuple(blocks)
        if expected != "unexplained":  # a solid's section shears: beside it, right too
            also = _with_shear(expected, also)
        # the hammer near the free end, which no mode has a node at (0.93 L is the
        # cantilever's fifth mode's last node: hit there, its shape is noise)
        hammer = (float(0.98 * L), float(0.4 * b / 2))
        out.append(VirtualCase(i, family, label, expected, location, also, nominal, truth,
                               features, np.column_stack([x, y]), hammer,
                               int(rng.integers(2**31)), PAPER_BAND if paper else BAND,
                               {"paper": "cantilever",
                                "paper tip mass": "cantilever_tip_mass"}.get(family)))
    return out


def _with_shear(expected, also):
    """``also`` and, for the expected answer and each of ``also``, the same with
    ``shear_deformation`` beside it (``shear_deformation`` alone for ``none``): the truth
    is a continuum whose section shears and turns, which the Euler-Bernoulli nominal
    lacks and a converged solid shows at an extraction's precision (an aluminium control,
    L/h 108, at seed 1 was ``shear_deformation`` at P 1.00 from FRFs and from ambient
    records), as the independent suite accepts for its 2-D continua."""
    out = list(also)
    for a in (expected, *also):
        parts = set(a.split("+")) - {"none"}
        if "shear_deformation" not in parts:
            out.append("+".join(sorted(parts | {"shear_deformation"})))
    return tuple(dict.fromkeys(out))


def _cache_dir():
    root = os.environ.get("TVSID_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "tvsid")
    return Path(root) / "virtual"


def truth_modes(case, *, cache=True):
    """The solid's modes to 1.6 times the band at the sensors and the hammer (cached on
    disk under ``$TVSID_CACHE`` or ``~/.cache/tvsid``, keyed by every input)."""
    t = case.truth
    points = np.vstack([case.sensors, [case.hammer]])
    key = json.dumps({"v": CACHE_VERSION, "beam": [t.length, t.width, t.height,
                                                   t.youngs_modulus, t.density,
                                                   t.poisson_ratio, t.left, t.right],
                      "features": repr(sorted(case.features.items())),
                      "points": points.round(12).tolist(), "band": case.band[1]})
    path = _cache_dir() / (hashlib.sha256(key.encode()).hexdigest()[:24] + ".npz")
    if cache and path.is_file():
        z = np.load(path)
        return SolidModes(z["f"], tuple(z["kinds"].tolist()), z["uz"], points)
    n = 24
    while True:
        modes = solid_modes(t, n, points, **case.features)
        if modes.frequencies_hz[-1] > 1.6 * case.band[1] or n >= 96:
            break
        n *= 2
    keep = modes.frequencies_hz <= 1.6 * case.band[1]
    modes = SolidModes(modes.frequencies_hz[keep],
                       tuple(k for k, c in zip(modes.kinds, keep, strict=True) if c),
                       modes.uz[:, keep], points)
    if cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, suffix=".npz", delete=False) as f:
            np.savez(f, f=modes.frequencies_hz, kinds=np.array(modes.kinds), uz=modes.uz)
        os.replace(f.name, path)
    return modes


def records(case, modes, folder, kind, duration=DURATION):
    """The case's measurement as a user gets it: UFF 58 written through pyuff in
    ``folder`` (``kind`` 'frf' or 'ambient'), returned as read back (FRFs or Records)."""
    from models.measured.ambient import ambient_records, read_records, write_records
    from models.measured.frf import frf_of_modes, read_frf, write_frf
    from models.modal import ModalData

    rng = np.random.default_rng(case.seed)
    x = case.sensors[:, 0]
    if kind == "frf":
        zeta = rng.uniform(0.003, 0.01, modes.frequencies_hz.size)
        lines = np.arange(case.band[0], case.band[1] + LINES / 2, LINES)
        frfs = frf_of_modes(modes.frequencies_hz, modes.uz[:-1], modes.uz[-1], zeta, lines, x,
                            noise=0.01, rng=rng, source=f"virtual test {case.index}",
                            offsets=case.sensors[:, 1])
        path = Path(folder) / f"case{case.index}-frf.uff"
        write_frf(frfs, path)
        return read_frf(path)
    fs = PAPER_FS if case.band == PAPER_BAND else FS
    seen = [j for j in range(modes.frequencies_hz.size)
            if modes.frequencies_hz[j] < 0.95 * fs / 2
            and np.max(abs(modes.uz[:-1, j])) > 1e-3 * np.max(abs(modes.uz[:-1]))]
    md = ModalData(modes.frequencies_hz[seen], modes.uz[:-1, seen], x,
                   source=f"virtual ambient test {case.index}", offsets=case.sensors[:, 1])
    rec = ambient_records(md, fs, duration, damping=rng.uniform(0.003, 0.01, len(seen)),
                          noise=0.05, seed=int(rng.integers(2**31)))
    path = Path(folder) / f"case{case.index}-ambient.uff"
    write_records(rec, path)
    return read_records([path])


def modes_of(case, data, kind):
    """The modes a user extracts from the records (the default band for FRFs; 0-1000 Hz
    for the ambient records)."""
    if kind == "frf":
        from models.measured.ema import extract

        return extract(data).modal
    from models.measured.ambient import modes_from_records

    return modes_from_records(data, band=case.band)


def chain_scores(case, modes, measured, d):
    """The extraction's scores against the truth's modes in the band: bending modes found
    (a kept mode within 3% and MAC > 0.8), their errors in reported standard deviations,
    and the kept modes that are another kind's (within 1% of a non-bending mode and
    nearer it than any bending one, or closer to its shape); ``d`` the diagnosis whose
    set-aside modes are not kept (None: all are)."""
    f_true = modes.frequencies_hz
    bending = [j for j in modes.of_kind("bending") if f_true[j] <= case.band[1] * 0.98]
    kept = measured if d is None else _kept(measured, d)
    found, sigmas = 0, []
    for j in bending:
        near = np.flatnonzero(abs(kept.frequencies_hz / f_true[j] - 1) < 0.03)
        if not near.size:
            continue
        k = int(near[np.argmin(abs(kept.frequencies_hz[near] - f_true[j]))])
        if kept.shapes is None or mac(kept.shapes[:, [k]], modes.uz[:-1, [j]])[0, 0] > 0.8:
            found += 1
            sigmas.append(abs(kept.frequencies_hz[k] - f_true[j]) / kept.frequency_std[k])
    wrong = 0
    for k, f in enumerate(kept.frequencies_hz):
        near_b = any(abs(f / f_true[j] - 1) < 0.03 for j in bending)
        near_o = [j for j in range(f_true.size) if modes.kinds[j] != "bending"
                  and abs(f / f_true[j] - 1) < 0.01]
        if near_o and not near_b:
            wrong += 1
        elif near_o and kept.shapes is not None:
            jb = min(bending, key=lambda j: abs(f - f_true[j]))
            jo = near_o[0]
            if mac(kept.shapes[:, [k]], modes.uz[:-1, [jo]])[0, 0] > \
                    mac(kept.shapes[:, [k]], modes.uz[:-1, [jb]])[0, 0]:
                wrong += 1
    return {"bending_in_band": len(bending), "bending_found": found,
            "error_sigmas": [float(s) for s in sigmas], "passed_wrongly": wrong}


def _kept(measured, d):
    """The measured modes the diagnosis kept (those not set aside)."""
    aside = {a["mode"] - 1 for a in d.set_aside}
    return measured.select(i for i in range(measured.n_modes) if i not in aside)


def run_case(case, kind, folder, executor=None, identify=None, duration=DURATION):
    modes = truth_modes(case)
    data = records(case, modes, folder, kind, duration)
    measured = modes_of(case, data, kind)
    d = diagnose(case.nominal, measured, executor=executor)  # the offsets: the file's
    row = {"case": case.index, "family": case.family, "label": case.label, "input": kind,
           "expected": case.expected, "stated": True, "n_measured": measured.n_modes,
           "set_aside": d.set_aside, **chain_scores(case, modes, measured, d)}
    if case.identify is not None and identify is not None:
        # the paper's structures: records -> modes -> identify (the application's
        # pipeline, handed in: gap sits below it)
        ident = identify(_kept(measured, d), "beam", executor=executor)
        tip = sum(m for x, _, m in case.features["blocks"] if x > 0.98 * case.nominal.length)
        row["identified"] = {"model": ident.model, "expected": case.identify,
                             "right": _identified(case, ident),
                             "added_mass": ident.added_mass, "at_tip_kg": float(tip),
                             "probability": ident.probabilities.get(ident.model),
                             "exact": ident.exact}
    return row | score(d, case, False)


def validate(case):
    """The solid checked before it is trusted, on ``case``'s beam without its features:
    its bending frequencies against Euler-Bernoulli (transfer matrices) and Timoshenko
    (200 elements), and against the same solid on a mesh twice as fine along the beam and
    on one of 4 x 4 elements across the section (relative differences, per mode in the
    band)."""
    from models.cache import ModelCache
    from models.transfer import transfer_modal_data

    t = case.truth
    mesh = {k: case.features[k] for k in ("nx", "ny", "nz")}
    nx = mesh["nx"]
    x = case.sensors[:, 0]
    points = np.column_stack([x, np.zeros_like(x)])
    coarse, fine, section = (solid_modes(t, 24, points, **k) for k in (
        mesh, mesh | {"nx": 2 * nx}, mesh | {"ny": 4, "nz": 4}))
    fc, ff, fs = (m.frequencies_hz[m.of_kind("bending")] for m in (coarse, fine, section))
    n = int(np.sum(fc <= case.band[1]))
    eb = transfer_modal_data(t, n, x).frequencies_hz
    timo = ModelCache().modal_data(t, 200, n, x, theory="timoshenko").frequencies_hz
    return {"beam": case.label.split(" control")[0], "modes": n, "nx": nx,
            "vs_euler": (fc[:n] / eb - 1).tolist(), "vs_timoshenko": (fc[:n] / timo - 1).tolist(),
            "mesh": (fc[:n] / ff[:n] - 1).tolist(), "section": (fc[:n] / fs[:n] - 1).tolist()}


def _identified(case, ident):
    """Whether ``identify`` named the paper's structure's form right: its model -- the
    control's tip accelerometer (0.2-0.5 g) is a tip mass too, so ``cantilever_tip_mass``
    with a mass under 1% of the beam's is right for it.  The mass found is reported
    beside what sits at the tip (the block and the accelerometer)."""
    got = ident.added_mass
    if ident.model == case.identify:
        return True
    return (case.identify == "cantilever" and ident.model == "cantilever_tip_mass"
            and got is not None and got["mass"] < 0.01 * case.nominal.mass)


def run_virtual(n=18, seed=0, *, inputs=("frf", "ambient"), executor=None, progress=None,
                identify=None):
    """The suite's ``n`` cases on each input; ``identify`` (``tvsid.pipeline.identify``)
    identifies the paper's structures' modes too."""
    from .independent import summarize

    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for case in cases(n, seed):
            for kind in inputs:
                rows.append(run_case(case, kind, folder, executor, identify))
                if progress is not None:
                    progress(rows[-1])
    out = {"suite": "virtual", "inputs": list(inputs),
           "validation": validate(cases(1, seed)[0])}
    for kind in inputs:
        rs = [r for r in rows if r["input"] == kind]
        s = summarize(rs, n, seed)
        sig = [v for r in rs for v in r["error_sigmas"]]
        s |= {"bending_in_band": sum(r["bending_in_band"] for r in rs),
              "bending_found": sum(r["bending_found"] for r in rs),
              "within_3_sigma": float(np.mean([v <= 3 for v in sig])) if sig else None,
              "median_sigma": float(np.median(sig)) if sig else None,
              "passed_wrongly": sum(r["passed_wrongly"] for r in rs)}
        ids = [r["identified"] for r in rs if "identified" in r]
        s["identified"] = {"cases": len(ids), "right": sum(i["right"] for i in ids),
                           "models": [f"{i['model']} (expected {i['expected']}"
                                      + ("" if not i["added_mass"] else
                                         f"; tip mass {1e3 * i['added_mass']['mass']:.3g} g "
                                         f"of {1e3 * i['at_tip_kg']:.3g} g at the tip")
                                      + ")" for i in ids]}
        out[kind] = s
    out["rows"] = rows
    return out


def format_virtual(result):
    from .independent import format_independent

    v = result["validation"]

    def span(values):
        return f"{100 * min(values):+.2f}..{100 * max(values):+.2f}%"

    out = [f"the solid validated ({v['beam']}, plain, {v['modes']} bending modes in the band): "
           f"against Euler-Bernoulli {span(v['vs_euler'])}, Timoshenko "
           f"{span(v['vs_timoshenko'])}; against a mesh twice as fine ({2 * v['nx']} "
           f"elements along) {span(v['mesh'])}, across the section (4 x 4) "
           f"{span(v['section'])}", ""]
    for kind in result["inputs"]:
        s = result[kind]
        head = format_independent(s).replace(
            "gap-bench on independent physics", f"gap-bench, virtual modal tests ({kind} "
            f"input)").replace("noise stated", "noise from the extraction").replace(
            "(stated noise)", f"({kind})")
        out += [head, "",
                f"bending modes in the band found: {s['bending_found']} of "
                f"{s['bending_in_band']}; frequencies within 3 reported standard "
                f"deviations: " + ("-" if s["within_3_sigma"] is None else
                                   f"{100 * s['within_3_sigma']:.0f}% (median "
                                   f"{s['median_sigma']:.2f})")
                + f"; other modes passed on as bending: {s['passed_wrongly']}"]
        ident = s["identified"]
        if ident["cases"]:
            out.append(f"the paper's structures identified: {ident['right']} of "
                       f"{ident['cases']} right ({'; '.join(ident['models'])})")
        out.append("")
    return "\n".join(out)
