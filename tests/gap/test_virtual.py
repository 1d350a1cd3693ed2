"""The virtual modal test chain on a 3-D solid (gap.virtual): FRFs and ambient records
written through pyuff and read back, modes extracted, the torsional mode set aside, the
bending modes found within their reported uncertainty, the diagnosis never confidently
wrong.  The seeded subset of ``tvsid gap-bench --suite virtual``."""

from dataclasses import replace

import numpy as np
import pytest

from gap.virtual import cases, chain_scores, run_case, truth_modes
from models.beam import Beam
from models.modal import ModalData
from models.solid import solid_modes
from models.transfer import transfer_modal_data


@pytest.fixture(autouse=True, scope="module")
def cache(tmp_path_factory):
    """One solid cache for the module's tests (each solve once), never the user's."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TVSID_CACHE", str(tmp_path_factory.mktemp("cache")))
        yield


def test_the_solid_converges_and_stays_near_beam_theory():
    # mesh convergence along the beam (24 -> 48 elements) within 0.5% for the bending
    # modes to 1.2 kHz (0.2-0.4%; 0.5% at the fifth), and within 2% of exact
    # Euler-Bernoulli frequencies (transfer matrices) for a slender bar (L/h = 50:
    # Timoshenko's correction is under 1%)
    beam = Beam(0.5, 0.012, 0.01, 69e9, 2700, 0.33, "clamped", "free")
    x = np.linspace(0.05, 0.5, 9)
    points = np.column_stack([x, np.zeros_like(x)])
    coarse, fine = (solid_modes(beam, 14, points, nx=n) for n in (24, 48))
    fc, ff = (m.frequencies_hz[m.of_kind("bending")][:4] for m in (coarse, fine))
    assert np.all(abs(fc / ff - 1) < 5e-3)
    eb = transfer_modal_data(beam, 4, x).frequencies_hz
    assert np.all(abs(ff / eb - 1) < 0.02)
    assert {"torsion", "lateral"} <= set(fine.kinds)  # a solid has them; a beam has not


def test_the_cache_serves_what_the_solve_gives(tmp_path, monkeypatch):
    monkeypatch.setenv("TVSID_CACHE", str(tmp_path / "cache"))
    # plain solids on a coarse mesh (the cache keys on every input, the mesh included)
    case = replace(cases(1, 0)[0], features={"nx": 16})
    first = truth_modes(case)
    assert len(list((tmp_path / "cache" / "virtual").glob("*.npz"))) == 1
    again = truth_modes(case)
    assert np.array_equal(first.frequencies_hz, again.frequencies_hz)
    assert first.kinds == again.kinds and np.array_equal(first.uz, again.uz)
    other = replace(cases(1, 1)[0], features={"nx": 16})  # another beam: another entry
    assert not np.array_equal(truth_modes(other).frequencies_hz, first.frequencies_hz)
    assert len(list((tmp_path / "cache" / "virtual").glob("*.npz"))) == 2


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["frf", "ambient"])
def test_the_chain_from_records_to_the_diagnosis(kind, tmp_path):
    case = cases(4, 0)[3]  # an aluminium beam with a slot a quarter deep at 0.53 L
    row = run_case(case, kind, tmp_path, duration=60.0)  # the bench's records are 120 s
    assert row["bending_found"] == row["bending_in_band"] >= 5
    assert max(row["error_sigmas"]) < 3
    assert row["passed_wrongly"] == 0
    # the torsional mode is set aside (and whatever else is, no bending mode: all found)
    assert "torsion" in [a["kind"] for a in row["set_aside"]]
    assert row["right"] or (row["probability"] or 0) < 0.9  # never confidently wrong


def test_chain_scores_count_a_torsional_mode_passed_on():
    # the score bites: the same modes with the torsional one kept count it as passed on
    case = cases(4, 0)[3]
    modes = truth_modes(case)
    keep = [j for j in range(modes.frequencies_hz.size) if modes.frequencies_hz[j] < 980
            and modes.kinds[j] in ("bending", "torsion")]
    md = ModalData(modes.frequencies_hz[keep], modes.uz[:-1, keep], case.sensors[:, 0],
                   frequency_std=1e-3 * modes.frequencies_hz[keep])
    s = chain_scores(case, modes, md, None)
    assert s["passed_wrongly"] == 1 and s["bending_found"] == s["bending_in_band"]


def test_a_solids_shear_is_right_beside_each_answer_and_alone_for_a_control():
    # the truth is a continuum whose section shears: shear_deformation beside the
    # expected answer is right (alone for a control), never for a taper (outside the
    # library) and never instead of the feature
    by_family = {c.family: c for c in cases(9, 0)}
    assert {"shear_deformation", "shear_deformation+stiffness_scale"} <= set(
        by_family["control"].also)
    assert "local_stiffness_loss+shear_deformation" in by_family["slot"].also
    assert "shear_deformation" not in by_family["slot"].also
    assert by_family["taper"].also == ()
