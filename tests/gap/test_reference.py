"""A change diagnosed from a measured reference state (gap.reference).

Truths by transfer matrices (another solver than the diagnosis's finite elements), their
material, section and clamp drawn off the nominal's; the reference state has no effect,
the measured state adds one; both measured with noise."""

import json
from dataclasses import replace

import numpy as np
import pytest

from gap import diagnose
from gap.reference import calibrate, same_structure
from models.beam import Beam
from models.measured.io import read_beam, write_beam, write_json
from models.modal import ModalData, ModalDataError, corrupt
from models.transfer import transfer_modal_data
from tvsid.cli import main

# the real steel cantilever of the issue: 759 x 50.7 x 5.1 mm, handbook E and density
NOMINAL = Beam(0.759, 0.0507, 0.0051, 205e9, 7850, left="clamped", right="free")
L = NOMINAL.length


def _truth(seed):
    """The as-built beam: E, density and height off the handbook's, the clamp on a pad
    (both springs), drawn."""
    rng = np.random.default_rng(seed)
    b = replace(NOMINAL, youngs_modulus=NOMINAL.youngs_modulus * rng.uniform(0.92, 1.04),
                density=NOMINAL.density * rng.uniform(0.98, 1.03),
                height=NOMINAL.height * rng.uniform(0.98, 1.02))
    kt = 3 * b.EI / L**3 * 10 ** rng.uniform(2.5, 3.5)
    kr = b.EI / L * 10 ** rng.uniform(1.3, 2.0)
    return b, b.with_ends("free", "free").with_spring(0.0, translational=kt, rotational=kr)


def _sensors(seed, n=10):
    x = np.linspace(0.0, L, n)
    x[1:-1] += np.random.default_rng(seed).uniform(-0.02, 0.02, n - 2) * L
    return x


def _measure(beam, x, seed, source, modes=6, f=0.3, s=3.0):
    md = corrupt(transfer_modal_data(beam, modes, x), f, shape_percent=s, seed=seed,
                 distribution="normal")
    return replace(md, source=source)


def _crack(beam, x, factor=0.1):
    return beam.with_segment(x - 0.005 * L, x + 0.005 * L, factor)


@pytest.mark.parametrize("seed", [3, 8])
def test_calibration_recovers_a_drawn_modulus_and_clamp_within_two_standard_errors(seed):
    rng = np.random.default_rng(seed)
    e = rng.uniform(0.92, 1.04)
    kr = NOMINAL.EI * e / L * 10 ** rng.uniform(1.0, 1.8)
    truth = replace(NOMINAL, youngs_modulus=NOMINAL.youngs_modulus * e).with_ends(
        "pinned", "free").with_spring(0.0, rotational=kr)
    ref = _measure(truth, _sensors(seed), seed, "reference")
    cal = calibrate(NOMINAL, ref, noise_freq=0.003, noise_shape=0.03)
    assert cal.passes and cal.testable
    assert cal.chosen == "youngs_modulus+support_flexibility@left"
    p, s = cal.parameters, cal.uncertainty
    name_e, name_k = "youngs_modulus: factor on E", \
        "support_flexibility@left: stiffness (N/m or N m/rad)"
    assert abs(p[name_e] - e) <= 2 * s[name_e]
    assert abs(p[name_k] - kr) <= 2 * s[name_k]
    assert cal.beam.youngs_modulus == pytest.approx(NOMINAL.youngs_modulus * p[name_e])


@pytest.mark.parametrize("stated", [True, False])
def test_a_crack_after_a_calibrated_reference_is_named_and_located(stated):
    nominal_off, truth = _truth(11)
    x = _sensors(11)
    xc = 0.4 * L
    ref = _measure(truth, x, 1, "reference")
    now = _measure(_crack(truth, xc), x, 2, "now")
    kw = {"noise_freq": 0.003, "noise_shape": 0.03} if stated else {}
    d = diagnose(NOMINAL, now, reference=ref, **kw)
    assert d.effect == "local_stiffness_loss"
    assert abs(d.location - xc) < 0.05 * L
    assert d.calibration["passes"] and d.calibration["chosen"].startswith("youngs_modulus")
    assert [p["reference_mode"] for p in d.reference["pairs"]] == list(range(1, 7))
    # the same data against the handbook nominal alone: the reference's offset takes
    # the place of the change
    alone = diagnose(NOMINAL, now, **kw)
    assert alone.effect != "local_stiffness_loss" or abs(alone.location - xc) > 0.05 * L


def test_no_change_since_the_reference_is_none():
    _, truth = _truth(4)
    x = _sensors(4)
    d = diagnose(NOMINAL, _measure(truth, x, 7, "now"), reference=_measure(truth, x, 6, "ref"),
                 noise_freq=0.003, noise_shape=0.03)
    assert d.effect == "none"


def test_a_loosened_clamp_is_a_support_flexibility_with_its_factor():
    b, truth = _truth(5)
    kt, kr = truth.end_attachment("left")[:2]
    loose = b.with_ends("free", "free").with_spring(0.0, translational=kt / 4,
                                                    rotational=kr / 4)
    x = _sensors(5)
    d = diagnose(NOMINAL, _measure(loose, x, 2, "now"), reference=_measure(truth, x, 1, "ref"),
                 noise_freq=0.003, noise_shape=0.03)
    assert d.effect == "support_flexibility" and d.location == 0.0
    assert 0.15 < d.parameters["factor on the rotational spring"] < 0.35


def test_two_frequency_shifts_give_a_location_likelihood_at_the_crack():
    # frequencies alone, two modes: the crack lies where the two shifts' ratio is the
    # measured one (Cawley & Adams 1979), here at two places the data cannot tell apart
    _, truth = _truth(2)
    xc = 0.3 * L
    ends = [0.0, L]
    ref = corrupt(ModalData(transfer_modal_data(truth, 2, ends).frequencies_hz, source="r"),
                  0.1, seed=1, distribution="normal")
    now = corrupt(ModalData(transfer_modal_data(_crack(truth, xc), 2, ends).frequencies_hz,
                            source="n"), 0.1, seed=2, distribution="normal")
    d = diagnose(NOMINAL, now, reference=ref, noise_freq=0.001)
    curve = np.array(d.location_likelihood["local_stiffness_loss"])
    near = curve[abs(curve[:, 0] - xc) <= 0.05 * L, 1]
    assert near.max() > 0.5  # the crack's place is among the likeliest
    assert curve[abs(curve[:, 0] - xc) > 0.15 * L, 1].min() < 0.01  # and not everywhere


def test_reference_and_measurement_of_other_structures_are_refused():
    _, truth = _truth(1)
    x = _sensors(1)
    ref = _measure(truth, x, 1, "ref.json")
    fewer = _measure(truth, x[1:], 2, "fewer.json")
    assert "sensors" in same_structure(ref, fewer, L)
    pinned = replace(NOMINAL, left="pinned", right="pinned")
    assert "not one structure" in same_structure(ref, _measure(pinned, x, 2, "pp.json"), L)
    # the beam turned round (clamped on the right): the same spectrum, but each end
    # stands still in one measurement and moves in the other
    turned = replace(NOMINAL, left="free", right="clamped")
    why = same_structure(ref, _measure(turned, x, 3, "turned.json"), L)
    assert why.startswith("the right end stands still in turned.json and moves in ref.json")
    assert why.endswith("not the same boundary")
    assert same_structure(ref, _measure(_crack(truth, 0.5 * L), x, 4, "now.json"), L) is None


def test_cli_refuses_another_structure_in_one_line_and_writes_nothing(tmp_path, capsys):
    _, truth = _truth(1)
    x = _sensors(1)
    write_beam(NOMINAL, tmp_path / "nominal.toml")
    write_json(_measure(truth, x, 1, "r"), tmp_path / "ref.json")
    write_json(_measure(truth, x[1:], 2, "n"), tmp_path / "other.json")
    plots = tmp_path / "plots"
    rc = main(["gap", "--beam", str(tmp_path / "nominal.toml"), "--reference",
               str(tmp_path / "ref.json"), "--measured", str(tmp_path / "other.json"),
               "--plot", str(plots), "--json"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "sensors" in err and "other.json" in err
    assert not plots.exists()


def test_calibrate_cli_writes_a_beam_that_gap_reads_back(tmp_path, capsys):
    _, truth = _truth(6)
    x = _sensors(6)
    write_beam(NOMINAL, tmp_path / "nominal.toml")
    ref_path = tmp_path / "ref.json"
    write_json(_measure(truth, x, 1, "r"), ref_path)
    out_path = tmp_path / "calibrated.toml"
    rc = main(["calibrate", "--beam", str(tmp_path / "nominal.toml"), "--measured",
               str(ref_path), "--noise-freq", "0.003", "--noise-shape", "0.03", "--out",
               str(out_path), "--json"])
    out, _ = capsys.readouterr()
    assert rc == 0
    cal = json.loads(out)
    import hashlib

    assert cal["sha256"] == hashlib.sha256(ref_path.read_bytes()).hexdigest()
    assert cal["passes"] and cal["p_value"] >= 0.01
    beam = read_beam(out_path)
    assert beam.youngs_modulus == pytest.approx(cal["beam"]["youngs_modulus"])
    assert beam.attachments  # the clamp's springs
    text = out_path.read_text()
    assert cal["sha256"] in text and "[calibration]" in text
    # the calibrated beam fits the reference: gap on it finds nothing
    rc = main(["gap", "--beam", str(out_path), "--measured", str(ref_path), "--noise-freq",
               "0.003", "--noise-shape", "0.03", "--json"])
    assert rc == 0 and json.loads(capsys.readouterr().out)["effect"] == "none"


def test_beam_spec_tables_are_checked(tmp_path):
    p = tmp_path / "b.toml"
    base = ("[beam]\nlength = 1.0\nwidth = 0.02\nheight = 0.005\nyoungs_modulus = 70e9\n"
            "density = 2700\n")
    p.write_text(base + "[[beam.attachments]]\nposition = 0.0\nstiffness = 5.0\n")
    with pytest.raises(ModalDataError, match="unknown keys.*stiffness"):
        read_beam(p)
    p.write_text(base + "[[beam.attachments]]\nrotational = 5.0\n")
    with pytest.raises(ModalDataError, match="lacks.*position"):
        read_beam(p)
    p.write_text(base + "[[beam.segments]]\nstart = 0.1\nend = 0.2\nstiffness_factor = 'a'\n")
    with pytest.raises(ModalDataError, match="stiffness_factor must be a finite number"):
        read_beam(p)
    b = NOMINAL.with_ends("free", "free").with_spring(0.0, translational=1e5, rotational=2e3)
    write_beam(b.with_segment(0.1, 0.2, 0.5), p, calibration={"source": "x", "dof": 3})
    assert read_beam(p) == b.with_segment(0.1, 0.2, 0.5)
