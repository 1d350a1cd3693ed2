"""Closed forms against published roots, and the finite elements converging to them."""

import math

import numpy as np
import pytest

from models.beam import Beam, assemble, fe_modal_data
from models.exact import (
    axially_loaded_pinned_frequencies,
    classical_roots,
    exact_modal_data,
    frequencies,
    timoshenko_pinned_frequencies,
    tip_mass_equation,
)
from models.modal import mac

# beta L of the first five elastic modes, from R. D. Blevins, "Formulas for Natural
# Frequency and Mode Shape" (1979), Table 8-1 (sliding = "guided")
BLEVINS = {
    ("clamped", "free"): [1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839],
    ("clamped", "clamped"): [4.73004074, 7.85320462, 10.9956078, 14.1371655, 17.2787597],
    ("free", "free"): [4.73004074, 7.85320462, 10.9956078, 14.1371655, 17.2787597],
    ("pinned", "pinned"): [math.pi * n for n in range(1, 6)],
    ("clamped", "pinned"): [3.92660231, 7.06858275, 10.21017612, 13.35176878, 16.49336143],
    ("free", "pinned"): [3.92660231, 7.06858275, 10.21017612, 13.35176878, 16.49336143],
    ("clamped", "sliding"): [2.36502037, 5.49780392, 8.63937983, 11.78097245, 14.92256510],
    ("free", "sliding"): [2.36502037, 5.49780392, 8.63937983, 11.78097245, 14.92256510],
    ("sliding", "pinned"): [math.pi * (n - 0.5) for n in range(1, 6)],
    ("sliding", "sliding"): [math.pi * n for n in range(1, 6)],
}


def beta_l(beam, f_hz):
    return np.sqrt(2 * np.pi * np.asarray(f_hz) / math.sqrt(beam.EI / beam.mass_per_length)) \
        * math.sqrt(beam.length)


@pytest.mark.parametrize(("left", "right"), sorted(BLEVINS))
def test_frequency_equation_roots_match_blevins(strip, left, right):
    b = strip.with_ends(left, right)
    assert beta_l(b, frequencies(b, 5)) * math.sqrt(b.length) == pytest.approx(
        BLEVINS[left, right], rel=1e-7)
    assert classical_roots(left, right) == pytest.approx(BLEVINS[left, right], rel=1e-8)
    # the same pair the other way round has the same spectrum
    assert frequencies(strip.with_ends(right, left), 5) == pytest.approx(frequencies(b, 5))


@pytest.mark.parametrize("a", [0.05, 0.3, 1.0, 5.0])
def test_tip_mass_determinant_solves_the_textbook_equation(strip, a):
    b = strip.with_mass(strip.length, a * strip.mass)
    for bl in beta_l(b, frequencies(b, 5)):
        # residual relative to the size of the terms of the equation
        assert abs(tip_mass_equation(bl, a)) < 1e-8 * math.cosh(bl) * (1 + a * bl)


def test_tip_mass_and_root_spring_duality(strip):
    # cantilever with tip-mass ratio a = M/(mL) and pinned-free beam with a root rotational
    # spring K = k_r L / EI = 1/a: the same Euler-Bernoulli spectrum (a classical duality)
    for a in (0.1, 0.5, 2.0):
        tip = strip.with_mass(strip.length, a * strip.mass)
        root = strip.with_ends("pinned", "free").with_spring(
            0.0, rotational=strip.EI / strip.length / a)
        assert frequencies(tip, 5) == pytest.approx(frequencies(root, 5), rel=1e-9)


@pytest.mark.parametrize("load", [-100.0, 200.0, 2000.0])  # buckling: -144 N
def test_axial_load_on_pinned_beam_matches_the_formula(strip, load):
    b = strip.with_ends("pinned", "pinned").with_axial_load(load)
    assert frequencies(b, 5) == pytest.approx(axially_loaded_pinned_frequencies(b, 5), rel=1e-9)


def _cases(strip):
    out = {f"{a}-{b}": strip.with_ends(a, b) for a, b in BLEVINS}
    out["tip mass"] = strip.with_mass(strip.length, 0.4 * strip.mass, rotary_inertia=1e-5)
    out["end springs"] = strip.with_ends("free", "free").with_spring(
        0.0, translational=5e3, rotational=40.0).with_spring(strip.length, translational=800.0)
    out["axial load"] = strip.with_ends("pinned", "pinned").with_axial_load(300.0)
    return out


MESH = 40  # elements: the stated mesh of the 0.1% check


@pytest.mark.parametrize("case", list(_cases(Beam(1, 1, 1, 1, 1))))
def test_fe_converges_to_the_closed_form(strip, case):
    b = _cases(strip)[case]
    exact = frequencies(b, 5)
    fe = assemble(b, MESH)
    assert fe.modes(5)[0] == pytest.approx(exact, rel=1e-3)
    # the rate: Hermite cubic elements converge as h^4 in frequency
    errors = []
    for n in (8, 16, 32):
        m = assemble(b, n)
        errors.append(abs(m.modes(3)[0][2] / exact[2] - 1))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((rates > 3.5) & (rates < 4.5)), rates


def test_fe_mode_shapes_match_the_closed_form(strip):
    b = strip.with_mass(strip.length, 0.2 * strip.mass)
    x = np.linspace(0, b.length, 13)
    exact = exact_modal_data(b, 5, x)
    fe = fe_modal_data(assemble(b, 40), 5, x)
    assert np.diag(mac(exact.shapes, fe.shapes)) == pytest.approx(np.ones(5), abs=1e-6)
    assert exact.shapes[-1] == pytest.approx(fe.shapes[-1], abs=1e-4)


def test_lumped_mass_converges_too(strip):
    b = strip.with_ends("pinned", "pinned")
    fe = assemble(b, 200, lumped=True)
    assert fe.modes(5)[0] == pytest.approx(frequencies(b, 5), rel=1e-3)


def test_timoshenko_element_converges_to_the_timoshenko_solution():
    deep = Beam(length=1.0, width=0.05, height=0.1, youngs_modulus=70e9, density=2700,
                left="pinned", right="pinned")  # L/h = 10: shear matters
    exact = timoshenko_pinned_frequencies(deep, 5)
    fe = assemble(deep, 80, theory="timoshenko")
    assert fe.modes(5)[0] == pytest.approx(exact, rel=1e-3)
    errors = []
    for n in (10, 20, 40):
        m = assemble(deep, n, theory="timoshenko")
        errors.append(abs(m.modes(3)[0][2] / exact[2] - 1))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > 1.8), rates  # this element converges as h^2 in frequency
    # Euler-Bernoulli theory overestimates the frequencies of a deep beam, more so higher up
    ratio = frequencies(deep, 5) / exact
    assert np.all(np.diff(ratio) > 0) and ratio[0] > 1.01
    # and for a slender beam the two theories agree
    slender = Beam(1.0, 0.02, 0.005, 70e9, 2700, left="pinned", right="pinned")
    assert timoshenko_pinned_frequencies(slender, 3) == pytest.approx(
        frequencies(slender, 3), rel=2e-3)


def test_no_closed_form_for_interior_attachments(strip):
    with pytest.raises(ValueError, match="no closed form"):
        frequencies(strip.with_mass(0.5, 0.1))


def test_compression_beyond_buckling_is_an_error(strip):
    b = strip.with_ends("pinned", "pinned").with_axial_load(-200.0)  # critical: -144 N
    fe = assemble(b, 20)
    with pytest.raises(ValueError, match="buckling"):
        fe.modes(3)


def test_transfer_matrices_agree_with_the_frequency_determinant(strip):
    from models.transfer import transfer_frequencies

    for b in _cases(strip).values():
        assert transfer_frequencies(b, 5) == pytest.approx(frequencies(b, 5), rel=1e-9)


def test_fe_converges_to_the_transfer_solution_of_stepped_beams(strip):
    from models.transfer import transfer_frequencies, transfer_modal_data

    stepped = [strip.with_ends("pinned", "pinned").with_mass(0.3, 0.1),
               strip.with_segment(0.2, 0.4, 0.5),
               strip.with_mass(0.5, 0.05, 1e-4).with_spring(0.7, 1e3, 5.0)
               .with_segment(0.6, 0.9, 0.7, 1.2)]
    x = np.linspace(0, strip.length, 9)
    for b in stepped:
        fe = assemble(b, MESH)
        assert fe.modes(5)[0] == pytest.approx(transfer_frequencies(b, 5),
                                                                 rel=1e-3)
        m = mac(transfer_modal_data(b, 5, x).shapes, fe_modal_data(fe, 5, x).shapes)
        assert np.diag(m) == pytest.approx(np.ones(5), abs=1e-4)
