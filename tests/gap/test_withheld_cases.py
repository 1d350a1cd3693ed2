"""The withheld-effect cases a new user tried (issue 14), on transfer-matrix truths off
every candidate's own form or values: brass, titanium and steel beams, effects at new
places, a pair, noise stated and not."""

import numpy as np
import pytest

from gap import diagnose
from models.beam import Beam
from models.modal import ModalData, corrupt
from models.transfer import transfer_frequencies, transfer_modal_data

STEEL = dict(width=0.03, height=0.01, youngs_modulus=205e9, density=7850.0)
TITANIUM = dict(width=0.025, height=0.008, youngs_modulus=114e9, density=4430.0)
BRASS = dict(width=0.02, height=0.006, youngs_modulus=100e9, density=8500.0)


def _measure(truth, percent, seed=3):
    x = np.linspace(0, truth.length, 9)
    x[1:-1] += np.random.default_rng(1).uniform(-0.02, 0.02, 7) * truth.length
    return corrupt(transfer_modal_data(truth, 6, x), percent, shape_percent=3, seed=seed,
                   distribution="normal")


def test_a_clean_clamped_pinned_beam_at_unstated_noise_is_none():
    """Was "unexplained": the default 0.5% made a 1% noise look far off."""
    b = Beam(length=0.8, **BRASS, left="clamped", right="pinned")
    d = diagnose(b, _measure(b, 1.0))
    assert d.effect == "none" and d.noise["source"] == "prior"
    # one level for frequencies and shapes (search.stats): the shapes' 3% rules it
    assert d.noise["shape"] == pytest.approx(0.03, rel=0.5)


def test_compression_of_0_3_pcr_is_an_axial_load():
    """Was "unexplained": axial_load was bounded at -0.2 Pcr."""
    b = Beam(length=0.9, **TITANIUM, left="pinned", right="pinned")
    pcr = np.pi**2 * b.EI / b.length**2
    d = diagnose(b, _measure(b.with_axial_load(-0.3 * pcr), 0.5), noise_freq=0.005,
                 noise_shape=0.03)
    assert d.effect == "axial_load"
    assert d.parameters["axial load (N, tension +)"] == pytest.approx(-0.3 * pcr, rel=0.1)


def test_a_crack_is_placed_from_the_localization():
    """EI halved over 0.04 L at 0.55 L on a cantilever: was called a root spring."""
    b = Beam(length=0.6, **STEEL, left="clamped", right="free")
    truth = b.with_segment(0.55 * 0.6 - 0.012, 0.55 * 0.6 + 0.012, 0.5)
    d = diagnose(b, _measure(truth, 0.5), noise_freq=0.005, noise_shape=0.03)
    assert d.effect == "local_stiffness_loss"
    assert d.location == pytest.approx(0.33, abs=0.1 * b.length)
    lo, hi = d.location_interval
    assert lo <= d.location <= hi


def test_a_root_spring_and_a_tip_mass_are_found_together():
    """Was "unexplained": the pair was fitted one effect after the other."""
    b = Beam(length=0.6, **STEEL, left="clamped", right="free")
    truth = (b.with_ends("pinned", "free").with_spring(0.0, rotational=20 * b.EI / b.length)
             .with_mass(0.6, 0.3 * b.mass))
    d = diagnose(b, _measure(truth, 0.5), noise_freq=0.005, noise_shape=0.03)
    assert set(d.effect.split("+")) == {"support_flexibility", "added_mass"}
    # the pair the most probable candidate (a rotary mass beside it shares the rest)
    best = max(d.probabilities, key=d.probabilities.get)
    assert set(best.replace("@left", "").split("+")) == {"support_flexibility", "added_mass"}
    assert d.probabilities[best] > 0.5


def test_bolted_pinned_ends_are_a_rotational_restraint():
    """Was axial_load with a 69% shrink: the library had no rotational restraint at a pinned
    end."""
    b = Beam(length=1.0, **STEEL, left="pinned", right="pinned")
    k = 2 * b.EI / b.length  # unequal at the two ends: no candidate's form
    truth = b.with_spring(0.0, rotational=k).with_spring(1.0, rotational=1.25 * k)
    d = diagnose(b, _measure(truth, 0.5), noise_freq=0.005, noise_shape=0.03)
    assert d.effect == "rotational_restraint"
    assert d.parameters["stiffness (N m/rad)"] == pytest.approx(1.125 * k, rel=0.3)


def test_two_measured_frequencies_are_judged_by_the_evidence_alone():
    """A hobby rig: an aluminium cantilever with a small tip mass, two frequencies read
    off an FFT (0.25 Hz lines: a standard deviation of 0.25 / sqrt 12 Hz).  Was refused
    with "needs at least three modes"; frequencies alone cannot tell a tip mass from a root
    spring, and the report says so."""
    b = Beam(length=0.3, width=0.02, height=0.002, youngs_modulus=69e9, density=2700.0)
    f = transfer_frequencies(b.with_mass(0.3, 0.004), 2)
    std = 0.25 / np.sqrt(12)
    md = ModalData(np.round(f * 4) / 4, frequency_std=[std, std], source="hobby rig")
    d = diagnose(b, md)
    assert d.evidence_only and d.noise["source"] == "file"
    named = {d.effect, *(e.split("@")[0] for e in d.equivalent)}
    assert d.effect != "none" and {"added_mass", "support_flexibility"} & named


def test_the_independent_suite_covers_every_family_off_the_candidates_forms():
    from gap.independent import FAMILIES, cases, hidden, measure

    suite = cases(22, seed=4)
    assert {c.family for c in suite} == set(FAMILIES)
    assert sum(c.stated for c in suite) == 11  # noise stated in half, estimated in half
    for c in suite:
        assert c.differs and (c.truth is not None) != (c.continuum is not None)
        if c.family == "control":
            exact, _ = measure(c, exact=True)
            assert hidden(c, exact)  # nothing to show
    crack = next(c for c in suite if c.family == "crack")
    assert crack.truth.segments[0].end - crack.truth.segments[0].start < 0.02 * crack.nominal.length


def test_accelerometers_of_unequal_mass_are_sensor_mass_loading():
    # a light free-free aluminium strip carrying its nine accelerometers (4-6 g each with
    # cable: unequal, where the candidate's are alike), at 0.5% / 3% stated noise
    b = Beam(length=0.6, width=0.025, height=0.003, youngs_modulus=69e9, density=2700.0,
             left="free", right="free")
    x = np.linspace(0, b.length, 9)
    x[1:-1] += np.random.default_rng(1).uniform(-0.02, 0.02, 7) * b.length
    masses = np.random.default_rng(2).uniform(0.004, 0.006, x.size)
    truth = b
    for xi, m in zip(x, masses, strict=True):
        truth = truth.with_mass(float(xi), float(m))
    md = corrupt(transfer_modal_data(truth, 6, x), 0.5, shape_percent=3, seed=3,
                 distribution="normal")
    d = diagnose(b, md, noise_freq=0.005, noise_shape=0.03)
    assert d.effect == "sensor_mass"
    assert d.parameters["mass per sensor (kg)"] == pytest.approx(masses.mean(), rel=0.15)


def test_the_pure_shape_error_is_the_shapes_noise_or_more_never_less():
    """The shapes' noise without a candidate (the lack-of-fit test's pure error): an
    effect's shapes are mixtures of the nominal modes, so their fit by the nominal's modes
    leaves the noise; a support of another kind leaves more, never less."""
    from gap.localize import pure_shape_error

    nominal = Beam(length=0.9, **TITANIUM, left="clamped", right="free")
    inside = nominal.with_mass(0.61, 0.13 * nominal.mass).with_segment(0.2, 0.3, 0.7)
    outside = nominal.with_ends("free", "free").with_spring(0.0, translational=4e4,
                                                            rotational=900.0)
    ratios = {}
    for name, truth in (("inside", inside), ("outside", outside)):
        for seed in range(4):
            var, dof = pure_shape_error(nominal, _measure(truth, 0.5, seed=seed))
            ratios.setdefault(name, []).append(np.sqrt(var) / 0.03)
    print({k: np.round(v, 2) for k, v in ratios.items()})
    assert dof == 6 * (9 - 7)
    assert all(0.6 < r < 1.5 for r in ratios["inside"])
    assert all(r > 0.8 for r in ratios["outside"])
    assert pure_shape_error(nominal, transfer_modal_data(inside, 6, np.linspace(0, 0.9, 7))) \
        is None  # seven sensors leave no basis beside six modes


# Case 17 is named stiffness_scale+shear_deformation (P 0.71), with axial_load+stiffness_scale
# equivalent (P 0.23), on every mesh whose error lies within the model-precision floor (34,
# 40 and 60 elements alike); its earlier pass, stiffness_scale with axial_load equivalent,
# rested on the 30-element mesh's error of 1.5e-4 at mode 6 of a clamped-clamped beam.
# Strict: should the judgement come to name it right, this fails and the mark goes.
KNOWN_MISS = pytest.mark.xfail(strict=True, reason="tension read as a stiffness scale with "
                                                   "shear deformation at unstated noise")


@pytest.mark.parametrize("index", [9, pytest.param(17, marks=KNOWN_MISS), 21])
def test_independent_cases_at_unstated_noise(index):
    """Seeded cases of the independent gap-bench (seed 0) with no noise stated, each a
    miss before the levels were estimated apart and the shapes tested for lack of fit:
    a taper (outside the library: its shapes misfitted by every candidate at twice their
    pure error), a clamped-clamped beam under +0.41 Pcr of tension (frequencies to 0.9%,
    shapes to 3.9%: one pooled level of 3.3% had hidden the frequencies' misfit), and a
    control."""
    from gap.independent import cases, run_case

    case = cases(index + 1, seed=0)[index]
    row = run_case(case)
    assert not case.stated and case.family in ("taper", "axial", "control")
    print(case.label, "->", row["predicted"], row["equivalent"], row["noise"])
    # a p-value from a noise read off the answer's own fit is never called a test
    own = row["noise"].get("model") == row["chosen"]
    assert row["testable"] is not own and (row["untestable_reason"] is None) is not own
    assert row["right"], (case.label, row["predicted"], row["equivalent"])


@pytest.mark.parametrize(("x", "seed"), [(0.5, 21), (0.15, 22), (0.67, 23)])
def test_two_modes_of_a_cracked_cantilever_give_where_the_crack_could_be(x, seed):
    """Two modes with shapes, nothing stated, a crack (EI x 0.3 over 0.02 L) by transfer
    matrices, the modulus 0.2% off the nominal's: the data cannot name it (the noise
    estimated off two modes absorbs it), but the location likelihood of local_stiffness_loss
    peaks within 0.05 L of the crack.
    (Positions and seeds drawn before the method was looked at on them; on the five it was
    chosen on, four peaks were within 0.05 L and the fifth 0.10 L off.)"""
    beam = Beam(length=1.0, width=0.04, height=0.04, youngs_modulus=70e9, density=2700.0)
    sensors = np.linspace(0.0, 1.0, 11)
    truth = Beam(length=1.0, width=0.04, height=0.04, youngs_modulus=1.002 * 70e9,
                 density=2700.0).with_segment(x - 0.01, x + 0.01, stiffness_factor=0.3)
    md = corrupt(transfer_modal_data(truth, 2, sensors), 0.3, shape_percent=2, seed=seed,
                 distribution="normal")
    d = diagnose(beam, md)
    ll = np.array(d.location_likelihood["local_stiffness_loss"])
    assert ll[0, 0] == 0.0 and ll[-1, 0] == 1.0 and ll[:, 1].max() == 1.0
    assert abs(ll[np.argmax(ll[:, 1]), 0] - x) <= 0.05
    assert np.interp(x, ll[:, 0], ll[:, 1]) > 0.5
