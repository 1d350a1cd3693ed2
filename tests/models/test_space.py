"""The beam model space of Fig. 7 as frames, Fig. 8 reproduced, and the heuristics."""

import numpy as np
import pytest

from models.beam import Beam, assemble, fe_modal_data
from models.exact import exact_modal_data
from models.modal import corrupt
from models.space import FIG8, PAPER_BEAM, SENSOR_FRACTIONS, beam_space, fit_tip_mass_alpha


@pytest.fixture(scope="module")
def space():
    return beam_space()


def test_fig8_first_frequencies_and_cantilever_mode(space):
    for name in ("cantilever", "supported", "clamped_supported"):
        f1 = space[name].get("response").frequencies_hz[0]
        assert f1 == pytest.approx(FIG8[name], rel=0.01), name  # the paper's Fig. 8
    shape = space["cantilever"].get("response").shapes[:, 0]
    assert shape == pytest.approx(FIG8["cantilever_shape"], abs=0.002)


def test_paper_beam_in_si():
    assert PAPER_BEAM["length"] == pytest.approx(1.20015)  # 47.25 in
    assert PAPER_BEAM["width"] == pytest.approx(0.01905)  # 0.75 in
    assert PAPER_BEAM["height"] == pytest.approx(0.0047625)  # 0.1875 in


def test_responses_are_demons_memoized_per_model():
    kb = beam_space()
    cant, tip = kb["cantilever"], kb["cantilever_tip_mass"]
    f_cant = cant.get("response").frequencies_hz[0]
    assert tip.get("response").frequencies_hz[0] < f_cant  # never the parent's cache
    assert cant.explain("response").cache_hit
    assert tip.explain("response").cache_hit  # memoized in the tip-mass model itself
    kb["structure"].put("youngs_modulus", 4 * PAPER_BEAM["youngs_modulus"])
    assert cant.get("response").frequencies_hz[0] == pytest.approx(2 * f_cant)  # sqrt(E)
    assert kb["supported_added_mass"].get("response").source.startswith(
        "supported_added_mass (FE")  # no closed form for an interior mass
    M, K = cant.send("fe_model", n_elements=5)
    assert M.shape == K.shape == (10, 10) and np.allclose(K, K.T)


def test_clspring_lies_outside_the_space_between_its_neighbours(space):
    cls = space["clamped_spring_supported"]
    assert cls.get("in_space") is False
    assert all(space[n].get("in_space") for n in ("cantilever", "supported"))
    f = cls.get("response").frequencies_hz[0]
    assert space["cantilever"].get("response").frequencies_hz[0] < f < \
        space["clamped_supported"].get("response").frequencies_hz[0]


def test_eq61_alpha_fit():
    alpha, misfit = fit_tip_mass_alpha(Beam(**PAPER_BEAM))
    # between Rayleigh's one-term value 33/140 = 0.2357 and the small-mass limit
    # 3 / 1.8751^4 = 0.2427 ... up to the spread of the fit over M/m in 0.05..1
    assert 0.23 < alpha < 0.25 and misfit < 0.02


@pytest.mark.parametrize("mass", [0.03, 0.1, 0.25])
def test_tip_mass_heuristic_on_exact_noisy_data(space, mass):
    truth = Beam(**PAPER_BEAM).with_mass(PAPER_BEAM["length"], mass)
    x = np.asarray(SENSOR_FRACTIONS) * truth.length
    measured = corrupt(exact_modal_data(truth, 5, x), 0.5, seed=1)  # closed form + noise
    estimate, where = space["cantilever_tip_mass"].send("estimate_mass", measured)
    assert estimate == pytest.approx(mass, rel=0.1) and where == truth.length


@pytest.mark.parametrize(("fraction", "mass"), [(0.3, 0.1), (0.62, 0.15), (0.8, 0.1)])
def test_supported_mass_location_heuristic(space, fraction, mass):
    # "measured": a 200-element Timoshenko model with 1% noise, not the 40-element EB
    # FE the heuristic searches with
    L = PAPER_BEAM["length"]
    truth = Beam(**PAPER_BEAM, left="pinned", right="pinned").with_mass(fraction * L, mass)
    x = np.asarray(SENSOR_FRACTIONS) * L
    measured = corrupt(fe_modal_data(assemble(truth, 200, theory="timoshenko"), 5, x), 1,
                       seed=2)
    est_mass, est_x = space["supported_added_mass"].send("estimate_mass", measured)
    assert est_x == pytest.approx(fraction * L, abs=0.08 * L)
    assert est_mass == pytest.approx(mass, rel=0.25)
