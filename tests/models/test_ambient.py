"""Modes from ambient records (models.measured.ambient): SSI-cov on synthetic records of
exact beam modes (transfer matrices), read from CSV and UFF 58 type 1 alike, and bad
records refused in one line."""

import numpy as np
import pytest

from models.beam import Beam
from models.measured.ambient import (
    Records,
    ambient_records,
    modes_from_records,
    read_records,
    write_records,
)
from models.modal import ModalDataError
from models.transfer import transfer_modal_data
from tvsid.cli import main

# an aluminium cantilever, E and density off the handbook's: its first four modes
BEAM = Beam(0.9, 0.03, 0.008, 70.3e9, 2690, 0.33, "clamped", "free")
X = np.linspace(0.1, 0.9, 8)
MODES = transfer_modal_data(BEAM, 4, X)  # 8.0, 50, 140, 275 Hz


@pytest.fixture(scope="module")
def records():
    return ambient_records(MODES, 1000.0, 60.0, damping=[0.012, 0.008, 0.006, 0.005],
                           noise=0.05, seed=3)


@pytest.fixture(scope="module")
def found(records):
    return modes_from_records(records, band=(2, 320))


def test_ssi_recovers_four_modes_and_an_uncertainty_that_covers_the_error(found):
    assert found.n_modes == 4
    err = found.frequencies_hz - MODES.frequencies_hz
    assert np.all(abs(err) / MODES.frequencies_hz < 0.005)
    assert np.all(abs(err) <= 3 * found.frequency_std)
    assert np.all(found.frequency_std < 0.02 * found.frequencies_hz)  # and says something
    mac = np.diag(abs(found.shapes.T @ MODES.shapes) ** 2 / np.outer(
        np.sum(found.shapes**2, 0), np.sum(MODES.shapes**2, 0)))
    assert np.all(mac > 0.98)
    assert np.all((found.damping_ratios > 0.002) & (found.damping_ratios < 0.03))


def test_csv_and_uff_time_responses_give_the_same_modes(records, found, tmp_path):
    # 10 s, the band above the fundamental: 500 periods of the second mode
    short = Records(records.data[:10000], records.fs, records.positions, "r")
    a = modes_from_records(read_records(_written(short, tmp_path / "r.csv")), band=(20, 320))
    b = modes_from_records(read_records(_written(short, tmp_path / "r.uff")), band=(20, 320))
    assert a.n_modes == b.n_modes >= 3
    assert np.allclose(a.frequencies_hz, b.frequencies_hz, rtol=1e-9)
    assert np.allclose(a.positions, X) and np.allclose(b.positions, X)


def _written(rec, path):
    write_records(rec, path)
    return path


def test_modes_cli_reads_time_records(records, tmp_path, capsys):
    path = _written(Records(records.data[:10000], records.fs, records.positions, "r"),
                    tmp_path / "r.csv")
    out = tmp_path / "modes.json"
    assert main(["modes", "--time", str(path), "--band", "20", "320", "--out", str(out)]) == 0
    assert "SSI-cov" in capsys.readouterr().out and out.stat().st_size > 100
    assert main(["modes", "--band", "2", "320"]) == 2
    assert "--frf" in capsys.readouterr().err


@pytest.mark.parametrize("bad, message", [
    ("short", "periods of the lowest mode"),
    ("nyquist", "below twice the band's upper end"),
    ("missing", "has 8 values, the header 9 columns"),
    ("text", "is not a number"),
    ("constant", "is constant"),
])
def test_bad_records_are_refused_in_one_line(records, tmp_path, capsys, bad, message):
    rec = Records(records.data[:20000], records.fs, records.positions, "r")
    band = ["--band", "2", "320"]
    if bad == "short":  # 1.5 s: 12 periods of the 8 Hz mode
        rec = Records(records.data[:1500], records.fs, records.positions, "r")
    if bad == "nyquist":
        band = ["--band", "2", "600"]
    if bad == "constant":
        data = rec.data.copy()
        data[:, 3] = 0.25
        rec = Records(data, rec.fs, rec.positions, "r")
    path = _written(rec, tmp_path / "r.csv")
    if bad in ("missing", "text"):
        lines = path.read_text().splitlines()
        cells = lines[5].split(",")
        lines[5] = ",".join(cells[:-1]) if bad == "missing" else ",".join(cells[:-1] + ["x"])
        path.write_text("\n".join(lines) + "\n")
    assert main(["modes", "--time", str(path), *band]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and "r.csv" in err


def test_a_record_with_no_time_column_is_refused(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("a,0.1,0.2\n0,1,2\n1,2,3\n2,3,4\n")
    with pytest.raises(ModalDataError, match="first column must be 'time'"):
        read_records(p)
