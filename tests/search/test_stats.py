"""The statistical judgement (search/stats.py) on independent truths: exact transfer
matrices, parameters drawn off the prototypes' values, normal noise."""

import json
from dataclasses import replace

import numpy as np
import pytest

from models.modal import ModalData, corrupt
from models.space import beam_space
from models.transfer import transfer_modal_data
from search.noise import lack_of_fit
from search.stats import Candidate, Fitted, Noise, fit, judge, noise_of, residuals
from tvsid.idbench import cases, measure, run_study
from tvsid.modelid import StatisticalObjective, identify_model

KB = beam_space()


def _case(structure, rng, n_modes=5, sensors=8):
    """A truth of ``structure``'s form, off its prototype's values."""
    proto = KB[structure].get("beam").bare()
    b = proto.with_ends(KB[structure].get("left"), KB[structure].get("right"))
    from dataclasses import replace

    b = replace(b, youngs_modulus=b.youngs_modulus * (1 + rng.uniform(-3e-3, 3e-3)))
    if structure == "cantilever_tip_mass":
        b = b.with_mass(b.length, rng.uniform(0.05, 0.5) * b.mass)
    elif structure == "supported_added_mass":
        b = b.with_mass(rng.uniform(0.05, 0.95) * b.length, rng.uniform(0.05, 0.5) * b.mass)
    x = np.linspace(0, b.length, sensors)
    return transfer_modal_data(b, n_modes, x)


@pytest.mark.parametrize("level", [0.005, 0.02, 0.05])
def test_the_estimated_noise_is_within_a_factor_1_5_of_the_truth(level):
    rng = np.random.default_rng(int(level * 1000))
    ratios = []
    for k, structure in enumerate(["cantilever", "supported_added_mass", "clamped_supported",
                                   "cantilever_tip_mass", "supported"]):
        exact = _case(structure, rng, n_modes=4 + k % 3)
        measured = corrupt(exact, 100 * level, seed=k, distribution="normal")
        out = identify_model(measured, kb=KB)
        # the right model, or one the data cannot tell from it (a 0.7% mass is)
        assert out.noise["source"] == "prior" and structure in (out.model, *out.equivalent)
        ratios.append(out.noise["freq"] / level)
    print(f"estimated / true noise at {100 * level:g}%: {np.round(ratios, 2)}")
    assert all(1 / 1.5 <= r <= 1.5 for r in ratios), ratios


def test_a_child_never_fits_worse_than_the_parent_it_contains():
    """Property: the mass child (mass -> 0 is its parent) scores a chi2 no worse than the
    parent on the same data, over random truths of every form; vacuous examples (the
    child's fit ends at mass 0, equal to the parent) are counted and stay a minority."""
    rng = np.random.default_rng(11)
    pairs = [("cantilever", "cantilever_tip_mass"), ("supported", "supported_added_mass")]
    examples, vacuous = 0, 0
    for trial in range(24):
        structure = ["cantilever", "cantilever_tip_mass", "supported", "supported_added_mass",
                     "clamped_supported", "cantilever"][trial % 6]
        exact = _case(structure, rng, n_modes=int(rng.integers(3, 7)))
        measured = corrupt(exact, rng.uniform(1, 10), seed=trial, distribution="normal")
        noise = noise_of(measured, 0.03, 0.03)
        J = StatisticalObjective(KB, measured, noise)
        for parent, child in pairs:
            p, c = J.fit(KB[parent]), J.fit(KB[child])
            examples += 1
            assert c.chi2(noise, measured) <= p.chi2(noise, measured) * (1 + 1e-12), (
                trial, parent, c.values)
            vacuous += c.values["added_mass"] == 0.0
    print(f"{examples} examples, {vacuous} vacuous (the child's fit at the parent)")
    assert vacuous < examples / 3


def test_p_values_of_the_true_form_are_uniform_under_the_stated_noise():
    """With the noise stated as it is, the true form's p-value is uniform: few below 0.05
    (the dof count and the shape scale nuisance are right; a wrong count skews it)."""
    rng = np.random.default_rng(5)
    p = []
    for trial in range(40):
        exact = _case("supported", rng, n_modes=int(rng.integers(3, 7)))
        measured = corrupt(exact, 3.0, seed=trial, distribution="normal")
        noise = noise_of(measured, 0.03, 0.03)
        f = StatisticalObjective(KB, measured, noise).fit(KB["supported"])
        p.append(judge([f], measured, noise)["supported"].p_value)
    p = np.asarray(p)
    print(f"p < 0.05 in {np.mean(p < 0.05):.0%}, median p {np.median(p):.2f}")
    assert np.mean(p < 0.05) <= 0.15 and 0.3 < np.median(p) < 0.7


def test_noise_comes_from_the_file_then_the_statement_then_the_data():
    md = ModalData([2.0, 12.0], frequency_std=[0.02, 0.06], shape_std=None)
    n = noise_of(md, 0.5, 0.5)
    assert n.source == "file" and n.freq_hz == (0.02, 0.06) and n.freq == pytest.approx(0.0075)
    assert noise_of(ModalData([2.0]), 0.01).source == "stated"
    assert not noise_of(ModalData([2.0])).known(ModalData([2.0]))


def test_residuals_are_relative_and_scale_free():
    exact = _case("cantilever", np.random.default_rng(0))
    e_f, e_s = residuals(exact, exact)
    assert np.allclose(e_f, 0) and np.allclose(e_s, 0)
    scaled = ModalData(exact.frequencies_hz * 1.01, -3 * exact.shapes, exact.positions)
    e_f, e_s = residuals(exact, scaled)
    assert np.allclose(e_f, 0.01) and np.allclose(e_s, 0, atol=1e-12)  # sign and scale free


def test_a_fit_reports_standard_errors_that_cover_the_truth():
    """The tip mass's standard error: the truth within 3 sigma in 9 of 10 seeds or more."""
    covered = 0
    for seed in range(10):
        rng = np.random.default_rng(100 + seed)
        b = KB["cantilever"].get("beam").bare()
        m = rng.uniform(0.1, 0.4) * b.mass
        exact = transfer_modal_data(b.with_mass(b.length, m), 5, np.linspace(0, b.length, 8))
        measured = corrupt(exact, 2, seed=seed, distribution="normal")
        noise = Noise(0.02, 0.02, "stated")
        f = StatisticalObjective(KB, measured, noise).fit(KB["cantilever_tip_mass"])
        s = f.std(noise, measured)["added_mass"]
        covered += abs(f.values["added_mass"] - m) <= 3 * s
    assert covered >= 9


def test_a_fit_without_parameters_is_one_call():
    exact = _case("supported", np.random.default_rng(1))
    f = fit(Candidate("x", (), lambda v: exact), exact, Noise(0.01, 0.01, "stated"))
    assert f.evaluations == 1 and f.k == 0 and f.dof == exact.n_modes * exact.shapes.shape[0]


def test_the_identification_study_subset_is_right_and_calibrated(capsys):
    """A seeded subset of ``tvsid id-bench`` (the full 200-case run is quoted in the issue
    note): right in at least 90%, and the answers given probability >= 0.9 right in at
    least 90%.  Prints the reliability table."""
    from tvsid.idbench import format_study

    result = run_study(36, seed=7)
    print(format_study(result))
    assert result["right"] >= 0.9
    assert result["confident"] >= 10 and result["confident_right"] >= 0.9
    json.dumps({k: v for k, v in result.items() if k != "rows"})  # JSON-clean
    # no p-value from a noise read off the same fit is reported as a test -- unless the
    # fit is rejected even at the prior's noisiest level (the prior, not the fit, then
    # sets the noise that rejects it), or its shapes were tested against their pure
    # error (sensors enough for a basis beside the modes)
    own = [r for r in result["rows"] if r["noise_used"]["source"] == "prior"
           and r["noise_used"]["model"] == r["model"]]
    untested = [r for r in own if not r["testable"]]
    assert own and all("own residual" in r["untestable_reason"] for r in untested)
    assert len(untested) < len(own)  # the pure error tests most of them
    assert all(r["testable"] for r in result["rows"] if r["stated"])


def test_the_study_cases_are_off_the_prototypes():
    for c in cases(30, seed=3):
        exact, _ = measure(c)
        proto = KB[c.structure].get("beam")
        assert c.truth.youngs_modulus != proto.youngs_modulus
        if c.mass is not None:
            assert c.mass != KB[c.structure].get("added_mass")


def _shaped(rng, rms, size):
    """Residuals of exactly ``rms``, drawn."""
    e = rng.standard_normal(size)
    return e * rms / np.sqrt(np.mean(e * e))


def _synthetic(rng, n=6, m=10):
    shapes = rng.uniform(0.2, 1.0, (m, n)) * rng.choice([-1, 1], (m, n))
    return ModalData(np.arange(1, n + 1) * 10.0, shapes, np.linspace(0, 1, m))


def _fit_of(rng, name, k, rms_f, rms_s, n=6, m=10):
    return Fitted(name, {f"p{i}": 1.0 for i in range(k)}, _shaped(rng, rms_f, n),
               _shaped(rng, rms_s, (m, n)), rng.standard_normal((n + n * m, k)))


def test_frequencies_more_precise_than_shapes_get_their_own_level():
    # frequencies measured to 0.8%, shapes to 3.5%: the right candidate fits both, a pair
    # fits the 60 shape entries a little closer and the 6 frequencies three times worse.
    # The smallest pooled variance is the pair's, whose one level (3.2%) would hide a
    # frequency misfit; each level apart, the right one is read off.
    rng = np.random.default_rng(7)
    measured = _synthetic(rng)
    right = _fit_of(rng, "right", 1, 0.008, 0.035)
    pair = _fit_of(rng, "pair", 2, 0.024, 0.033)
    nominal = _fit_of(rng, "none", 0, 0.03, 0.035)
    got = judge([nominal, right, pair], measured, Noise(None, None, "prior"))
    assert got.noise.model == "right" and got.noise.freq != got.noise.shape
    assert 0.006 < got.noise.freq < 0.011 and 0.03 < got.noise.shape < 0.045
    assert got["none"].p_value < 0.01 and got.best == "right"
    # one level will do when both are alike: no split
    rng = np.random.default_rng(8)
    measured = _synthetic(rng)
    alike = judge([_fit_of(rng, "a", 1, 0.03, 0.03), _fit_of(rng, "b", 1, 0.031, 0.032)],
                  measured, Noise(None, None, "prior"))
    assert alike.noise.freq == alike.noise.shape


def test_the_lack_of_fit_test_rejects_shapes_rougher_than_their_pure_error():
    rng = np.random.default_rng(3)
    measured = _synthetic(rng)
    noise = Noise(0.01, 0.037, "prior")
    pure = (0.037**2, 20)
    misfit = _fit_of(rng, "taper", 3, 0.01, 0.074)  # every candidate of a taper: twice
    fits = _fit_of(rng, "right", 3, 0.01, 0.037)
    assert lack_of_fit(misfit, noise, measured, pure) < 0.01
    assert lack_of_fit(fits, noise, measured, pure) > 0.1
    assert lack_of_fit(fits, noise, measured, None) == 1.0


def test_truths_outside_the_space_are_not_called_exact():
    """A seeded subset of ``tvsid id-bench --suite outside`` (the 40-case run is quoted in
    the issue note): one truth of each kind outside the space (a tip spring, a crack, an
    intermediate elastic support, a tip mass with rotary inertia), 3-4 modes, 1-5% noise,
    not stated; at least three of the four are not called exact (a method that absorbs
    the misfit into the noise calls them all exact: the crack of this seed, EI x 0.29 over
    0.04 L under 3% noise, is one the four modes cannot tell), and the JSON says why
    where it is no test."""
    from tvsid.idbench import format_outside, run_outside

    result = run_outside(4, seed=11)
    print(format_outside(result))
    assert result["not_exact"] >= 0.75
    for r in result["rows"]:
        assert r["testable"] or r["untestable_reason"]
        if r["effect"] not in (None, "none", "unexplained"):  # an effect named: outside
            assert r["outside_space"] and r["exact"] is False


def test_the_shapes_pure_error_tests_the_answer_the_noise_was_read_off():
    """Unstated noise, a tip-mass cantilever at 9 sensors: the level is read off the
    answer's own residual, but its shapes are tested against their pure error (their
    residual from the span of free-free modes, which no model of the space controls), so
    its p-value is a test.  At 5 sensors for 4 modes no such basis is left: no test."""
    from tvsid.modelid import identify_model

    rng = np.random.default_rng(21)
    truth = KB["cantilever_tip_mass"].get("beam").bare()
    truth = replace(truth, youngs_modulus=1.002 * truth.youngs_modulus).with_ends(
        "clamped", "free").with_mass(truth.length, 0.3 * truth.mass)
    for sensors, testable in ((9, True), (5, False)):
        x = np.linspace(0.0, truth.length, sensors)
        md = corrupt(transfer_modal_data(truth, 4, x), 2.0, seed=int(rng.integers(1000)),
                     distribution="normal")
        out = identify_model(md, kb=beam_space())
        assert out.model == "cantilever_tip_mass" and out.noise["model"] == out.model
        assert out.testable is testable, out.untestable_reason
        if testable:
            assert out.p_value >= 0.01
