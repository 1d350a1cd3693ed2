"""Every root scan counts its roots: 40 modes of every end pair, with masses, springs,
steps and axial load, against the classical asymptotic formulas and a converged FE.

Before the Wittrick-Williams count and the exponential basis, both solvers invented roots
from about the 12th mode on (the paper's cantilever: 1001.9, 1003.7, 1011.4 Hz ... for
modes 12-16, true 1008.7, 1191.7, 1390.0 Hz).
"""

import itertools
import math

import numpy as np
import pytest

from models.beam import Beam, assemble, fe_modal_data
from models.dynstiff import count, mesh_for, rigid_modes
from models.exact import classical_roots, frequencies, mode_shape
from models.modal import mac
from models.transfer import transfer_frequencies, transfer_mode_shape

ENDS = ("clamped", "pinned", "sliding", "free")
N = 40

# the n-th elastic root bL (n from 1) for large n: Blevins, Formulas for natural
# frequency and mode shape (1979), Table 8-1; exact for pinned-pinned, sliding-pinned and
# sliding-sliding, accurate to about e^(-bL) elsewhere (below 1e-7 from the sixth root)
ASYMPTOTIC = {
    frozenset(["clamped", "free"]): lambda n: (2 * n - 1) * math.pi / 2,
    frozenset(["clamped"]): lambda n: (2 * n + 1) * math.pi / 2,
    frozenset(["free"]): lambda n: (2 * n + 1) * math.pi / 2,
    frozenset(["pinned"]): lambda n: n * math.pi,
    frozenset(["clamped", "pinned"]): lambda n: (4 * n + 1) * math.pi / 4,
    frozenset(["free", "pinned"]): lambda n: (4 * n + 1) * math.pi / 4,
    frozenset(["clamped", "sliding"]): lambda n: (4 * n - 1) * math.pi / 4,
    frozenset(["free", "sliding"]): lambda n: (4 * n - 1) * math.pi / 4,
    frozenset(["sliding", "pinned"]): lambda n: (2 * n - 1) * math.pi / 2,
    frozenset(["sliding"]): lambda n: n * math.pi,
}


def _beam(left="clamped", right="free"):
    # the paper's aluminium beam (47.25 x 0.75 x 0.1875 in)
    return Beam(1.20015, 0.01905, 0.0047625, 68.9e9, 2700.0, left=left, right=right)


def _bl(beam, f_hz):
    return np.sqrt(2 * np.pi * np.asarray(f_hz) / math.sqrt(beam.EI / beam.mass_per_length)) \
        * beam.length


@pytest.mark.parametrize("left,right", list(itertools.product(ENDS, ENDS)))
@pytest.mark.parametrize("solver", [frequencies, transfer_frequencies],
                         ids=["closed form", "transfer"])
def test_forty_roots_of_every_end_pair(left, right, solver):
    beam = _beam(left, right)
    bl = _bl(beam, solver(beam, N))
    pair = frozenset([left, right])
    first = classical_roots(left, right, 5)  # the classical equations, scanned on their own
    np.testing.assert_allclose(bl[:5], first, rtol=1e-9)
    np.testing.assert_allclose(bl[5:], [ASYMPTOTIC[pair](n) for n in range(6, N + 1)],
                               rtol=1e-7)


def _fe_frequencies(beam, n, elements=480):
    fe = assemble(beam, elements)
    return fe.modes(n)[0]


# masses, springs, steps and axial load: no closed form for most; the FE converges as h^4
# from above (480 elements: 3e-4 at the 40th cantilever mode), and a missed or invented
# root would shift every later one by a mode spacing, at least 5% at the 40th
ATTACHED = {
    "cantilever, tip mass 0.3 mL": _beam().with_mass(1.20015, 0.3 * _beam().mass),
    "pinned, mass 0.25 mL at 0.35 L": _beam("pinned", "pinned").with_mass(
        0.35 * 1.20015, 0.25 * _beam().mass),
    "clamped, tip spring 100 N/m": _beam().with_spring(1.20015, translational=100.0),
    "free-free on end springs": _beam("free", "free").with_spring(0.0, 500.0, 3.0)
    .with_spring(1.20015, 500.0, 3.0),
    "pinned, rotational springs 20 N m": _beam("pinned", "pinned").with_spring(0.0, 0, 20.0)
    .with_spring(1.20015, 0, 20.0),
    "clamped-pinned, mass with rotary inertia at 0.6 L": _beam("clamped", "pinned").with_mass(
        0.72, 0.1, rotary_inertia=2e-4),
    "cantilever, interior spring 300 N/m at 0.5 L": _beam().with_spring(0.6, 300.0),
    "cantilever, EI halved over 0.4-0.45 L": _beam().with_segment(0.48, 0.54, 0.5),
    "pinned, tension 0.5 Pcr": _beam("pinned", "pinned").with_axial_load(
        0.5 * math.pi**2 * _beam().EI / 1.20015**2),
    "pinned, compression 0.6 Pcr": _beam("pinned", "pinned").with_axial_load(
        -0.6 * math.pi**2 * _beam().EI / 1.20015**2),
}


@pytest.mark.parametrize("name", list(ATTACHED))
def test_forty_roots_with_attachments_against_converged_fe(name):
    beam = ATTACHED[name]
    f = transfer_frequencies(beam, N)
    np.testing.assert_allclose(f, _fe_frequencies(beam, N), rtol=1e-3)
    assert np.all(np.diff(f) > 0)
    if beam.is_uniform:  # the closed form too, an independent determinant
        np.testing.assert_allclose(frequencies(beam, N), f, rtol=1e-9)


def test_axially_loaded_pinned_beam_to_forty_modes():
    from models.exact import axially_loaded_pinned_frequencies

    for ratio in (0.5, -0.6, 3.0):
        beam = _beam("pinned", "pinned").with_axial_load(
            ratio * math.pi**2 * _beam().EI / 1.20015**2)
        np.testing.assert_allclose(frequencies(beam, N),
                                   axially_loaded_pinned_frequencies(beam, N), rtol=1e-9)


@pytest.mark.parametrize("name", ["pinned, mass 0.25 mL at 0.35 L",
                                  "free-free on end springs",
                                  "cantilever, EI halved over 0.4-0.45 L"])
def test_the_count_agrees_with_a_sturm_count_of_the_fe_model(name):
    """Between consecutive exact roots the Wittrick-Williams count is k, and so is the
    count of FE eigenvalues below (Sylvester's inertia of K - omega^2 M)."""
    beam = ATTACHED[name]
    w = 2 * np.pi * transfer_frequencies(beam, 20)
    fe = assemble(beam, 480)
    n_rigid = rigid_modes(beam)
    for k, omega in enumerate(np.sqrt(w[:-1] * w[1:]), start=1):
        assert count(beam, omega) == n_rigid + k
        lam = np.linalg.eigvalsh(fe.K - omega**2 * fe.M)
        assert np.count_nonzero(lam < 0) == n_rigid + k


def test_dynamic_stiffness_is_symmetric():
    beam = ATTACHED["cantilever, EI halved over 0.4-0.45 L"]
    mesh = mesh_for(beam, 5e4)
    K = mesh.stiffness([3e2, 4.4e4])
    assert np.max(abs(K - np.swapaxes(K, 1, 2))) <= 1e-12 * np.max(abs(K))


def test_rigid_modes_from_the_kinematics():
    assert [rigid_modes(_beam(a, b)) for a, b in
            [("free", "free"), ("pinned", "free"), ("sliding", "sliding"), ("pinned", "sliding"),
             ("clamped", "free")]] == [2, 1, 1, 0, 0]
    assert rigid_modes(_beam("free", "free").with_spring(0.6, 100.0)) == 1
    assert rigid_modes(_beam("free", "free").with_spring(0.0, 100.0)
                       .with_spring(1.2, 100.0)) == 0


def test_a_changed_beam_counts_its_own_rigid_modes():
    # the count is cached on the beam; a beam made from it by with_* must not inherit it
    free = _beam("free", "free")
    assert free.rigid_modes == 2
    assert free.with_ends("clamped", "free").rigid_modes == 0
    assert free.with_spring(0.6, 100.0).rigid_modes == 1
    assert free.with_mass(0.6, 0.1).rigid_modes == 2


def test_high_mode_shapes_agree_between_solvers_and_with_fe():
    beam = _beam()
    x = np.linspace(0, beam.length, 41)
    f = frequencies(beam, N)
    closed = np.column_stack([mode_shape(beam, fi, x) for fi in f])
    transfer = np.column_stack([transfer_mode_shape(beam, fi, x) for fi in f])
    assert np.max(abs(closed - transfer)) < 1e-8
    fe = assemble(beam, 480)
    _, phi = fe.modes(N)
    assert np.min(np.diag(mac(closed, fe.interpolation(x) @ phi))) > 0.999


@pytest.mark.parametrize("x", [0.001, 0.01, 0.99, 0.999, 0.99909])
def test_a_mass_near_an_end_cuts_no_sliver_element(x):
    """A tip mass 0.9 mm inside a 33 mm mesh got a node of its own beside the end node:
    the sliver element put mode 1 1.2% off (and the response jumped as the mass moved).
    Against transfer matrices, to 1e-4 over six modes."""
    b = Beam(length=1.0, width=0.04, height=0.04, youngs_modulus=70e9,
             density=2700.0).with_mass(x, 1.3)
    f = fe_modal_data(assemble(b, 30), 6, np.linspace(0, 1, 5)).frequencies_hz
    assert np.allclose(f, transfer_frequencies(b, 6), rtol=1e-4)
