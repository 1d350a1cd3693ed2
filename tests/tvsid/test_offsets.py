"""The sensors' offsets across the width travel with the data (UFF dataset 15's y, the
JSON's ``offsets``) from the FRFs or records to the modes file and into ``gap``,
``identify`` and ``track``, which set a torsional mode aside by them with its reason.

The measurement: the paper's strip off its handbook values (E 1.2% up, a 60 g tip mass),
its exact transfer-matrix bending modes, and a torsional mode between the third and fourth
that twists the section (the sensors 5 mm off the centreline move, those on it barely),
as FRFs by modal superposition with 1% complex noise.
"""

import json

import numpy as np
import pytest

from models.beam import Beam
from models.measured.ambient import Records, read_records, write_records
from models.measured.frf import frf_of_modes, read_frf, write_frf
from models.measured.io import read_modal, write_json, write_uff
from models.measured.uff import node_coordinates
from models.modal import ModalData, ModalDataError
from models.space import PAPER_BEAM, SENSOR_FRACTIONS
from models.transfer import transfer_modal_data
from tvsid.cli import main

BEAM = Beam(**PAPER_BEAM)
L = BEAM.length
X = np.array(SENSOR_FRACTIONS[1:]) * L  # the tip sensor at L exactly
Y = np.array([0.0, 0.005, 0.0, -0.005, 0.0])
TRUTH = Beam(**(PAPER_BEAM | {"youngs_modulus": PAPER_BEAM["youngs_modulus"] * 1.012})
             ).with_mass(L, 0.06)


def _modes_with_torsion():
    """(bending ModalData of the truth, the same with a torsional mode; its frequency)."""
    bending = transfer_modal_data(TRUTH, 4, X)
    f_t = float(np.sqrt(bending.frequencies_hz[2] * bending.frequencies_hz[3]))
    twist = np.sign(Y) + 0.03 * (X / L)  # u_z = theta y, a little coupling on the line
    f = np.r_[bending.frequencies_hz[:3], f_t, bending.frequencies_hz[3]]
    shapes = np.column_stack([bending.shapes[:, :3], twist / np.max(abs(twist)),
                              bending.shapes[:, 3]])
    return bending, ModalData(f, shapes, X, offsets=Y, source="bending and torsion"), f_t


@pytest.fixture(scope="module")
def frf_path(tmp_path_factory):
    _, md, f_t = _modes_with_torsion()
    scale = 1.0 / np.sqrt(BEAM.mass / 4)  # roughly mass-normalised
    frfs = frf_of_modes(md.frequencies_hz, md.shapes * scale, md.shapes[-1] * scale,
                        [0.01, 0.008, 0.006, 0.004, 0.005], np.arange(0.0, 175.0, 0.025), X,
                        reference_node=5, noise=0.01, rng=3, offsets=Y)
    path = tmp_path_factory.mktemp("offsets") / "frfs.uff"
    write_frf(frfs, path)
    return path, f_t


def test_offsets_round_trip_through_json_and_uff(tmp_path):
    _, md, _ = _modes_with_torsion()
    for name, write in (("m.json", write_json), ("m.uff", write_uff)):
        write(md, tmp_path / name)
        back = read_modal(tmp_path / name)
        assert np.allclose(back.offsets, Y) and np.allclose(back.positions, X, rtol=1e-5)
    # sorted with their sensors; one per sensor
    shuffled = ModalData(md.frequencies_hz, md.shapes[::-1], X[::-1], offsets=Y[::-1])
    assert np.array_equal(shuffled.offsets, Y)
    with pytest.raises(ModalDataError, match="offsets must be one finite y"):
        ModalData(md.frequencies_hz, md.shapes, X, offsets=Y[:3])
    (tmp_path / "bad.json").write_text(json.dumps({"frequencies_hz": [3.0], "offsets": [0]}))
    with pytest.raises(ModalDataError, match="'offsets' given without 'positions'"):
        read_modal(tmp_path / "bad.json")


def test_offsets_are_from_the_sensors_median_line():
    sets = [{"type": 15, "node_nums": [1, 2, 3], "x": [0.1, 0.2, 0.3],
             "y": [0.5, 0.504, 0.5], "z": [0, 0, 0]}]
    x, y = node_coordinates(sets, [1, 2, 3], None, "f.uff")
    assert np.allclose(x, [0.1, 0.2, 0.3]) and np.allclose(y, [0.0, 0.004, 0.0])
    sets[0]["y"] = [0.5, 0.5, 0.5]  # every sensor on one line: no twist can be told
    assert node_coordinates(sets, [1, 2, 3], None, "f.uff")[1] is None


def test_a_tip_sensor_rounded_past_the_end_by_the_file_is_at_the_end():
    md = ModalData([10.0], [[0.5], [1.0]], [0.5 * L, L * (1 + 5e-6)])
    md.check_layout(L)
    with pytest.raises(ModalDataError, match="outside the beam"):
        ModalData([10.0], [[0.5], [1.0]], [0.5 * L, L * 1.001]).check_layout(L)


def test_frf_and_record_files_keep_the_offsets(frf_path, tmp_path):
    path, _ = frf_path
    assert np.allclose(read_frf(path).offsets, Y)
    rec = Records(np.random.default_rng(0).standard_normal((400, 5)), 100.0, X, "r", Y)
    write_records(rec, tmp_path / "r.uff")
    assert np.allclose(read_records([tmp_path / "r.uff"]).offsets, Y)
    write_records(rec, tmp_path / "r.csv")  # a CSV header holds the positions alone
    assert read_records([tmp_path / "r.csv"]).offsets is None


def test_gap_identify_and_track_set_the_torsional_mode_aside(frf_path, tmp_path, capsys):
    path, f_t = frf_path
    modes = tmp_path / "modes.json"
    assert main(["modes", "--frf", str(path), "--out", str(modes)]) == 0
    capsys.readouterr()
    md = read_modal(modes)
    assert np.allclose(md.offsets, Y)
    assert np.any(abs(md.frequencies_hz / f_t - 1) < 0.005)  # premise: it is extracted
    beam = tmp_path / "beam.toml"
    beam.write_text("[beam]\n" + "".join(f"{k} = {v}\n" for k, v in PAPER_BEAM.items()))
    assert main(["gap", "--beam", str(beam), "--measured", str(modes), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [a["kind"] for a in d["set_aside"]] == ["torsion"]
    assert d["set_aside"][0]["frequency_hz"] == pytest.approx(f_t, rel=0.005)
    assert main(["identify", "--measured", str(modes), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [a["kind"] for a in out["set_aside"]] == ["torsion"]
    assert out["model"] == "cantilever_tip_mass"
    assert main(["identify", "--measured", str(modes)]) == 0
    assert "set aside:   mode 4 at" in capsys.readouterr().out
    stream = tmp_path / "stream"
    stream.mkdir()
    (stream / "e1.json").write_text(modes.read_text())
    assert main(["track", "--stream", str(stream), "--journal", str(tmp_path / "j.jsonl"),
                 "--json"]) == 0
    rec = json.loads(capsys.readouterr().out.splitlines()[0])
    assert [a["kind"] for a in rec["set_aside"]] == ["torsion"]


def test_a_measurement_whose_every_mode_twists_is_refused_by_gap_identify_and_track(
        tmp_path, capsys):
    bending, md, _ = _modes_with_torsion()
    twist = md.shapes[:, 3]  # every mode twists, at the bending frequencies
    only = ModalData(bending.frequencies_hz[:2], np.column_stack([twist, -twist]), X,
                     offsets=Y)
    path = tmp_path / "twist.json"
    write_json(only, path)
    beam = tmp_path / "beam.toml"
    beam.write_text("[beam]\n" + "".join(f"{k} = {v}\n" for k, v in PAPER_BEAM.items()))
    for argv in (["gap", "--beam", str(beam), "--measured", str(path)],
                 ["identify", "--measured", str(path)]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "no mode is left: every one is set aside" in err and "twists" in err
    stream = tmp_path / "stream"
    stream.mkdir()
    (stream / "e1.json").write_text(path.read_text())
    assert main(["track", "--stream", str(stream), "--journal",
                 str(tmp_path / "j.jsonl")]) == 2  # its one epoch fails: nothing tracked
    assert "every one is set aside" in capsys.readouterr().err
