"""Only bending modes reach the bending model: modes of a 3-D solid's FRFs (torsion
among them, seen by sensors off the centreline) and a spurious pole beside a mode are set
aside, each with its reason; the bending modes pass."""

from dataclasses import replace

import numpy as np
import pytest

from gap import diagnose
from models.beam import Beam
from models.measured.bending import set_aside
from models.measured.ema import extract
from models.measured.frf import frf_of_modes
from models.modal import ModalData
from models.solid import solid_modes
from models.transfer import transfer_modal_data

NOMINAL = Beam(0.5, 0.012, 0.01, 69e9, 2700, 0.33, "clamped", "free")
TRUTH = replace(NOMINAL, youngs_modulus=69e9 * 1.011, density=2700 * 0.996)
X = np.linspace(0.06, 0.49, 9)
Y = np.array([0, 0, 0, 0.004, 0, 0, 0, 0, -0.003])  # two sensors a few mm off the centreline


@pytest.fixture(scope="module")
def extracted():
    """Modes extracted from FRFs of the solid (hammer off the centreline near the tip):
    its four bending modes to 1.6 kHz and its first torsional mode (about 1.43 kHz)."""
    points = np.vstack([np.column_stack([X, Y]), [[0.47, 0.004]]])
    modes = solid_modes(TRUTH, 16, points, nx=24)
    zeta = np.random.default_rng(1).uniform(0.003, 0.01, modes.frequencies_hz.size)
    frfs = frf_of_modes(modes.frequencies_hz, modes.uz[:-1], modes.uz[-1], zeta,
                        np.arange(0.0, 1600.25, 0.25), X, noise=0.01, rng=2)
    return modes, extract(frfs).modal


def test_torsion_is_set_aside_by_the_sensors_off_the_centreline(extracted):
    modes, md = extracted
    torsion = modes.frequencies_hz[modes.of_kind("torsion")]
    bending = modes.frequencies_hz[modes.of_kind("bending")]
    assert any(abs(f / torsion[0] - 1) < 0.01 for f in md.frequencies_hz)  # premise
    nominal = transfer_modal_data(NOMINAL, 7, X)
    kept, aside = set_aside(md, nominal, offsets=Y)
    assert np.allclose(kept.frequencies_hz, bending[bending < 1600], rtol=0.005)
    assert [a["kind"] for a in aside] == ["torsion"]
    assert aside[0]["frequency_hz"] == pytest.approx(torsion[0], rel=0.01)
    assert "+4 mm, -3 mm" in aside[0]["reason"] and "twists" in aside[0]["reason"]
    # without the offsets, its shape at the sensors is no bending mode's
    kept, aside = set_aside(md, nominal)
    assert kept.n_modes == 4 and [a["kind"] for a in aside] == ["shape"]
    assert "no bending mode of the nominal explains its shape" in aside[0]["reason"]


def test_the_diagnosis_sets_aside_what_is_no_bending_mode(extracted):
    _, md = extracted
    d = diagnose(NOMINAL, md, offsets=Y)
    assert [a["kind"] for a in d.set_aside] == ["torsion"]
    assert d.to_dict()["set_aside"] == d.set_aside
    assert sorted(d.modes_used["train"] + d.modes_used["heldout"]) == [1, 2, 3, 4]


def test_a_spurious_mode_beside_a_mode_is_outside_the_bending_sequence():
    # an ambient extraction's noise pole at 13.9 Hz that borrows the 13.2 Hz mode's shape
    nominal = transfer_modal_data(NOMINAL, 6, X)
    f = nominal.frequencies_hz[:4] * 0.99
    phi = nominal.shapes[:, :4]
    rng = np.random.default_rng(0)
    twin = phi[:, 0] + 0.1 * rng.standard_normal(X.size) * abs(phi[:, 0]).max()
    md = ModalData(np.r_[f[0], 1.05 * f[0], f[1:]], np.column_stack([phi[:, 0], twin,
                                                                     phi[:, 1:]]), X)
    kept, aside = set_aside(md, nominal)
    assert kept.n_modes == 4 and np.allclose(kept.frequencies_hz, f)
    assert [a["kind"] for a in aside] == ["sequence"]
    assert aside[0]["mode"] == 2 and aside[0]["frequency_hz"] == pytest.approx(1.05 * f[0])
    assert "a second mode beside" in aside[0]["reason"]


def test_bending_modes_of_a_changed_beam_are_all_kept():
    # the modes of beams with effects keep a MAC above 0.5 with the nominal's: a tip
    # mass of 40% of the beam's, a crack at 0.3 L, a soft root: nothing set aside
    vacuous = 0
    for truth in (NOMINAL.with_mass(NOMINAL.length, 0.4 * NOMINAL.mass),
                  NOMINAL.with_segment(0.145, 0.155, 0.1),
                  NOMINAL.with_ends("pinned", "free").with_spring(0.0, rotational=50.0)):
        md = transfer_modal_data(truth, 5, X)
        nominal = transfer_modal_data(NOMINAL, 8, X)
        kept, aside = set_aside(md, nominal)
        assert kept is md and aside == []
        vacuous += bool(np.allclose(md.frequencies_hz, nominal.frequencies_hz[:5],
                                    rtol=0.01))
    assert vacuous == 0  # each truth differs from the nominal


def test_without_shapes_nothing_is_set_aside():
    md = ModalData([10.0, 10.5, 60.0])
    assert set_aside(md, None) == (md, [])
