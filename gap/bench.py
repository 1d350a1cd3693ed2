"""The blind withheld-effect suite: generated cases, each diagnosed without its effect.

Truths come from physics independent of the candidates fitted by the diagnosis (40- or
30-element Euler-Bernoulli FE, Timoshenko FE for shear): exact transfer matrices for
springs, masses, axial loads and stiffness changes; a 2-D plane-stress continuum model
(scikit-fem) and the exact Timoshenko solution for shear deformation.  Noise is added to
frequencies and shapes.  Cases: each effect at several strengths and positions on
cantilever, simply supported and free-free beams; no-effect controls; and an effect the
library lacks (a tapered beam), whose right answer is ``unexplained``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from models.beam import Beam
from models.continuum import plane_stress_modal_data
from models.exact import timoshenko_pinned_frequencies
from models.modal import ModalData, corrupt
from models.transfer import transfer_modal_data

from .diagnose import NONE_LEVEL, diagnose

__all__ = ["BenchCase", "cases", "run_bench", "summarize", "tapered"]

NOISE_FREQ, NOISE_SHAPE = 0.005, 0.03  # the stated noise: 0.5% on f, 3% on shapes
N_MODES, N_SENSORS = 6, 11
SLENDER = dict(length=1.0, width=0.04, height=0.04, youngs_modulus=70e9, density=2700.0,
               poisson_ratio=0.33)
DEEP = {**SLENDER, "height": 0.1}  # L/h = 10: shear deformation shows
ENDS = {"cantilever": ("clamped", "free"), "simply supported": ("pinned", "pinned"),
        "free-free": ("free", "free")}


@dataclass(frozen=True)
class BenchCase:
    label: str
    support: str  # cantilever, simply supported, free-free
    effect: str  # the withheld truth: an effect name, "none" or "unexplained"
    location: float | None  # m, where the effect has one
    nominal: Beam
    truth: Beam
    physics: str  # transfer | continuum | timoshenko


def tapered(beam, ratio=0.6, pieces=10):
    """A linear taper of the height from (1 + t) h to (1 - t) h, as stepped segments."""
    b, t = beam, (1 - ratio) / (1 + ratio)
    for k in range(pieces):
        s = 1 + t - 2 * t * (k + 0.5) / pieces
        b = b.with_segment(k / pieces * beam.length, (k + 1) / pieces * beam.length,
                           stiffness_factor=s**3, mass_factor=s)
    return b


def cases():
    """The full suite (deterministic)."""
    out = []
    for support, (left, right) in ENDS.items():
        nom = Beam(**SLENDER, left=left, right=right)
        L, EI, m = nom.length, nom.EI, nom.mass

        def add(label, effect, location, truth, physics="transfer", nominal=nom,
                support=support):
            out.append(BenchCase(f"{support}: {label}", support, effect, location, nominal,
                                 truth, physics))

        for frac, ratio in itertools.product((0.3, 0.7, 1.0), (0.1, 0.3)):
            if frac == 1.0 and right == "pinned":
                continue  # a mass on a support does not move: nothing to find
            add(f"mass {ratio:g} m at {frac:g} L", "added_mass", frac * L,
                nom.with_mass(frac * L, ratio * m))
        for frac, factor in itertools.product((0.25, 0.6), (0.3, 0.6)):
            add(f"EI x{factor:g} over 0.1 L at {frac:g} L", "local_stiffness_loss", frac * L,
                nom.with_segment(frac * L - 0.05 * L, frac * L + 0.05 * L,
                                 stiffness_factor=factor))
        for factor in (0.85, 1.2):
            add(f"EI x{factor:g} everywhere", "stiffness_scale", None,
                nom.with_segment(0.0, L, stiffness_factor=factor))
        pcr = math.pi**2 * EI / L**2
        for ratio in (0.5, 3.0):
            add(f"axial tension {ratio:g} Pcr", "axial_load", None,
                nom.with_axial_load(ratio * pcr))
        # support flexibility at each end the model fixes or leaves free
        for side, x0 in (("left", 0.0), ("right", L)):
            kind = getattr(nom, side)
            for strength in (3.0, 30.0):
                if kind == "clamped":
                    truth = nom.with_ends("pinned", right).with_spring(
                        x0, rotational=strength * EI / L)
                    what = f"clamp at the {side} end on a rotational spring {strength:g} EI/L"
                elif kind == "pinned":
                    b = nom.with_ends("free" if side == "left" else left,
                                      "free" if side == "right" else right)
                    truth = b.with_spring(x0, translational=strength * 3 * EI / L**3)
                    what = f"pin at the {side} end on a spring {strength:g} x 3EI/L^3"
                else:
                    truth = nom.with_spring(x0, translational=strength * 3 * EI / L**3)
                    what = f"{side} end on a spring {strength:g} x 3EI/L^3"
                if support == "free-free" and side == "left":
                    continue  # mirror of the right end
                add(what, "support_flexibility", x0, truth)
        deep = Beam(**DEEP, left=left, right=right)
        add("deep beam (L/h = 10): shear deformation", "shear_deformation", None, deep,
            physics="timoshenko" if support == "simply supported" else "continuum",
            nominal=deep)
        for seed in range(2):
            add(f"no effect (control {seed + 1})", "none", None, nom)
        add("tapered beam (not in the library)", "unexplained", None, tapered(nom))
    return out


def measure(case, seed):
    x = np.linspace(0.0, case.nominal.length, N_SENSORS)
    if case.physics == "continuum":
        exact = plane_stress_modal_data(case.truth, N_MODES, x)
    elif case.physics == "timoshenko":  # exact pinned-pinned Timoshenko: shapes are sines
        f = timoshenko_pinned_frequencies(case.truth, N_MODES)
        shapes = np.column_stack([np.sin((j + 1) * np.pi * x / case.truth.length)
                                  for j in range(N_MODES)])
        exact = ModalData(f, shapes, x, source="exact Timoshenko")
    else:
        exact = transfer_modal_data(case.truth, N_MODES, x)
    return corrupt(exact, 100 * NOISE_FREQ, shape_percent=100 * NOISE_SHAPE, seed=seed)


def run_case(case, seed=0, executor=None):
    d = diagnose(case.nominal, measure(case, seed), noise_freq=NOISE_FREQ,
                 noise_shape=NOISE_SHAPE, executor=executor)
    predicted = d.effect
    correct = predicted == case.effect
    if correct and case.effect == "support_flexibility":
        correct = d.location is not None and abs(d.location - case.location) < 1e-9
    loc_err = None
    if case.location is not None and d.location is not None and predicted == case.effect:
        loc_err = abs(d.location - case.location) / case.nominal.length
    return {"case": case.label, "support": case.support, "truth": case.effect,
            "predicted": predicted, "correct": bool(correct), "location_error": loc_err,
            "shrink_heldout": d.shrink_heldout,
            "gap_before_heldout": d.gap_before["heldout"],
            "gap_after_heldout": d.gap_after["heldout"], "parameters": d.parameters}


def run_bench(n_cases=None, seed=0, executor=None, progress=None, parallel="candidates"):
    """Run the suite (or a seeded subset of ``n_cases``); returns the records and summary.

    ``executor`` (a concurrent.futures Executor) fits each case's candidates concurrently
    (``parallel="candidates"``) or runs whole cases concurrently (``parallel="cases"``,
    for a Dask cluster); the records are those of the serial run either way.
    """
    if parallel not in ("candidates", "cases"):
        raise ValueError(f"parallel must be 'candidates' or 'cases', got {parallel!r}")
    suite = cases()
    if n_cases is not None and n_cases < len(suite):
        rng = np.random.default_rng(seed)
        suite = [suite[i] for i in sorted(rng.choice(len(suite), n_cases, replace=False))]
    seeds = [seed + k for k in range(len(suite))]
    if executor is not None and parallel == "cases":
        futures = [executor.submit(run_case, case, s) for case, s in zip(suite, seeds,
                                                                          strict=True)]
        results = (f.result() for f in futures)
    else:
        results = (run_case(case, s, executor=executor) for case, s in zip(suite, seeds,
                                                                            strict=True))
    records = []
    for record in results:
        records.append(record)
        if progress is not None:
            progress(record)
    return {"records": records, **summarize(records)}


def summarize(records):
    labels = sorted({r["truth"] for r in records} | {r["predicted"] for r in records})
    confusion = {t: {p: 0 for p in labels} for t in labels}
    for r in records:
        confusion[r["truth"]][r["predicted"]] += 1
    loc = [r["location_error"] for r in records if r["location_error"] is not None]
    shrink = [r["shrink_heldout"] for r in records
              if r["truth"] not in ("none", "unexplained")
              and r["gap_before_heldout"] > NONE_LEVEL]
    return {"cases": len(records), "accuracy": float(np.mean([r["correct"] for r in records])),
            "confusion": confusion,
            "localization_error_median": float(np.median(loc)) if loc else None,
            "localization_error_max": float(np.max(loc)) if loc else None,
            "median_shrink_heldout": float(np.median(shrink)) if shrink else None,
            "shrink_cases": len(shrink)}
