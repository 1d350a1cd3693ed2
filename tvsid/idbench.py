"""The identification study: seeded cases of independent physics, each identified blind.

Each case is a structure of the paper's beam family measured through *exact transfer
matrices* (``models.transfer``; the space's models answer by closed form or a 40-element
FE), its parameters drawn off every prototype's values:

- the material: E and density each off by up to 0.3% (a handbook value against a real bar);
- an added mass of 0.05-0.5 beam masses at the tip of a cantilever, or anywhere along a
  supported beam (uniform on 0.05-0.95 L, one case in four at a node of a measured mode:
  mid-span, L/3, 2L/3 or L/4);
- a clamped beam whose right end sits on a translational spring, log-uniform over three
  decades (0.1-100 times the cantilever's tip stiffness 3EI/L^3): outside the space;
- 3-6 modes at 7-9 sensors (both ends, the others about evenly spaced), normal noise of
  1-10% (one level for frequencies and shapes), stated in one case of two and unstated
  (estimated) in the other.

A case is right when the answer (or a model the answer lists as ``equivalent``, the data
being unable to tell them apart) is the truth's model, and an identified mass is within
35% and 0.15 L of the truth's.  A truth outside the space (the spring) is right when, with
the noise stated, the answer is not called exact, or names the in-space model nearest the
truth (the least BIC on the noise-free truth) and that model's noise-free misfit
stays below the test's margin (the data could not tell); with the noise estimated (no test
possible), when the answer is that nearest model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy import stats as _st

from models.modal import corrupt
from models.space import beam_space
from models.transfer import transfer_modal_data
from search.stats import noise_of

from .modelid import StatisticalObjective, identify_model

__all__ = ["Case", "OutsideCase", "cases", "format_outside", "format_study",
           "outside_cases", "run_outside", "run_study"]

IN_SPACE = ("cantilever", "cantilever_tip_mass", "supported", "supported_added_mass",
            "clamped_supported")
SPRING = "clamped_spring_supported"
MASS_TOLERANCE, POSITION_TOLERANCE = 0.35, 0.15  # relative; fraction of L
BINS = (0.0, 0.5, 0.7, 0.9, 0.99, 1.0000001)


@dataclass(frozen=True)
class Case:
    index: int
    structure: str  # the truth's model of the space, or SPRING
    truth: object  # a Beam
    mass: float | None  # kg
    position: float | None  # m
    spring: float | None  # N/m
    noise: float  # relative standard deviation, frequencies and shapes
    stated: bool
    n_modes: int
    n_sensors: int
    seed: int

    @property
    def label(self):
        what = self.structure
        if self.mass is not None:
            what += (f" {self.mass / self.truth.bare().mass:.2f}m at "
                     f"{self.position / self.truth.length:.2f}L")
        if self.spring is not None:
            what += f" k={self.spring:.3g} N/m"
        return (f"{what}, {100 * self.noise:.1f}% {'stated' if self.stated else 'unstated'}, "
                f"{self.n_modes} modes")


def cases(n=200, seed=0, kb=None):
    """``n`` seeded cases (see the module text)."""
    kb = kb or beam_space()
    rng = np.random.default_rng(seed)
    kinds = (*IN_SPACE, SPRING)
    out = []
    for i in range(n):
        structure = kinds[i % len(kinds)]
        frame = kb[structure if structure != SPRING else "cantilever"]
        proto = frame.get("beam").bare()
        base = replace(proto, youngs_modulus=proto.youngs_modulus * (1 + rng.uniform(-3e-3, 3e-3)),
                       density=proto.density * (1 + rng.uniform(-3e-3, 3e-3)))
        if structure == SPRING:
            base = base.with_ends("clamped", "free")
        else:
            base = base.with_ends(frame.get("left"), frame.get("right"))
        mass = position = spring = None
        truth = base
        if structure.endswith("mass"):
            mass = float(rng.uniform(0.05, 0.5) * base.mass)
            if structure == "cantilever_tip_mass":
                position = base.length
            elif rng.uniform() < 0.25:  # at a node of a measured mode
                position = float(rng.choice([0.5, 1 / 3, 2 / 3, 0.25]) * base.length)
            else:
                position = float(rng.uniform(0.05, 0.95) * base.length)
            truth = base.with_mass(position, mass)
        if structure == SPRING:
            k_tip = 3 * base.EI / base.length**3
            spring = float(k_tip * 10 ** rng.uniform(-1, 2))
            truth = base.with_spring(base.length, translational=spring)
        out.append(Case(i, structure, truth, mass, position, spring,
                        float(rng.uniform(0.01, 0.10)), bool(i % 2 == 0),
                        int(rng.integers(3, 7)), int(rng.integers(7, 10)),
                        int(rng.integers(2**31))))
    return out


def sensors(case):
    """The case's sensor positions (m): both ends and interior points spaced evenly, each
    moved by up to 3% of L (evenly spaced sensors sit at every node of some mode: a
    supported beam's mode n-1 at n sensors, whose measured shape is then noise alone)."""
    rng = np.random.default_rng(case.seed + 1)
    u = np.linspace(0.0, 1.0, case.n_sensors)
    u[1:-1] += rng.uniform(-0.03, 0.03, case.n_sensors - 2)
    return u * case.truth.length


def measure(case):
    """The noise-free and the noisy measurement of a case."""
    x = sensors(case)
    exact = transfer_modal_data(case.truth, case.n_modes, x,
                                source=f"case {case.index} (transfer matrices)")
    return exact, corrupt(exact, 100 * case.noise, seed=case.seed, distribution="normal")


def _nearest(case, exact, kb):
    """The in-space model nearest a truth outside the space, and whether the data could
    tell it from the truth: its noise-free chi2 in the true noise, against the margin
    between the test's critical value and the dof."""
    noise = noise_of(exact, case.noise, case.noise)
    J = StatisticalObjective(kb, exact, noise)
    fits = {m: J.fit(kb[m]) for m in IN_SPACE}
    bic = {m: f.bic(noise, exact) for m, f in fits.items()}
    name = min(bic, key=bic.get)  # the model the data would favour without their noise
    dof = fits[name].dof
    return name, fits[name].chi2(noise, exact) < _st.chi2.isf(0.01, dof) - dof


def judge_case(case, out, kb, exact):
    """(right, why) of one identification."""
    named = [out.model, *out.equivalent]
    if case.structure == SPRING:
        nearest, hidden = _nearest(case, exact, kb)
        if case.stated:
            if not out.exact:
                return True, "not exact (outside the space)"
            return nearest in named and hidden, f"called exact {out.model}; nearest {nearest}"
        return nearest in named, f"{out.model}; nearest {nearest}"
    if case.structure not in named:
        return False, f"named {out.model}"
    if case.mass is not None and out.model == case.structure:
        got = out.added_mass
        mass_ok = abs(got["mass"] / case.mass - 1) <= MASS_TOLERANCE
        where_ok = abs(got["position"] - case.position) <= POSITION_TOLERANCE * case.truth.length
        if not (mass_ok and where_ok):
            return False, (f"mass {got['mass']:.3g} kg at {got['position']:.3g} m "
                           f"(true {case.mass:.3g} kg at {case.position:.3g} m)")
    return True, "" if out.model == case.structure else f"equivalent to {out.model}"


def run_study(n=200, seed=0, *, progress=None):
    """Identify every case; the rows, the success rate, the reliability table of the
    answers' probabilities and the noise estimates against the truth."""
    kb = beam_space()
    rows = []
    for case in cases(n, seed, kb):
        exact, measured = measure(case)
        noise = {"noise_freq": case.noise, "noise_shape": case.noise} if case.stated else {}
        out = identify_model(measured, kb=kb, **noise)
        right, why = judge_case(case, out, kb, exact)
        rows.append({"case": case.index, "label": case.label, "structure": case.structure,
                     "stated": case.stated, "noise": case.noise, "model": out.model,
                     "equivalent": out.equivalent, "exact": out.exact,
                     "probability": out.probabilities[out.model], "p_value": out.p_value,
                     "noise_estimate": None if case.stated else out.noise["freq"],
                     "added_mass": out.added_mass, "evaluations": out.evaluations,
                     "fit_evaluations": out.fit_evaluations, "right": right, "why": why,
                     "noise_used": out.noise, "testable": out.testable,
                     "untestable_reason": out.untestable_reason})
        if progress is not None:
            progress(rows[-1])
    return summarize(rows, n, seed)


def summarize(rows, n, seed):
    """The study's figures from its rows."""
    def rate(rs):
        return sum(r["right"] for r in rs) / len(rs) if rs else None

    table = []
    for lo, hi in zip(BINS[:-1], BINS[1:], strict=True):
        rs = [r for r in rows if lo <= r["probability"] < hi]
        table.append({"from": lo, "to": min(hi, 1.0), "answers": len(rs), "right": rate(rs)})
    confident = [r for r in rows if r["probability"] >= 0.9]
    # in-space truths only: a model outside the truth's form absorbs the misfit into the
    # noise (reported per case)
    ratios = [r["noise_estimate"] / r["noise"] for r in rows
              if r["noise_estimate"] and r["structure"] != SPRING]
    by = {}
    for r in rows:
        by.setdefault(r["structure"], []).append(r)
    return {"cases": n, "seed": seed, "right": rate(rows),
            "stated": rate([r for r in rows if r["stated"]]),
            "unstated": rate([r for r in rows if not r["stated"]]),
            "confident_right": rate(confident), "confident": len(confident),
            "reliability": table,
            "by_structure": {k: {"cases": len(v), "right": rate(v),
                                 "C_mean": float(np.mean([r["evaluations"] for r in v]))}
                             for k, v in by.items()},
            "noise_ratio": None if not ratios else {
                "median": float(np.median(ratios)), "min": float(np.min(ratios)),
                "max": float(np.max(ratios))},
            "misses": [r for r in rows if not r["right"]], "rows": rows}


def format_study(result):
    out = [f"identification study: {result['cases']} cases of independent physics (transfer "
           f"matrices, parameters off the prototypes'), seed {result['seed']}",
           f"right: {100 * result['right']:.1f}% (noise stated {100 * result['stated']:.1f}%, "
           f"estimated {100 * result['unstated']:.1f}%)",
           f"answers with probability >= 0.9: {result['confident']}, right "
           f"{100 * (result['confident_right'] or 0):.1f}%", "",
           "reliability of the answers' probabilities:",
           f"  {'probability':<14} {'answers':>7} {'right':>7}"]
    for b in result["reliability"]:
        r = "-" if b["right"] is None else f"{100 * b['right']:.0f}%"
        out.append(f"  {b['from']:.2f}-{b['to']:.2f}     {b['answers']:>7} {r:>7}")
    out += ["", "per structure (the Fig. 8 runs on independent truths):",
            f"  {'structure':<26} {'cases':>5} {'right':>6} {'C':>5}"]
    for k, v in result["by_structure"].items():
        out.append(f"  {k:<26} {v['cases']:>5} {100 * v['right']:>5.0f}% {v['C_mean']:>5.1f}")
    if result["noise_ratio"]:
        q = result["noise_ratio"]
        out.append(f"\nestimated / true noise (truths in the space): median "
                   f"{q['median']:.2f}, range {q['min']:.2f}-{q['max']:.2f}")
    if result["misses"]:
        out.append("\nmisses:")
        out += [f"  case {r['case']}: {r['label']}: {r['why']} (P = {r['probability']:.2f})"
                for r in result["misses"]]
    return "\n".join(out)


# -- truths outside the space, identified with the gap diagnosis (``--suite outside``) ------

OUTSIDE = ("tip_spring", "crack", "elastic_support", "rotary_tip_mass")


@dataclass(frozen=True)
class OutsideCase:
    index: int
    kind: str  # one of OUTSIDE
    truth: object  # a Beam
    detail: str
    noise: float  # relative, frequencies and shapes; never stated
    n_modes: int
    n_sensors: int
    seed: int

    @property
    def label(self):
        return f"{self.kind} ({self.detail}), {100 * self.noise:.1f}% unstated, " \
               f"{self.n_modes} modes"


def outside_cases(n=40, seed=0, kb=None):
    """``n`` seeded truths outside the space, of the cantilever prototype with its material
    off by up to 0.3%: a tip spring (2-60 EI/L^3, log-uniform), a crack (EI x 0.1-0.3 over
    0.03-0.05 L, centred at 0.15-0.8 L), an intermediate elastic support (10-100 EI/L^3 at
    0.3-0.8 L), a tip mass of 0.1-0.5 beam masses with rotary inertia (radius of gyration
    0.05-0.15 L); 3-4 modes at 7-9 sensors, 1-5% normal noise, never stated."""
    kb = kb or beam_space()
    rng = np.random.default_rng(seed)
    proto = kb["cantilever"].get("beam").bare()
    out = []
    for i in range(n):
        kind = OUTSIDE[i % len(OUTSIDE)]
        b = replace(proto, youngs_modulus=proto.youngs_modulus * (1 + rng.uniform(-3e-3, 3e-3)),
                    density=proto.density * (1 + rng.uniform(-3e-3, 3e-3))).with_ends(
            "clamped", "free")
        L, EI = b.length, b.EI
        if kind == "tip_spring":
            k = float(10 ** rng.uniform(math.log10(2), math.log10(60)) * EI / L**3)
            truth, detail = b.with_spring(L, translational=k), f"k = {k:.3g} N/m"
        elif kind == "crack":
            factor, width = float(rng.uniform(0.1, 0.3)), float(rng.uniform(0.03, 0.05) * L)
            at = float(rng.uniform(0.15, 0.8) * L)
            truth = b.with_segment(at - width / 2, at + width / 2, stiffness_factor=factor)
            detail = f"EI x{factor:.2f} over {width / L:.3f} L at {at / L:.2f} L"
        elif kind == "elastic_support":
            k = float(10 ** rng.uniform(1, 2) * EI / L**3)
            at = float(rng.uniform(0.3, 0.8) * L)
            truth, detail = b.with_spring(at, translational=k), f"k = {k:.3g} N/m at " \
                                                                 f"{at / L:.2f} L"
        else:
            m = float(rng.uniform(0.1, 0.5) * b.mass)
            r = float(rng.uniform(0.05, 0.15) * L)
            truth = b.with_mass(L, m, rotary_inertia=m * r * r)
            detail = f"{m / b.mass:.2f} m, radius of gyration {r / L:.2f} L"
        out.append(OutsideCase(i, kind, truth, detail, float(rng.uniform(0.01, 0.05)),
                               int(rng.integers(3, 5)), int(rng.integers(7, 10)),
                               int(rng.integers(2**31))))
    return out


def run_outside(n=40, seed=0, *, progress=None):
    """Identify every truth outside the space (:func:`tvsid.pipeline.identify`, the gap
    diagnosis included, the noise unstated); right when the answer is not called exact."""
    from .pipeline import identify

    kb = beam_space()
    rows = []
    for case in outside_cases(n, seed, kb):
        exact, measured = measure(case)
        out = identify(measured, kb=kb).to_dict()
        gap = out.get("gap") or {}
        rows.append({"case": case.index, "label": case.label, "kind": case.kind,
                     "model": out["model"], "exact": out["exact"], "p_value": out["p_value"],
                     "testable": out["testable"], "untestable_reason": out["untestable_reason"],
                     "outside_space": out.get("outside_space"), "effect": gap.get("effect"),
                     "noise_used": out["noise"], "right": out["exact"] is False})
        if progress is not None:
            progress(rows[-1])
    kinds = {}
    for r in rows:
        kinds.setdefault(r["kind"], []).append(r)
    return {"cases": n, "seed": seed, "suite": "outside",
            "not_exact": sum(r["right"] for r in rows) / len(rows),
            "by_kind": {k: {"cases": len(v), "not_exact": sum(r["right"] for r in v) / len(v),
                            "effects": _count([r["effect"] for r in v])}
                        for k, v in kinds.items()},
            "misses": [r for r in rows if not r["right"]], "rows": rows}


def _count(names):
    out = {}
    for n in names:
        out[str(n)] = out.get(str(n), 0) + 1
    return out


def format_outside(result):
    out = [f"identification study, truths outside the space: {result['cases']} cases "
           f"(transfer matrices, noise unstated), seed {result['seed']}",
           f"called not exact: {100 * result['not_exact']:.1f}%", "",
           f"  {'truth':<16} {'cases':>5} {'not exact':>9}  gap effects"]
    for k, v in result["by_kind"].items():
        effects = ", ".join(f"{e} {c}" for e, c in sorted(v["effects"].items()))
        out.append(f"  {k:<16} {v['cases']:>5} {100 * v['not_exact']:>8.0f}%  {effects}")
    if result["misses"]:
        out.append("\nmisses (called exact):")
        out += [f"  case {r['case']}: {r['label']}: {r['model']}, p = {r['p_value']:.3g}"
                f"{'' if r['testable'] else ' (no test)'}, gap {r['effect']}"
                for r in result["misses"]]
    return "\n".join(out)
