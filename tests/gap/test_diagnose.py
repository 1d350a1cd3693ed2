"""The gap diagnosis on data from physics independent of the candidates it fits."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from gap import diagnose, effect_space
from gap.bench import cases, run_bench
from models.beam import Beam
from models.continuum import plane_stress_modal_data
from models.modal import corrupt
from models.transfer import transfer_modal_data

BEAM = Beam(length=1.0, width=0.04, height=0.04, youngs_modulus=70e9, density=2700.0)
X = np.linspace(0.0, 1.0, 11)


def measured(truth, seed=1, shapes=True):
    md = corrupt(transfer_modal_data(truth, 6, X), 0.5, shape_percent=3, seed=seed)
    return md if shapes else md.without_shapes()


def test_a_root_many_times_softer_is_a_local_stiffness_loss_there():
    # a soft layer under the clamp: EI x 0.03 over the first 4.3% of the length.  The
    # factor is fitted in log space from 0.01: on the linear 0.05-1 range it had, the
    # scan's lowest level (0.145) left the fit in a local minimum 70 times the optimum's
    # cost (a 3-D solid's pad in the virtual suite, answered with a pair)
    d = diagnose(BEAM, measured(BEAM.with_segment(0.0, 0.043, 0.03)), noise_shape=0.03,
                 effects=["local_stiffness_loss"], pairs=False)
    assert d.effect == "local_stiffness_loss"
    assert d.parameters["factor on EI"] == pytest.approx(0.03, rel=0.3)
    assert d.location < 0.05 and d.p_value > 0.01


def test_a_local_stiffness_loss_is_found_and_placed():
    d = diagnose(BEAM, measured(BEAM.with_segment(0.55, 0.65, 0.4)), noise_shape=0.03)
    assert d.effect == "local_stiffness_loss"
    assert d.location == pytest.approx(0.6, abs=0.05)
    assert d.parameters["factor on EI"] == pytest.approx(0.4, abs=0.1)
    assert d.shrink_heldout > 0.7
    xm, change = d.strain_energy  # the weakened elements gain strain energy
    assert xm[int(np.argmax(change))] == pytest.approx(0.6, abs=0.1)
    assert set(d.to_dict()) >= {"nominal", "modes_used", "gap_before", "where", "effect",
                                "location", "parameters", "gap_after", "shrink_heldout",
                                "ranking", "noise", "probabilities", "equivalent",
                                "uncertainty", "location_interval", "at_bound"}
    lo, hi = d.location_interval
    assert lo < 0.6 < hi and hi - lo < 0.2  # the truth's centre inside a narrow interval
    assert d.probabilities["local_stiffness_loss"] > 0.9 and not d.at_bound
    assert d.modes_used == {"train": [1, 2, 3, 4], "heldout": [5, 6]}
    assert {"mode", "freq_error", "mac"} == set(d.where["per_mode"][0])


def test_no_effect_is_none_and_an_outside_effect_is_unexplained():
    assert diagnose(BEAM, measured(BEAM), noise_shape=0.03).effect == "none"
    taper = BEAM
    for k in range(10):  # a linear taper: not in the library
        s = 1.25 - 0.05 * k
        taper = taper.with_segment(k / 10, (k + 1) / 10, stiffness_factor=s**3, mass_factor=s)
    assert diagnose(BEAM, measured(taper), noise_shape=0.03).effect == "unexplained"


def test_frequency_only_data_reports_what_cannot_be_told_apart():
    # tip-mass ratio a on a cantilever and a root rotational spring K = 1/a: one spectrum
    d = diagnose(BEAM, measured(BEAM.with_mass(1.0, 0.3 * BEAM.mass), shapes=False))
    assert {d.effect, *[e.split("@")[0] for e in d.equivalent]} >= {"added_mass",
                                                                   "support_flexibility"}


def test_shear_deformation_from_a_2d_continuum():
    deep = Beam(length=1.0, width=0.04, height=0.1, youngs_modulus=70e9, density=2700.0,
                poisson_ratio=0.33)
    md = corrupt(plane_stress_modal_data(deep, 6, X), 0.5, shape_percent=3, seed=2)
    d = diagnose(deep, md, noise_shape=0.03)
    assert d.effect == "shear_deformation" and d.shrink_heldout > 0.9


def test_bad_input():
    few = measured(BEAM).first(2)
    with pytest.raises(ValueError, match="holdout needs at least three modes"):
        diagnose(BEAM, few, holdout=1)
    with pytest.raises(ValueError, match="holdout"):
        diagnose(BEAM, measured(BEAM), holdout=5)


def test_the_library_is_a_net_of_frames():
    kb = effect_space()
    assert {f.get("family") for f in kb if f.get("family")} == {
        "boundary", "mass", "stiffness", "section theory"}
    assert kb["support_flexibility@right"].get("family") == "boundary"


def test_suite_truths_come_from_independent_physics():
    physics = {c.physics for c in cases()}
    assert physics == {"transfer", "continuum", "timoshenko"}
    assert {c.effect for c in cases()} >= {"support_flexibility", "added_mass",
                                           "shear_deformation", "axial_load",
                                           "local_stiffness_loss", "stiffness_scale", "none",
                                           "unexplained"}


@pytest.mark.slow
def test_blind_subset():
    with ThreadPoolExecutor(2) as pool:
        result = run_bench(n_cases=10, seed=3, executor=pool)
    assert result["accuracy"] >= 0.9, result["confusion"]
    assert result["localization_error_max"] is None or result["localization_error_max"] < 0.1
    assert result["median_shrink_heldout"] >= 0.7


def test_a_mass_with_rotary_inertia_starts_from_the_point_masss_fit_and_fits_no_worse():
    """rotary_mass extends added_mass (its position and mass, and a radius): it is fitted
    from added_mass's end point, not scanned, and contains it (a radius near zero), so it
    never fits the training modes worse; a tip mass with a 4 cm radius needs the radius."""
    from gap import EFFECTS
    from gap.diagnose import candidates, fit, localize, prepare
    from gap.effects import block_size

    truth = Beam(length=1.0, width=0.04, height=0.04, youngs_modulus=1.003 * 70e9,
                 density=2700.0).with_mass(0.83, 0.7, rotary_inertia=0.7 * 0.04**2)
    problem = prepare(BEAM, measured(truth), noise_freq=0.005, noise_shape=0.03,
                      pairs=False, library=[e for e in EFFECTS
                                            if e.name in ("added_mass", "rotary_mass")])
    found = localize(problem)
    fits = fit(problem, candidates(problem, found), found)
    point, rotary = fits.trained["added_mass"], fits.trained["rotary_mass"]
    assert rotary.train <= point.train * (1 + 1e-9)
    x, m, k = rotary.values
    assert x == pytest.approx(0.83, abs=0.05) and m == pytest.approx(0.7, rel=0.2)
    # the radius, fitted as a multiple of a steel block's size, is the truth's 4 cm
    assert k * block_size(m) == pytest.approx(0.04, rel=0.25)
    # and on every mode: the child's chi-square no worse than its parent's
    assert fits.full["rotary_mass"].chi2(problem.noise, problem.measured) <= \
        fits.full["added_mass"].chi2(problem.noise, problem.measured) * (1 + 1e-9)


def test_a_gram_has_no_radius_of_gyration_of_a_tenth_of_a_metre():
    # a body's radius of gyration is a fraction of its size: the rotary mass's is at most
    # 5 times a steel block's of its mass (free up to 0.1 L, it fitted a 3-D solid's own
    # shape error at its highest modes as 0.6 g at r = 117 mm on a control beam)
    from gap import EFFECTS
    from gap.effects import block_size

    rotary = next(e for e in EFFECTS if e.name == "rotary_mass")
    box = rotary.parameters_on(BEAM)
    for m in (6e-4, 0.1, 2.0):
        beam = rotary.apply(BEAM, [0.8, m, box[2].high])
        r = np.sqrt(beam.attachments[-1].rotary_inertia / m)
        assert r == pytest.approx(5 * (m / 7850) ** (1 / 3)) and r == 5 * block_size(m)
    assert 5 * block_size(6e-4) < 0.025  # 0.6 g: at most 21 mm


@pytest.mark.parametrize("n_modes", [5, pytest.param(20, marks=pytest.mark.slow)])
def test_the_nominals_own_exact_modes_are_no_gap(n_modes):
    # the nominal's modes by transfer matrices (exact), given to 0.02%: a fixed 30-element
    # mesh was 1% off at mode 20, far past that noise, and the diagnosis answered
    # unexplained (p = 6e-219); the mesh now follows the modes asked for
    nominal = Beam(1.2, 0.019, 0.0048, 69e9, 2710)
    x = np.linspace(0.0, 1.2, 9 if n_modes == 5 else 25)
    md = corrupt(transfer_modal_data(nominal, n_modes, x), 0.02, shape_percent=0.2, seed=2,
                 distribution="normal")
    d = diagnose(nominal, md, noise_freq=2e-4, noise_shape=2e-3, pairs=False)
    assert d.effect == "none", (d.effect, d.p_value)


def test_modes_that_equally_spaced_sensors_alias_are_paired_by_their_order():
    # sin(6 pi x/L) and sin(8 pi x/L) are one vector at 8 equally spaced sensors: MAC alone
    # paired measured mode 6 (a compressed pinned-pinned beam's) with the nominal's mode 8,
    # 77% off, and the answer became a pair with a 3.6e7 N/m "spring"
    nominal = Beam(1.0, 0.025, 0.008, 114e9, 4430.0, left="pinned", right="pinned")
    pcr = np.pi**2 * nominal.EI / nominal.length**2
    truth = Beam(1.0, 0.025, 0.008, 114e9 * 1.01, 4430.0 * 0.995, left="pinned",
                 right="pinned").with_axial_load(-0.3 * pcr)  # E and density off too
    md = corrupt(transfer_modal_data(truth, 6, np.linspace(0, 1.0, 8)), 0.3, shape_percent=2,
                 seed=3, distribution="normal")
    d = diagnose(nominal, md, noise_freq=0.003, noise_shape=0.02)
    assert [p["mode"] for p in d.where["per_mode"]] == [1, 2, 3, 4, 5, 6]
    assert max(abs(p["freq_error"]) for p in d.where["per_mode"][3:]) < 0.02  # own partners
    assert [6, 8] in d.where["aliased"]
    assert d.effect == "axial_load" and d.parameters["axial load (N, tension +)"] < 0
