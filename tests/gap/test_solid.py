"""Modes of a 3-D solid beam (scikit-fem hexahedra), given to 0.01% as an extraction
from FRFs gives them: the Euler-Bernoulli nominal is off by 0.2-2% on its own (the clamp
holding the whole root face, shear, rotary inertia), which the model's discrepancy takes
(search.noise.Discrepancy); a missing effect is still named."""

from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np
import pytest

from gap import diagnose
from models.beam import Beam
from models.modal import corrupt
from models.solid import solid_modal_data
from models.transfer import transfer_modal_data

NOMINAL = Beam(0.5, 0.012, 0.01, 69e9, 2700, 0.33, "clamped", "free")
# the truth's material drawn off the nominal's, as a handbook value is
TRUTH = replace(NOMINAL, youngs_modulus=69e9 * 1.013, density=2700 * 0.995)
L = NOMINAL.length
X = np.linspace(0.0, L, 9)
X[1:-1] += np.random.default_rng(0).uniform(-0.01, 0.01, 7) * L


def _measured(**feature):
    md = solid_modal_data(TRUTH, 6, X, **{"nx": 48, **feature})
    noisy = corrupt(md, 0.01, shape_percent=1.0, seed=1, distribution="normal")
    return replace(noisy, frequency_std=1e-4 * noisy.frequencies_hz,
                   shape_std=np.full(6, 0.01))


def test_the_solid_differs_from_beam_theory_by_more_than_its_noise():
    # an independent check of the solid: against exact Euler-Bernoulli frequencies it is
    # within 0.5% in mode 1 and lower by 1-3% in mode 6 (shear and rotary inertia grow
    # as (h k)^2: Timoshenko's correction for L/h = 50)
    eb = transfer_modal_data(TRUTH, 6, X).frequencies_hz
    err = solid_modal_data(TRUTH, 6, X, nx=48).frequencies_hz / eb - 1
    assert abs(err[0]) < 5e-3 and -0.03 < err[5] < -0.01


@pytest.mark.parametrize("feature, expected, where", [
    ({}, "none", None),
    ({"slot": (0.3 * L, 2 * L / 48 * 1.01, 0.0025), "nz": 4}, "local_stiffness_loss",
     0.3 * L),
    # a pad under the clamp is a root spring, or the stiffness it loses at the root
    ({"pad": (L / 48 * 1.01, 0.05)}, "support_flexibility|local_stiffness_loss", 0.0),
    ({"block": (0.7 * L, 0.04 * L, 0.1 * NOMINAL.mass)}, "added_mass", 0.7 * L),
], ids=["control", "slot", "pad", "block"])
def test_solid_truths_are_named_by_their_effects(feature, expected, where):
    with ThreadPoolExecutor(2) as pool:
        d = diagnose(NOMINAL, _measured(**feature), executor=pool)
    assert d.effect != "unexplained"
    named = {p.split("@")[0] for e in [d.verdict.chosen, *d.equivalent] for p in e.split("+")}
    if expected == "added_mass":
        named |= {"added_mass"} if "rotary_mass" in named else set()
    assert d.effect == "none" if expected == "none" else set(expected.split("|")) & named
    if where is not None:  # located; a root spring has its end, not a position
        if d.location is None:
            assert d.effect == "support_flexibility" and d.parameters["end"] == "left"
        else:
            assert abs(d.location - where) < 0.05 * L
    disc = d.noise.get("discrepancy")
    assert disc is not None and disc["a"] <= 1e-2  # reported beside the noise
    from tvsid.gapreport import format_diagnosis  # and in the text, when estimated

    said = f"the residual of {disc.get('model')}" in format_diagnosis(d)
    assert said == (disc["source"] == "prior")
