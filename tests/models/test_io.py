"""UFF (datasets 15 and 55, through pyuff) and JSON modal data: round trips, real files,
and bad files with clear errors."""

import json
from pathlib import Path

import pytest

from models.measured.io import read_modal, write_modal
from models.modal import ModalData, ModalDataError
from models.space import beam_space

SAMPLES = Path(__file__).parents[3] / "shared" / "data" / "uff-samples"
needs_samples = pytest.mark.skipif(not SAMPLES.is_dir(), reason="shared/ UFF samples absent")


@pytest.fixture(scope="module")
def modes():
    return beam_space()["supported_added_mass"].get("response")


@pytest.mark.parametrize("suffix", [".uff", ".unv", ".json"])
def test_round_trip(tmp_path, modes, suffix):
    path = tmp_path / f"modes{suffix}"
    write_modal(modes, path)
    back = read_modal(path)
    assert back.positions == pytest.approx(modes.positions, rel=1e-5)
    assert back.frequencies_hz == pytest.approx(modes.frequencies_hz, rel=1e-5)
    assert back.shapes == pytest.approx(modes.shapes, abs=1e-5)  # UFF keeps 6 digits
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary left


def test_frequency_only_json(tmp_path, modes):
    path = tmp_path / "f.json"
    write_modal(modes.without_shapes(), path)
    assert read_modal(path).shapes is None
    with pytest.raises(ModalDataError, match="UFF needs mode shapes"):
        write_modal(modes.without_shapes(), tmp_path / "f.uff")


def test_uff_is_laid_out_as_real_files(tmp_path, modes):
    path = tmp_path / "m.uff"
    write_modal(modes, path)
    text = path.read_text()
    assert text.count("\n    15") == 1 and text.count("\n    55") == modes.n_modes
    import pyuff
    sets = pyuff.UFF(str(path)).read_sets()
    assert sets[1]["freq"] == pytest.approx(modes.frequencies_hz[0], rel=1e-5)
    assert sets[1]["r3"] == pytest.approx(modes.shapes[:, 0], abs=1e-5)  # transverse = z


@needs_samples
def test_real_dataset_55_export(tmp_path):
    src = SAMPLES / "uff55_translation.uff"
    with pytest.raises(ModalDataError, match=r"node\(s\) \[1, 2, 3, 4\] have no coordinates"):
        read_modal(src)
    md = read_modal(src, positions={1: 0.0, 2: 0.4, 3: 0.8, 4: 1.2})
    assert md.frequencies_hz.tolist() == [10.0, 12.0, 13.0]  # from the dataset headers
    assert md.shapes[:, 0] == pytest.approx([-1.46518, 0.150162, -0.376396, 0.724863])
    rot = read_modal(SAMPLES / "uff55_translation_rotation.uff",
                     positions={n: n / 100 for n in range(1, 44)})
    assert rot.n_modes == 1 and rot.frequencies_hz[0] == pytest.approx(97.013)
    assert rot.shapes.shape == (43, 1)


@needs_samples
@pytest.mark.parametrize(("name", "message"), [
    ("mesh_Oros-modal_uff15_uff2412.uff", "no dataset 55"),
    # time responses (dataset 58, function type 1) go to the ambient reader, which needs
    # the sensors' positions: these samples give none
    ("Sample_UFF58_ascii.uff", r"node\(s\) \[0\] have no coordinates"),
    ("Sample_UFF58b_bin.uff", r"node\(s\) \[0\] have no coordinates"),
    ("README.md", "not a UFF"),
])
def test_real_files_without_modes(name, message):
    with pytest.raises(ModalDataError, match=message):
        read_modal(SAMPLES / name)


def _uff_with(tmp_path, modes, edit):
    path = tmp_path / "m.uff"
    write_modal(modes, path)
    path.write_text(edit(path.read_text()))
    return path


def test_bad_uff_files(tmp_path, modes):
    empty = tmp_path / "empty.uff"
    empty.write_text("")
    with pytest.raises(ModalDataError, match="empty.uff: empty file"):
        read_modal(empty)
    junk = tmp_path / "junk.uff"
    junk.write_text("this is not a universal file\n")
    with pytest.raises(ModalDataError, match="junk.uff"):
        read_modal(junk)
    # dataset 15 removed: node numbers without coordinates
    path = _uff_with(tmp_path, modes, lambda t: t[t.index("    -1\n    -1\n    55") + 7:])
    with pytest.raises(ModalDataError, match="no coordinates"):
        read_modal(path)
    with pytest.raises(ModalDataError, match="cannot read|no such file"):
        read_modal(tmp_path / "missing.uff")


@pytest.mark.parametrize(("data", "message"), [
    ({"frequencies_hz": [2.0, -1.0]}, "positive"),
    ({"frequencies_hz": [0.0]}, "positive"),
    ({"frequencies_hz": [5.0, 2.0]}, "sorted"),
    ({"frequencies_hz": [1.0, float("nan")]}, "finite"),
    ({"frequencies_hz": [1.0], "positions": [0, 1], "shapes": [[1.0, 2.0, 3.0]]}, "3 shape rows"
     "|shapes"),
    ({"frequencies_hz": [1.0, 2.0], "positions": [0, 1], "shapes": [[1.0, 2.0]]},
     "1 shapes for 2"),
    ({"frequencies_hz": [1.0], "shapes": [[1.0]]}, "without 'positions'"),
    ({"frequencies_hz": "many"}, "must be"),
    ({"frequencies": [1.0]}, "expected an object with 'frequencies_hz'"),
    ({"frequencies_hz": [1.0], "colour": 2}, "unknown keys"),
])
def test_bad_json_files(tmp_path, data, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ModalDataError, match=f"bad.json: .*({message})"):
        read_modal(path)


def test_not_json_and_unknown_suffix(tmp_path):
    (tmp_path / "x.json").write_text("{oops")
    with pytest.raises(ModalDataError, match="x.json: not valid JSON"):
        read_modal(tmp_path / "x.json")
    (tmp_path / "x.csv").write_text("1,2")  # a CSV is an ambient record: this one is not
    with pytest.raises(ModalDataError, match="x.csv: expected a header and records"):
        read_modal(tmp_path / "x.csv")
    (tmp_path / "x.txt").write_text("1,2")
    with pytest.raises(ModalDataError, match="not a UFF .* JSON .* or CSV"):
        read_modal(tmp_path / "x.txt")


SIMPLE = ModalData([1.5, 2.5], [[0.0, 0.0], [0.25, -0.75], [1.0, 1.0]], [0.0, 0.5, 1.0])


@pytest.mark.parametrize(("edit", "message"), [
    (lambda t: t.replace(" 1.50000e+00", "-1.5000e+00", 1), "positive"),
    (lambda t: t.replace("1.50000e+00", "0.00000e+00", 1), "positive"),
    (lambda t: t.replace("1.50000e+00", "3.50000e+00", 1), "sorted"),
    (lambda t: t.replace("2.50000e-01", "        nan", 1), "NaN or infinite"),
    (lambda t: t.replace("2.50000e-01", "        inf", 1), "NaN or infinite"),
])
def test_bad_values_in_uff(tmp_path, edit, message):
    path = _uff_with(tmp_path, SIMPLE, edit)
    with pytest.raises(ModalDataError, match=f"m.uff: .*{message}"):
        read_modal(path)


def test_json_carries_the_measurements_noise(tmp_path):
    """DESIGN.md's optional JSON keys frequency_std (Hz) and shape_std (relative), per
    mode: read, kept through select, written back (they were refused as unknown keys)."""
    import json

    from models.measured.io import read_json, write_json
    from models.modal import ModalDataError

    data = {"frequencies_hz": [2.7, 16.9, 47.4], "positions": [0.0, 0.6, 1.2],
            "shapes": [[0.0, 0.3, 1.0], [0.0, -0.8, 1.0], [0.0, 0.6, 1.0]],
            "frequency_std": [0.01, 0.05, 0.2], "shape_std": [0.02, 0.03, 0.05]}
    path = tmp_path / "m.json"
    path.write_text(json.dumps(data))
    md = read_json(path)
    assert md.frequency_std.tolist() == [0.01, 0.05, 0.2]
    assert md.select([0, 2]).shape_std.tolist() == [0.02, 0.05]
    write_json(md, tmp_path / "back.json")
    assert read_json(tmp_path / "back.json") == md
    for bad in ({"frequency_std": [0.01, 0.0, 0.2]}, {"frequency_std": [0.01, 0.05]},
                {"shape_std": [0.02, True, 0.05]}, {"shapes": None}):
        path.write_text(json.dumps({k: v for k, v in (data | bad).items() if v is not None}))
        with pytest.raises(ModalDataError, match="m.json"):
            read_json(path)
