"""Each step of the gap diagnosis on its own (gap/diagnose.py reads them top-down).

The measurement: a cantilever with a tip mass of 0.23 beam masses at 0.97 L, its modulus
and density off the nominal's (+0.3%, -0.2%: within the noise), by exact transfer matrices
at 11 sensors with 0.5% / 3% noise."""

from dataclasses import replace

import numpy as np
import pytest

from gap import EFFECTS
from gap.diagnose import (
    DiagnosisError,
    GapJudgement,
    candidates,
    fit,
    judge,
    localize,
    prepare,
    report,
    select,
)
from models.beam import Beam
from models.cache import ModelCache
from models.modal import ModalData, corrupt
from models.transfer import transfer_modal_data
from search.stats import Fitted, Noise
from search.stats import judge as judge_fits

BEAM = Beam(length=1.0, width=0.04, height=0.04, youngs_modulus=70e9, density=2700.0)
X = np.linspace(0.0, 1.0, 11)
TRUTH = replace(BEAM, youngs_modulus=1.003 * BEAM.youngs_modulus,
               density=0.998 * BEAM.density).with_mass(0.97, 0.23 * BEAM.mass)
MEASURED = corrupt(transfer_modal_data(TRUTH, 6, X), 0.5, shape_percent=3, seed=4)
LIBRARY = tuple(e for e in EFFECTS if e.name in ("added_mass", "support_flexibility",
                                                 "stiffness_scale", "rotational_restraint",
                                                 "sensor_mass"))


@pytest.fixture(scope="module")
def steps():
    problem = prepare(BEAM, MEASURED, noise_freq=0.005, noise_shape=0.03, library=LIBRARY)
    found = localize(problem)
    effects = candidates(problem, found)
    fits = fit(problem, effects, found)
    judged = judge(problem, fits)
    return problem, found, effects, fits, judged


def test_prepare_splits_the_modes_and_checks_the_inputs():
    p = prepare(BEAM, MEASURED, noise_freq=0.005, noise_shape=0.03, library=LIBRARY)
    assert (p.train, p.held) == ((0, 1, 2, 3), (4, 5)) and p.n_model == 8
    assert p.n_elements >= 30 and p.noise.source == "stated" and p.pure is None
    assert isinstance(p.cache, ModelCache)
    with pytest.raises(DiagnosisError, match="unknown effects"):
        prepare(BEAM, MEASURED, effects=["crack"], library=LIBRARY)
    with pytest.raises(DiagnosisError, match="noise_freq must be a positive"):
        prepare(BEAM, MEASURED, noise_freq=-0.01, library=LIBRARY)
    assert prepare(BEAM, MEASURED, library=LIBRARY).pure is not None  # noise to estimate


def test_localize_finds_the_misfit_near_the_tip(steps):
    problem, found, *_ = steps
    assert found.before[0] > 2 and found.before[1] > 2  # noise units, both mode groups
    assert found.where["modes"] and found.seeds
    assert found.seeds[0] == pytest.approx(0.97, abs=0.15)
    # the localization's mesh is the diagnosis's (n_elements reaches it)
    x, profile, _ = found.profile
    assert len(x) == len(profile)


def test_candidates_are_the_effects_that_apply_here(steps):
    problem, found, effects, *_ = steps
    labels = {e.label for e in effects}
    assert "rotational_restraint@left" not in labels  # a clamped end is not pinned
    assert {"added_mass", "stiffness_scale", "sensor_mass"} <= labels
    no_sensors = prepare(BEAM, ModalData(MEASURED.frequencies_hz[:2]), library=LIBRARY)
    assert "sensor_mass" not in {e.label for e in candidates(no_sensors, localize(no_sensors))}


def test_fit_trains_every_candidate_and_leaves_pairs_out_when_one_passes(steps):
    problem, found, effects, fits, _ = steps
    assert set(fits.trained) == {e.label for e in effects}
    assert set(fits.full) == set(fits.trained) | {"none"}
    t = fits.trained["added_mass"]
    assert t.values[0] == pytest.approx(0.97, abs=0.05)
    assert t.heldout < found.before[1] / 3  # it predicts the modes it was not fitted to
    assert not [n for n in fits.trained if "+" in n]


def test_judge_passes_the_right_effect_and_fails_the_nominal(steps):
    *_, judged = steps
    assert "added_mass" in judged.passing and "none" not in judged.passing
    assert judged.judgement["none"].p_value < 1e-6


def test_select_names_the_effect_and_its_equivalents(steps):
    *_, judged = steps
    v = select(judged)
    assert (v.chosen, v.effect, v.explained) == ("added_mass", "added_mass", True)
    assert v.chosen not in v.equivalent


def test_select_of_none_and_of_unexplained():
    md = MEASURED.without_shapes()
    noise = Noise(0.01, None, "stated")
    e = np.zeros(md.n_modes)

    def fitted(name, chi2, k):
        return Fitted(name, {f"p{i}": 1.0 for i in range(k)}, e + np.sqrt(chi2 / md.n_modes)
                      * 0.01, None, np.zeros((md.n_modes, k)))

    j = judge_fits([fitted("none", 5, 0), fitted("added_mass", 4, 2)], md, noise)
    assert select(GapJudgement(j, ("none", "added_mass"))).effect == "none"
    j = judge_fits([fitted("none", 500, 0), fitted("a", 300, 1), fitted("b", 200, 1)], md,
                   noise)
    v = select(GapJudgement(j, ()))
    assert (v.chosen, v.effect, v.equivalent) == ("b", "unexplained", [])


def test_report_gives_the_effect_where_it_acts_and_how_far_the_gap_shrinks(steps):
    problem, found, _, fits, judged = steps
    d = report(problem, found, fits, select(judged))
    assert d.effect == "added_mass" and d.location == pytest.approx(0.97, abs=0.05)
    assert d.parameters["mass (kg)"] == pytest.approx(0.23 * BEAM.mass, rel=0.15)
    assert d.shrink_heldout > 0.6 and d.beam is not None
    assert d.ranking[0]["probability"] >= d.ranking[-1]["probability"]
    assert d.location_likelihood == {}  # six modes with shapes: the fit places it
    lo, hi = d.location_interval
    assert lo < 0.97 < hi or hi == pytest.approx(1.0)
