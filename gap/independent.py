"""The withheld-effect suite on independent physics: every truth differs in *form* from
every candidate the diagnosis fits, and its parameters are drawn at random (seeded).

Each case names how its truth differs (``differs``) and the answer a structural engineer
would accept (``expected``: the effect, the physically equivalent effect, ``none`` or
``unexplained``):

- a crack as a near-hinge: EI cut to 10-40% over 1% of L (transfer matrices; the
  candidate's window is 10% of L) -> local_stiffness_loss;
- a notch cut into a 2-D plane-stress continuum (scikit-fem: the top third of the section
  removed over two elements) -> local_stiffness_loss;
- a block bonded onto the continuum (its mass spread over the top layer of its footprint)
  -> added_mass;
- an added mass with rotary inertia (transfer matrices; the candidate has none) ->
  added_mass;
- a compliant pad under a clamped end: translational and rotational springs together (the
  candidate has one) -> support_flexibility;
- bolted pinned ends: rotational springs at both -> rotational_restraint;
- an axial load of -0.7..+2 pinned-pinned Euler loads -> axial_load;
- a density off the nominal's by 8-20% (no effect of the library changes the mass per
  length; a stiffness scale is its physical equivalent in a spectrum, f ~ sqrt(EI/m)) ->
  stiffness_scale;
- a root spring with a tip mass -> support_flexibility+added_mass;
- a linear taper of the height (not in the library) -> unexplained;
- controls with no effect -> none.

Materials: aluminium, brass, titanium, steel; 5-6 modes at 9-11 sensors (ends and
jittered interior points); normal noise of 0.3-1% on frequencies and 2-5% on shapes,
stated as it is in one case of two and unstated (estimated) in the other.

A case is right when the answer -- or, when the answer is an effect, a candidate the data
cannot tell from it -- is the expected effect or an accepted equivalent, a located effect
within 0.1 L; ``none`` is right too when the noise hides the effect (:func:`hidden`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from models.beam import Beam
from models.continuum import plane_stress_modal_data
from models.modal import corrupt
from models.transfer import transfer_modal_data

from .bench import tapered
from .diagnose import diagnose

__all__ = ["BenchCase", "Case", "cases", "format_independent", "run_independent", "score"]

MATERIALS = {"aluminium": (69e9, 2700.0), "brass": (100e9, 8500.0),
             "titanium": (114e9, 4430.0), "steel": (205e9, 7850.0)}
FAMILIES = ("crack", "notch", "block", "rotary mass", "pad", "bolted", "axial", "density",
            "pair", "taper", "control")
LOCATED = {"local_stiffness_loss", "added_mass", "rotary_mass"}
# answers accepted beside an effect: a continuum's (or a solid's) shears and its stiffness
# is not beam theory's; a root on springs is either spring
CONTINUUM_LOSS = ("local_stiffness_loss+shear_deformation",
                  "local_stiffness_loss+stiffness_scale")
CONTINUUM_MASS = ("added_mass+shear_deformation", "added_mass+stiffness_scale", "rotary_mass",
                  "rotary_mass+shear_deformation", "rotary_mass+stiffness_scale")
SOFT_ROOT = ("translational_flexibility", "support_flexibility+translational_flexibility")


@dataclass(frozen=True)
class BenchCase:
    """What every bench case holds: its number, family and label, the answer expected
    and where (m), the other answers a structural engineer would accept (a physical
    equivalent), and the nominal beam the diagnosis is given."""

    index: int
    family: str
    label: str
    expected: str
    location: float | None  # m
    also: tuple
    nominal: Beam


@dataclass(frozen=True)
class Case(BenchCase):
    differs: str  # how the truth differs in form from every candidate
    truth: Beam | None  # transfer-matrix truths; None for the continuum's
    continuum: dict | None  # notch= or block= of plane_stress_modal_data
    noise_freq: float
    noise_shape: float
    stated: bool
    n_modes: int
    n_sensors: int
    seed: int


def _beam(rng, left, right, slender=True):
    name = list(MATERIALS)[int(rng.integers(len(MATERIALS)))]
    E, rho = MATERIALS[name]
    L = float(rng.uniform(0.5, 1.2))
    h = L / float(rng.uniform(60, 100) if slender else rng.uniform(45, 55))
    return name, Beam(length=L, width=0.03, height=h, youngs_modulus=E, density=rho,
                      poisson_ratio=0.3, left=left, right=right)


def cases(n=44, seed=0):
    """``n`` seeded cases, the families in turn (see the module text)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        family = FAMILIES[i % len(FAMILIES)]
        truth, continuum, location, also = None, None, None, ()
        if family == "crack":
            ends = [("clamped", "free"), ("pinned", "pinned")][i % 2]
            mat, nom = _beam(rng, *ends)
            x, w = float(rng.uniform(0.2, 0.8)) * nom.length, 0.01 * nom.length
            factor = float(rng.uniform(0.1, 0.4))
            truth, location = nom.with_segment(x - w / 2, x + w / 2, factor), x
            label = f"{mat} crack EI x{factor:.2f} over 0.01 L at {x / nom.length:.2f} L"
            expected = "local_stiffness_loss"
            differs = "EI cut over 1% of L, the candidate's window is 10%"
        elif family == "notch":
            ends = [("clamped", "free"), ("free", "free")][i % 2]
            mat, nom = _beam(rng, *ends, slender=False)
            x = float(rng.uniform(0.25, 0.75)) * nom.length
            continuum = {"notch": (x, 2 * nom.length / 120 * 1.01, nom.height / 3)}
            location = x
            label = f"{mat} notch h/3 deep at {x / nom.length:.2f} L (2-D)"
            expected = "local_stiffness_loss"
            also = CONTINUUM_LOSS
            differs = "a notch in a 2-D continuum (stress concentration, shear)"
        elif family == "block":
            mat, nom = _beam(rng, "clamped", "free", slender=False)
            x = float(rng.uniform(0.3, 0.9)) * nom.length
            m = float(rng.uniform(0.1, 0.4)) * nom.mass
            continuum = {"block": (x, 0.05 * nom.length, m)}
            location = x
            label = f"{mat} block of {m / nom.mass:.2f} m at {x / nom.length:.2f} L (2-D)"
            expected = "added_mass"
            also = CONTINUUM_MASS
            differs = "mass spread over a footprint of 5% of L in a 2-D continuum"
        elif family == "rotary mass":
            ends = [("clamped", "free"), ("pinned", "pinned")][i % 2]
            mat, nom = _beam(rng, *ends)
            x = float(rng.uniform(0.2, 0.95)) * nom.length
            m = float(rng.uniform(0.1, 0.5)) * nom.mass
            r = float(rng.uniform(0.02, 0.05))
            truth, location = nom.with_mass(x, m, rotary_inertia=m * r * r), x
            label, expected = f"{mat} mass {m / nom.mass:.2f} m, radius {100 * r:.0f} cm, at " \
                f"{x / nom.length:.2f} L", "added_mass"
            also = ("rotary_mass",)
            differs = "a mass with rotary inertia; the candidate's is a point"
        elif family == "pad":
            mat, nom = _beam(rng, "clamped", "free")
            kt = 3 * nom.EI / nom.length**3 * 10 ** float(rng.uniform(1.5, 3))
            kr = nom.EI / nom.length * 10 ** float(rng.uniform(0.5, 2))
            truth = nom.with_ends("free", "free").with_spring(0.0, translational=kt,
                                                              rotational=kr)
            label, expected = f"{mat} clamped root on a pad", "support_flexibility"
            also = SOFT_ROOT
            differs = "both springs at the root; the candidate has one"
        elif family == "bolted":
            mat, nom = _beam(rng, "pinned", "pinned")
            k = nom.EI / nom.length * float(rng.uniform(0.5, 5))
            truth = nom.with_spring(0.0, rotational=k).with_spring(
                nom.length, rotational=k * float(rng.uniform(0.7, 1.3)))
            label, expected = f"{mat} pinned ends bolted (rotational springs)", \
                "rotational_restraint"
            differs = "unequal springs at both ends; the candidates have one value"
        elif family == "axial":
            ends = [("pinned", "pinned"), ("clamped", "clamped")][i % 2]
            mat, nom = _beam(rng, *ends)
            pcr = math.pi**2 * nom.EI / nom.length**2
            p = float(rng.choice([-1, 1]) * rng.uniform(0.2, 0.7)) * pcr
            truth = nom.with_axial_load(p)
            label, expected = f"{mat} {nom.left}-{nom.right} under {p / pcr:+.2f} Pcr", \
                "axial_load"
            differs = "transfer matrices of the loaded beam (closed-form candidates)"
        elif family == "density":
            ends = [("clamped", "free"), ("pinned", "pinned")][i % 2]
            mat, nom = _beam(rng, *ends)
            s = float(rng.choice([-1, 1]) * rng.uniform(0.08, 0.2))
            from dataclasses import replace

            truth = replace(nom, density=nom.density * (1 + s))
            label, expected = f"{mat} density {100 * s:+.0f}%", "stiffness_scale"
            differs = "the mass per length, which no effect changes (its equivalent named)"
        elif family == "pair":
            mat, nom = _beam(rng, "clamped", "free")
            k = nom.EI / nom.length * float(rng.uniform(5, 30))
            m = float(rng.uniform(0.1, 0.4)) * nom.mass
            truth = (nom.with_ends("pinned", "free").with_spring(0.0, rotational=k)
                     .with_mass(nom.length, m))
            label, expected = f"{mat} root spring and tip mass {m / nom.mass:.2f} m", \
                "support_flexibility+added_mass"
            also = ("support_flexibility+rotary_mass",)
            differs = "two effects at once"
        elif family == "taper":
            ends = [("clamped", "free"), ("pinned", "pinned")][i % 2]
            mat, nom = _beam(rng, *ends)
            truth = tapered(nom, ratio=float(rng.uniform(0.5, 0.7)))
            label, expected = f"{mat} tapered beam", "unexplained"
            differs = "a taper: outside the library"
        else:
            ends = [("clamped", "free"), ("pinned", "pinned"), ("free", "free")][i % 3]
            mat, nom = _beam(rng, *ends)
            truth = nom
            label, expected = f"{mat} {nom.left}-{nom.right} control", "none"
            differs = "no effect"
        out.append(Case(i, family, label, expected, location, also, nom, differs, truth,
                        continuum,
                        float(rng.uniform(0.003, 0.01)), float(rng.uniform(0.02, 0.05)),
                        bool(i % 2 == 0), int(rng.integers(5, 7)), int(rng.integers(9, 12)),
                        int(rng.integers(2**31))))
    return out


def measure(case, *, exact=False):
    """The case's noisy measurement (``exact=True``: the noise-free one too)."""
    rng = np.random.default_rng(case.seed)
    u = np.linspace(0.0, 1.0, case.n_sensors)
    u[1:-1] += rng.uniform(-0.02, 0.02, case.n_sensors - 2)
    x = u * case.nominal.length
    if case.continuum is not None:
        truth_md = plane_stress_modal_data(case.nominal, case.n_modes, x, **case.continuum)
    else:
        truth_md = transfer_modal_data(case.truth, case.n_modes, x)
    noisy = corrupt(truth_md, 100 * case.noise_freq, shape_percent=100 * case.noise_shape,
                    seed=case.seed, distribution="normal")
    return (truth_md, noisy) if exact else noisy


def hidden(case, exact):
    """Whether the noise hides the effect: the nominal's chi-square on the noise-free
    truth, in the true noise, below the margin between the test's critical value and its
    dof (the data could not show the effect; ``none`` is then an answer too)."""
    from scipy import stats as st

    from models.beam import elements_for
    from models.cache import ModelCache
    from search.stats import Candidate, Noise, fit

    n = case.n_modes + 2
    md = ModelCache().modal_data(case.nominal, elements_for(case.nominal, n, at_least=30), n,
                                 exact.positions)
    noise = Noise(case.noise_freq, case.noise_shape, "stated")
    f = fit(Candidate("none", (), lambda v: md), exact, noise)
    return f.chi2(noise, exact) < st.chi2.isf(0.01, f.dof) - f.dof


def _names(effect):
    return frozenset(effect.split("+"))


def run_case(case, executor=None):
    exact, measured = measure(case, exact=True)
    noise = ({"noise_freq": case.noise_freq, "noise_shape": case.noise_shape}
             if case.stated else {})
    d = diagnose(case.nominal, measured, executor=executor, **noise)
    return {"case": case.index, "family": case.family, "label": case.label,
            "differs": case.differs, "expected": case.expected, "stated": case.stated,
            **score(d, case, case.expected != "none" and hidden(case, exact))}


def score(d, case, hidden):
    """Whether Diagnosis ``d`` is right for ``case`` (its ``expected``, ``also``,
    ``location`` and ``nominal``): the answer -- or, when the answer is an effect, one the
    data cannot tell from it -- is the expected effect or its physical equivalent, a
    located one within 0.1 L; ``none`` is right too when the noise ``hidden`` the
    effect; a located effect (alone or in a pair) must lie within 0.1 L of the case's
    location.  Returns the row's answer columns."""
    named = [d.effect]
    if d.effect not in ("none", "unexplained"):
        named += ["+".join(p.split("@")[0] for p in e.split("+")) for e in d.equivalent]
    accepted = {_names(case.expected), *(_names(a) for a in case.also)}
    if hidden:
        accepted.add(_names("none"))
    right = any(_names(n) in accepted for n in named)
    loc_err = None
    if right and case.location is not None and d.location is not None and \
            LOCATED & set(d.effect.split("+")):
        # a mirrored position the diagnosis says the data cannot tell from it counts
        loc_err = min(abs(x - case.location) for x in [d.location,
                                                       *d.location_alternatives]) \
            / case.nominal.length
        right = loc_err <= 0.1
    prob = None
    if d.effect == "none":
        prob = d.probabilities.get("none")
    elif d.effect != "unexplained":
        prob = max((v for k, v in d.probabilities.items()
                    if _names("+".join(p.split("@")[0] for p in k.split("+")))
                    == _names(d.effect)), default=None)
    return {"predicted": d.effect, "equivalent": d.equivalent, "right": bool(right),
            "probability": prob, "location_error": loc_err,
            "shrink_heldout": d.shrink_heldout, "noise": d.noise, "p_value": d.p_value,
            "testable": d.testable, "untestable_reason": d.untestable_reason,
            "chosen": d.verdict.chosen}


def run_independent(n=44, seed=0, *, executor=None, progress=None):
    rows = []
    for case in cases(n, seed):
        rows.append(run_case(case, executor))
        if progress is not None:
            progress(rows[-1])
    return summarize(rows, n, seed)


def summarize(rows, n, seed):
    def rate(rs):
        return float(np.mean([r["right"] for r in rs])) if rs else None

    bins = (0.0, 0.5, 0.7, 0.9, 0.99, 1.0000001)
    table = []
    with_p = [r for r in rows if r["probability"] is not None]
    for lo, hi in zip(bins[:-1], bins[1:], strict=True):
        rs = [r for r in with_p if lo <= r["probability"] < hi]
        table.append({"from": lo, "to": min(hi, 1.0), "answers": len(rs), "right": rate(rs)})
    confident_wrong = [r for r in with_p if r["probability"] >= 0.9 and not r["right"]]
    loc = [r["location_error"] for r in rows if r["location_error"] is not None]
    shrink = [r["shrink_heldout"] for r in rows if r["expected"] not in ("none", "unexplained")
              and r["right"] and r["shrink_heldout"] is not None]
    labels = sorted({r["expected"] for r in rows} | {r["predicted"] for r in rows})
    confusion = {t: {p: 0 for p in labels} for t in labels}
    for r in rows:
        confusion[r["expected"]][r["predicted"]] += 1
    return {"cases": n, "seed": seed, "right": rate(rows),
            "stated": rate([r for r in rows if r["stated"]]),
            "unstated": rate([r for r in rows if not r["stated"]]),
            "confident_wrong_fraction": len(confident_wrong) / len(rows),
            "reliability": table, "confusion": confusion,
            "localization_error_max": max(loc) if loc else None,
            "median_shrink_heldout": float(np.median(shrink)) if shrink else None,
            "misses": [r for r in rows if not r["right"]], "rows": rows}


def format_independent(result):
    parts = [f"noise {name} {100 * result[key]:.1f}%" for key, name in
             (("stated", "stated"), ("unstated", "estimated")) if result[key] is not None]
    out = [f"gap-bench on independent physics: {result['cases']} cases, seed {result['seed']}",
           f"right: {100 * result['right']:.1f}% ({', '.join(parts)}); wrong with "
           f"probability >= 0.9: {100 * result['confident_wrong_fraction']:.1f}% of cases",
           "largest localization error: " + (
               "-" if result["localization_error_max"] is None
               else f"{100 * result['localization_error_max']:.1f}% of L")
           + "; median held-out shrink: " + (
               "-" if result["median_shrink_heldout"] is None
               else f"{100 * result['median_shrink_heldout']:.0f}%"), "",
           "reliability of the answers' probabilities:"]
    for b in result["reliability"]:
        r = "-" if b["right"] is None else f"{100 * b['right']:.0f}%"
        out.append(f"  {b['from']:.2f}-{b['to']:.2f}  {b['answers']:>4} answers  right {r}")
    out += ["", "confusion (expected -> answered):"]
    for t, row in result["confusion"].items():
        got = ", ".join(f"{p} {c}" for p, c in row.items() if c)
        out.append(f"  {t:<32} {got}")
    if result["misses"]:
        out += ["", "misses:"]
        out += [f"  case {r['case']}: {r['label']} ({'stated' if r['stated'] else 'unstated'}"
                f" noise): {r['predicted']}, expected {r['expected']}" for r in result["misses"]]
    return "\n".join(out)
