"""ModalData, modal analysis, MAC / pairing / COMAC, the paper's noise, spring-mass systems."""

import numpy as np
import pytest

from models.modal import (
    ModalData,
    ModalDataError,
    comac,
    corrupt,
    mac,
    modal_analysis,
    pair_modes,
)
from models.spring_mass import appendix_space, chain_matrices, spring_mass_space


def sample():
    x = np.linspace(0, 1, 5)
    shapes = np.column_stack([np.sin(np.pi * x * j) + 0.01 for j in (1, 2, 3)])
    return ModalData([2.0, 8.0, 18.0], shapes, x, source="sample")


def test_modal_data_is_immutable_and_readable():
    md = sample()
    assert repr(md) == "ModalData(3 modes 2-18 Hz, 5 sensors at 0-1 m)"
    with pytest.raises(ValueError):
        md.frequencies_hz[0] = 1.0
    with pytest.raises(AttributeError):
        md.shapes = None
    assert md.first(2).n_modes == 2 and md.select([2, 0]).frequencies_hz.tolist() == [2.0, 18.0]
    assert repr(md.without_shapes()) == "ModalData(3 modes 2-18 Hz, frequencies only)"
    assert md.normalized().shapes.max(axis=0) == pytest.approx(np.ones(3))
    assert ModalData(**{k: v for k, v in md.to_dict().items() if k != "shapes"}) == \
        md.without_shapes()


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"frequencies_hz": []}, "no modes"),
    ({"frequencies_hz": [1.0, np.nan]}, "finite"),
    ({"frequencies_hz": [0.0, 2.0]}, "positive"),
    ({"frequencies_hz": [3.0, 2.0]}, "sorted"),
    ({"frequencies_hz": [1.0, 2.0], "shapes": [[1.0, 2.0, 3.0]]}, "shapes must be"),
    ({"frequencies_hz": [1.0], "shapes": [[np.inf]]}, "NaN or infinite"),
    ({"frequencies_hz": [1.0], "shapes": [[1.0], [2.0]], "positions": [0.0]}, "2 shape rows"),
    ({"frequencies_hz": [1.0], "damping_ratios": [-0.1]}, "damping"),
])
def test_bad_modal_data_names_the_problem(kwargs, message):
    with pytest.raises(ModalDataError, match=f"bad.json: .*{message}"):
        ModalData(**kwargs, source="bad.json")


def test_mac_pairing_and_comac():
    md = sample()
    m = mac(md.shapes, md.shapes)
    assert np.diag(m) == pytest.approx(np.ones(3))
    assert np.all(m <= 1 + 1e-12) and np.all(m >= 0)
    assert mac(md.shapes, -3 * md.shapes) == pytest.approx(m)  # scale and sign free
    swapped = md.shapes[:, [1, 0, 2]]
    assert [(i, j) for i, j, _ in pair_modes(swapped, md.shapes)] == [(0, 1), (1, 0), (2, 2)]
    assert comac(md.shapes, md.shapes) == pytest.approx(np.ones(5))
    bad = md.shapes.copy()
    bad[2] = bad[2, [1, 2, 0]]  # one sensor's channels mixed up between modes
    c = comac(md.shapes, bad)
    assert np.argmin(c) == 2 and c[2] < c.max()


def test_noise_is_seeded_bounded_and_scaled():
    md = sample()
    a, b = corrupt(md, 10, seed=3), corrupt(md, 10, seed=3)
    assert a == b and a != corrupt(md, 10, seed=4)
    rel = a.frequencies_hz / md.frequencies_hz - 1
    assert np.all(abs(rel) <= 0.1) and np.std(rel) > 0
    dev = abs(a.shapes - md.shapes) / abs(md.shapes).max(axis=0)
    assert np.all(dev <= 0.1 + 1e-12) and dev.max() > 0.02
    f = np.geomspace(1.0, 1e100, 300)  # far apart: noise cannot reorder them
    big = corrupt(ModalData(f), 10, seed=0, distribution="normal")
    assert np.std(big.frequencies_hz / f - 1) == pytest.approx(0.1, rel=0.2)


def test_modal_analysis_of_a_chain_matches_its_closed_form():
    for n in (1, 3, 8):
        K, M = chain_matrices(n, mass=2.0, stiffness=50.0)
        f, phi = modal_analysis(K, M)
        j = np.arange(1, n + 1)
        # fixed-free chain: omega_j = 2 sqrt(k/m) sin((2j - 1) pi / (2 (2n + 1)))
        exact = 2 * np.sqrt(50.0 / 2.0) * np.sin((2 * j - 1) * np.pi / (2 * (2 * n + 1)))
        assert 2 * np.pi * f == pytest.approx(exact, rel=1e-10)
        assert phi.T @ M @ phi == pytest.approx(np.eye(n), abs=1e-10)  # mass-normalised


def test_spring_mass_spaces_of_figs_2_3_5b_and_a1():
    kb = spring_mass_space()
    assert kb["one_spring_m4"].get("omega") ** 2 == pytest.approx(100.0 / 2.0)  # eq. (12)
    assert kb["two_springs"].get("omega") ** 2 == pytest.approx(200.0)
    a1 = appendix_space()
    w2 = {f.name: f.get("omega2") for f in a1 if f.name.count("_") >= 3}
    assert w2 == pytest.approx({"a1_one_spring_m1": 100.0, "a1_one_spring_m4": 50.0,
                                "a1_two_springs_m4": 100.0, "a1_two_springs_w150": 150.0})
    assert (a1["a1_one_spring"].get("sum_k"), a1["a1_two_springs"].get("sum_k")) == (100.0, 200.0)


def test_a_stiff_free_free_bars_rigid_modes_are_not_taken_for_elastic_ones():
    # 1 m of 4 cm square aluminium: round-off put its two rigid-body modes at 0.013 Hz,
    # above the 0.01 Hz floor, where they were two "equal modes" and the gap bench crashed
    from models.beam import Beam, assemble, fe_modal_data

    bar = Beam(length=1.0, width=0.04, height=0.04, youngs_modulus=70e9, density=2700.0,
               poisson_ratio=0.33, left="free", right="free").with_segment(
        0.1972193754884979, 0.28971741310490373, stiffness_factor=0.570882592139059)
    md = fe_modal_data(assemble(bar, 30), 4, [0.0, 0.5, 1.0])
    # the first free-free bending mode: (4.730^2 / 2 pi) sqrt(EI / m) / L^2 ~ 207 Hz
    # (Blevins, Formulas for Natural Frequency, Table 8-1), a little lower for the loss
    assert 180 < md.frequencies_hz[0] < 210


@pytest.mark.parametrize("case", ["heavy tip mass", "1000 m beam", "free-free, soft spring"])
def test_the_modal_analysis_keeps_every_elastic_mode_against_transfer_matrices(case):
    # the rigid-body modes are counted from the supports, not found by a threshold: a
    # tip mass of 234 beam masses (the mass Fig. 8 prints) put mode 1 at 1e-13 of the mesh's
    # largest eigenvalue and a round-off bound dropped it (11.84, 38.37, 80.05 Hz came out
    # as modes 1-3); a 1000 m beam's modes lie below 0.01 Hz and 28 of 30 were dropped
    from models.beam import Beam, assemble
    from models.space import PAPER_BEAM
    from models.transfer import transfer_frequencies

    paper = Beam(**PAPER_BEAM)
    beam, n_el, n = {
        "heavy tip mass": (paper.with_mass(paper.length, 234 * paper.mass), 120, 3),
        "1000 m beam": (Beam(1000.0, 0.05, 0.05, 70e9, 2700.0), 60, 30),
        "free-free, soft spring": (Beam(1.0, 0.02, 0.005, 70e9, 2700.0, left="free",
                                        right="free").with_spring(0.3, 50.0), 40, 5),
    }[case]
    f, phi = assemble(beam, n_el).modes(n)
    assert f.size == phi.shape[1] == n
    exact = transfer_frequencies(beam, min(n, 8))
    assert f[:exact.size] == pytest.approx(exact, rel=2e-4)  # FE error of mode 8 on 60
    assert np.all(np.diff(f) > 0)


@pytest.mark.parametrize("ends,n,n_el", [(("clamped", "free"), 5, 30),
                                         (("clamped", "free"), 20, 30),
                                         (("clamped", "clamped"), 6, 30),
                                         (("free", "free"), 8, 40)])
def test_the_elements_frequency_error_is_the_rule_mesh_sizes_follow(ends, n, n_el):
    # elements_for sizes meshes by the Hermite element's leading error (k h)^4 / 1440;
    # against transfer matrices it is that to within 2% at low k h and errs on the fine
    # side (overestimates) at mode 20 on 30 elements
    from models.beam import Beam, assemble, elements_for
    from models.transfer import transfer_frequencies

    beam = Beam(1.2, 0.019, 0.0048, 69e9, 2710).with_ends(*ends)
    exact = transfer_frequencies(beam, n)[-1]
    error = assemble(beam, n_el).modes(n)[0][-1] / exact - 1
    k = ((2 * np.pi * exact) ** 2 * beam.mass_per_length / beam.EI) ** 0.25
    rule = (k * beam.length / n_el) ** 4 / 1440
    assert 0 < error <= rule * 1.02 and error > 0.8 * rule
    mesh = elements_for(beam, n, at_least=1)
    assert assemble(beam, mesh).modes(n)[0][-1] / exact - 1 <= 1e-4  # within the floor
