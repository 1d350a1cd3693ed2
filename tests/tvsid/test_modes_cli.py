"""``tvsid modes`` and FRF files given to identify / track / gap as ``--measured``.

The FRFs are of the paper's beam with a 0.15 kg tip mass, from a 120-element Timoshenko
model with Rayleigh damping and 2% spectral noise (not the 20-element Euler models that
are identified); written as binary UFF 58b.
"""

import json

import numpy as np
import pytest
import scipy.linalg

from models.beam import Beam, assemble
from models.measured.frf import frf_of, rayleigh, write_frf
from models.measured.io import read_modal
from models.space import PAPER_BEAM, SENSOR_FRACTIONS
from tvsid.cli import main

BEAM = Beam(**PAPER_BEAM)
L = BEAM.length


@pytest.fixture(scope="module")
def frf_file(tmp_path_factory):
    fe = assemble(BEAM.with_mass(L, 0.15), 120, theory="timoshenko")
    w2 = scipy.linalg.eigh(fe.K, fe.M, eigvals_only=True)[:5]
    f0 = np.sqrt(w2) / (2 * np.pi)
    C = rayleigh(fe.M, fe.K, 0.02, f0[0], f0[4])
    frfs = frf_of(fe, np.array(SENSOR_FRACTIONS) * L, L, np.arange(0.02, 175, 0.02), C=C,
                  noise=0.02, rng=5)
    path = tmp_path_factory.mktemp("frf") / "tip_mass.uff"
    write_frf(frfs, path, binary=True)
    return path, f0


def test_modes_writes_modal_data_that_identify_reads(frf_file, tmp_path, capsys):
    path, f0 = frf_file
    out = tmp_path / "modes.uff"
    assert main(["modes", "--frf", str(path), "--band", "1", "170", "--modes", "5", "--out",
                 str(out), "--plot", str(tmp_path / "plots"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert np.allclose(data["frequencies_hz"], f0, rtol=0.005)
    assert len(data["uncertainty_hz"]) == 5 and data["converted_from"] == ["accelerance"]
    for name in ("stabilization.png", "frf_fit.png", "mode_shapes.png"):
        assert (tmp_path / "plots" / name).stat().st_size > 10_000
    md = read_modal(out)
    assert md.n_modes == 5 and md.damping_ratios is not None
    # the stabilization spread is the frequencies' noise (at least a line's rounding)
    js = tmp_path / "modes.json"
    assert main(["modes", "--frf", str(path), "--band", "1", "170", "--modes", "5", "--out",
                 str(js)]) == 0
    capsys.readouterr()
    std = read_modal(js).frequency_std
    assert np.all(std >= 0.02 / np.sqrt(12) * (1 - 1e-12))
    assert np.allclose(std, np.maximum(data["uncertainty_hz"], 0.02 / np.sqrt(12)))
    assert main(["identify", "--measured", str(js), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["model"] == "cantilever_tip_mass"
    # both from the extraction: the spread over orders, the FRFs' misfit near each mode
    assert got["noise"]["sources"] == {"freq": "file", "shape": "file"}
    assert main(["identify", "--measured", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["model"] == "cantilever_tip_mass"


def test_identify_and_gap_take_the_frf_file_itself(frf_file, tmp_path, capsys):
    path, _ = frf_file
    assert main(["identify", "--measured", str(path), "--band", "1", "170", "--modes", "5",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "cantilever_tip_mass" and out["probabilities"][out["model"]] > 0.99
    assert out["added_mass"]["mass"] == pytest.approx(0.15, rel=0.05)
    # the frequencies' noise is the stabilization spread (~0.015%): at that precision the
    # Euler-Bernoulli models' want of shear (the FRFs are a Timoshenko beam's) shows, and
    # is the beam theory's own discrepancy, estimated beside the noise (its shear part
    # growing with the mode), not a missing effect
    assert out["noise"]["sources"]["freq"] == "file" and out["noise"]["freq"] < 1e-3
    disc = out["noise"]["discrepancy"]
    assert disc["source"] == "prior" and disc["per_mode"][4] > disc["per_mode"][0]
    assert out["exact"] and out["testable"] and not out["outside_space"]
    beam = tmp_path / "beam.toml"
    beam.write_text("[beam]\n" + "".join(f"{k} = {v}\n" for k, v in PAPER_BEAM.items()))
    assert main(["gap", "--beam", str(beam), "--measured", str(path), "--band", "1", "170",
                 "--modes", "5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    # the FRFs are a Timoshenko beam's with a tip mass: at the stabilization spread's
    # precision the mass alone does not pass; the mass at the tip with a softening (shear,
    # or a root flexibility that mimics it) does
    # (or a mass with rotary inertia, which softens the higher modes as shear does)
    assert {"added_mass", "rotary_mass"} & set(d["effect"].split("+"))
    assert d["noise"]["sources"]["freq"] == "file"
    where = d["location"] if d["location"] is not None else next(
        v for k, v in d["parameters"].items() if k.endswith("position (m)"))
    assert where == pytest.approx(L, abs=0.02 * L)


def test_modes_text_and_bad_input(frf_file, tmp_path, capsys):
    path, _ = frf_file
    assert main(["modes", "--frf", str(path), "--band", "1", "170"]) == 0
    text = capsys.readouterr().out
    assert "stable at" in text and text.count(" orders ") == 5
    assert main(["modes", "--frf", str(path), "--band", "1", "170", "--modes", "9"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "9 modes asked for" in err and "band 1-170" in err
    assert main(["modes", "--frf", str(tmp_path / "none.uff")]) == 2
    assert "none.uff: cannot read" in capsys.readouterr().err


def test_track_takes_frf_files(frf_file, tmp_path, capsys):
    path, _ = frf_file
    assert main(["track", "--stream", str(path), "--band", "1", "170", "--modes", "5",
                 "--journal", str(tmp_path / "j.jsonl"), "--json"]) == 0
    rec = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rec["model"] == "cantilever_tip_mass" and rec["file"] == str(path)
