"""``track`` with a reference state: the first epochs (replicates of the as-built
structure) calibrate its model, every later epoch is diagnosed as a change from them,
and the journal holds both."""

import json

import numpy as np

from models.beam import Beam
from models.measured.io import write_modal
from models.modal import corrupt
from models.space import PAPER_BEAM, SENSOR_FRACTIONS
from models.transfer import transfer_modal_data
from tvsid.cli import main

# the paper's beam as built: E 3% above the handbook's, its clamp a rotational spring
BASE = Beam(**(PAPER_BEAM | {"youngs_modulus": PAPER_BEAM["youngs_modulus"] * 1.03}))
BUILT = BASE.with_ends("pinned", "free").with_spring(0.0, rotational=BASE.EI / BASE.length * 80)
L = BASE.length
CRACK_AT = 0.4 * L


def _stream(folder):
    folder.mkdir()
    x = np.asarray(SENSOR_FRACTIONS) * L
    crack = BUILT.with_segment(CRACK_AT - 0.005 * L, CRACK_AT + 0.005 * L, 0.1)
    for i, b in enumerate([BUILT, BUILT, crack]):
        md = corrupt(transfer_modal_data(b, 5, x), 0.3, shape_percent=2, seed=i,
                     distribution="normal")
        write_modal(md, folder / f"e{i}.json")
    return sorted(folder.glob("e*.json"))


def test_reference_epochs_calibrate_and_later_epochs_are_changes(tmp_path, capsys):
    _stream(tmp_path / "s")
    journal = tmp_path / "j.jsonl"
    rc = main(["track", "--stream", str(tmp_path / "s"), "--reference-epochs", "2",
               "--journal", str(journal), "--json"])
    assert rc == 0
    recs = [json.loads(s) for s in capsys.readouterr().out.splitlines()]
    assert [r.get("reference", False) for r in recs] == [True, True, False]
    lines = [json.loads(s) for s in journal.read_text().splitlines()]
    assert lines[0]["reference_epochs"] == 2
    cal = lines[2]["calibration"]  # epoch 2's record: what the reference fixed
    assert cal["passes"] and cal["noise"]["source"] == "replicates"
    change = lines[3]["change"]
    assert change["effect"] == "local_stiffness_loss"
    assert abs(change["location"] - CRACK_AT) < 0.1 * L
    assert change["noise"]["sources"]["freq"] == "replicates"


def test_one_reference_at_a_time(tmp_path, capsys):
    files = _stream(tmp_path / "s")
    rc = main(["track", "--stream", str(tmp_path / "s"), "--reference", str(files[0]),
               "--reference-epochs", "1", "--journal", str(tmp_path / "j.jsonl")])
    assert rc == 2 and "one reference" in capsys.readouterr().err
    rc = main(["track", "--stream", str(tmp_path / "s"), "--reference-epochs", "3",
               "--journal", str(tmp_path / "j.jsonl")])
    assert rc == 2 and "some must follow" in capsys.readouterr().err
    assert not (tmp_path / "j.jsonl").exists()


def test_the_epochs_a_model_is_kept_over_give_the_noise(tmp_path):
    # four measurements of one state, the noise neither in the files nor stated: from
    # the third epoch on, the first epochs' scatter is the noise (source "replicates")
    from functools import partial

    from models.measured.io import read_modal
    from tvsid.tracker import track_files

    d = tmp_path / "s"
    d.mkdir()
    x = np.asarray(SENSOR_FRACTIONS) * L
    # off the prototype's values by as little as the cantilever of the space still fits
    exact = transfer_modal_data(Beam(**(PAPER_BEAM | {"youngs_modulus": PAPER_BEAM[
        "youngs_modulus"] * 1.004})), 5, x)
    for i in range(4):
        write_modal(corrupt(exact, 0.5, shape_percent=2, seed=10 + i, distribution="normal"),
                    d / f"e{i}.json")
    recs = track_files(sorted(d.glob("*.json")), read=partial(read_modal), streams=[d])
    assert [r["searched"] for r in recs] == [True, False, False, False]  # one state
    sources = [r["noise"]["sources"]["freq"] for r in recs]
    assert sources[0] == "prior" and sources[2] == "replicates" and sources[3] == "replicates"
    level = recs[3]["noise"]["freq"]
    assert 0.002 < level < 0.0125  # the 0.5% drawn, from 2-3 replicates' scatter
