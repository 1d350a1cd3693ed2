"""``track --stream`` over a folder of ambient records (CSV): each record's modes by SSI
(models.measured.ambient), each epoch identified, the change named at its epoch."""

import json

import numpy as np

from models.beam import Beam
from models.measured.ambient import ambient_records, write_records
from models.space import PAPER_BEAM, SENSOR_FRACTIONS
from models.transfer import transfer_modal_data
from tvsid.cli import main

# the paper's beam off its prototype (E 0.4% up), then a 0.12 kg tip mass bolted on
BASE = Beam(**(PAPER_BEAM | {"youngs_modulus": PAPER_BEAM["youngs_modulus"] * 1.004}))
X = np.asarray(SENSOR_FRACTIONS[1:]) * BASE.length  # the clamped end's sensor reads nothing


def test_a_stream_of_ambient_records_names_the_tip_mass_at_its_epoch(tmp_path, capsys):
    d = tmp_path / "monitoring"
    d.mkdir()
    for i, b in enumerate([BASE, BASE, BASE.with_mass(BASE.length, 0.12)]):
        rec = ambient_records(transfer_modal_data(b, 4, X), 200.0, 60.0, damping=0.01,
                              noise=0.03, seed=i)
        write_records(rec, d / f"e{i}.csv")
    assert main(["track", "--stream", str(d), "--band", "1", "90", "--journal",
                 str(tmp_path / "j.jsonl"), "--json"]) == 0
    recs = [json.loads(s) for s in capsys.readouterr().out.splitlines()]
    assert [r["model"] for r in recs] == ["cantilever", "cantilever", "cantilever_tip_mass"]
    assert recs[2]["searched"] and abs(recs[2]["added_mass"]["mass"] - 0.12) < 0.012
    assert all(r["noise"]["sources"]["freq"] == "file" for r in recs)  # the SSI's own
