"""FRFs -> modes: UFF 58/58b through pyuff, LSCF/LSFD extraction, guards, bad files.

The FRFs are synthesised by a direct frequency-response solve of a 100-element Timoshenko
model with damping, 1% complex noise on every spectral line, then written and read as
UFF 58; the reference modes are that model's own eigensolution (undamped, or the complex
state-space one for non-proportional damping).  What is checked is the extraction.
"""

from pathlib import Path

import numpy as np
import pytest
import pyuff
import scipy.linalg

from models.beam import Beam, assemble
from models.measured.ema import ExtractionError, extract, extract_modes
from models.measured.frf import FRFs, frf_of, rayleigh, read_frf, write_frf
from models.measured.io import read_modal
from models.modal import ModalDataError, mac

SAMPLES = Path(__file__).parents[3] / "shared" / "data" / "uff-samples"
needs_samples = pytest.mark.skipif(not SAMPLES.is_dir(), reason="shared/ UFF samples absent")

BEAM = Beam(length=1.0, width=0.025, height=0.006, youngs_modulus=70e9, density=2700)
NODES = np.linspace(0, 1.0, 101)
SENSORS = NODES[10::10]  # 10 accelerometers, x = 0.1..1.0 m
FREQ = np.arange(2.0, 420.0, 0.05)


def _truth(fe, n=5):
    w2, V = scipy.linalg.eigh(fe.K, fe.M)
    return np.sqrt(w2[:n]) / (2 * np.pi), fe.interpolation(SENSORS) @ V[:, :n]


@pytest.fixture(scope="module")
def cantilever():
    fe = assemble(BEAM, 100, theory="timoshenko", nodes=NODES)
    f0, shapes = _truth(fe)
    C = rayleigh(fe.M, fe.K, 0.01, f0[0], f0[4])
    frfs = frf_of(fe, SENSORS, 1.0, FREQ, C=C, noise=0.01, rng=7)
    return fe, f0, shapes, frfs


@pytest.mark.parametrize("binary", [False, True], ids=["58", "58b"])
def test_first_five_modes_through_uff58(cantilever, tmp_path, binary):
    _, f0, shapes, frfs = cantilever
    path = tmp_path / "frf.uff"
    write_frf(frfs, path, binary=binary)
    back = read_frf(path)
    assert np.allclose(back.H, frfs.H, rtol=1e-9, atol=0)  # %20.11e in ASCII
    assert back.reference == (10, 3) and back.driving_point == 9
    e = extract(back, (3.0, 400.0), n_modes=5)
    md = e.modal
    assert np.all(abs(md.frequencies_hz / f0 - 1) < 0.005)
    assert np.all(np.diag(mac(md.shapes, shapes)) > 0.98)
    assert np.all(e.uncertainty_hz < 0.005 * f0) and np.all(e.correlation > 0.99)
    # Rayleigh damping: zeta = a/(2w) + b w/2 with 1% at modes 1 and 5, less between
    assert md.damping_ratios[0] == pytest.approx(0.01, rel=0.15)
    assert md.damping_ratios[4] == pytest.approx(0.01, rel=0.15)
    assert np.all(md.damping_ratios[1:4] < 0.01)


def test_receptance_and_mobility_files_are_converted(cantilever, tmp_path):
    _, _, _, frfs = cantilever
    half = len(frfs.nodes) // 2
    parts = []
    for k, form in enumerate(["receptance", "mobility"]):
        rows = slice(0, half) if k == 0 else slice(half, None)
        part = FRFs(frfs.frequencies_hz, frfs.H[rows], frfs.nodes[rows],
                    frfs.positions[rows], frfs.reference)
        write_frf(part, tmp_path / f"{form}.uff", form=form)
        parts.append(tmp_path / f"{form}.uff")
    back = read_frf(parts)
    assert back.converted_from == ("mobility", "receptance")
    assert np.allclose(back.H, frfs.H, rtol=1e-9)


def test_modes_read_directly_from_a_file_of_frfs(cantilever, tmp_path):
    _, f0, _, frfs = cantilever
    write_frf(frfs, tmp_path / "frf.uff")
    md = read_modal(tmp_path / "frf.uff", band=(3.0, 400.0), n_modes=5)
    assert np.all(abs(md.frequencies_hz / f0 - 1) < 0.005)


def test_non_proportional_damping(tmp_path):
    """A dashpot at 0.3 L makes the modes complex; the truth is the state-space solution."""
    fe = assemble(BEAM, 100, theory="timoshenko", nodes=NODES)
    f0, _ = _truth(fe)
    C = rayleigh(fe.M, fe.K, 0.002, f0[0], f0[4])
    t = fe.interpolation([0.3])[0]
    C = C + 3.0 * np.outer(t, t)  # 3 N s/m: zeta of 1-5% on the first modes
    n = fe.n_dof
    A = np.block([[C, fe.M], [fe.M, np.zeros_like(fe.M)]])
    B = np.block([[fe.K, np.zeros_like(fe.K)], [np.zeros_like(fe.M), -fe.M]])
    lam, psi = scipy.linalg.eig(-B, A)
    keep = np.flatnonzero(lam.imag > 1e-6)
    keep = keep[np.argsort(abs(lam[keep]))][:5]
    lam = lam[keep]
    modes = fe.interpolation(SENSORS) @ psi[:n, keep]
    phase = np.angle(modes * np.exp(-1j * np.angle(modes[-1])))
    assert np.max(abs(np.sin(phase))) > 0.01  # the modes are complex, not real
    frfs = frf_of(fe, SENSORS, 1.0, FREQ, C=C, noise=0.01, rng=3)
    write_frf(frfs, tmp_path / "damped.uff")
    e = extract(read_frf(tmp_path / "damped.uff"), (3.0, 400.0), n_modes=5)
    fn, zeta = abs(lam) / (2 * np.pi), -lam.real / abs(lam)
    assert np.all(abs(e.modal.frequencies_hz / fn - 1) < 0.005)
    assert e.modal.damping_ratios == pytest.approx(zeta, rel=0.1)
    assert np.all(np.diag(mac(e.modal.shapes, modes)) > 0.98)


def test_guards_name_the_band(cantilever):
    _, f0, _, frfs = cantilever
    with pytest.raises(ExtractionError, match=r"8 modes asked for, 5 stable in the band 3-400"):
        extract(frfs, (3.0, 400.0), n_modes=8)
    with pytest.raises(ExtractionError, match=r"no stable pole within 10% of 200 Hz "
                                              r"\(180-220 Hz\) in the band 3-400 Hz"):
        extract(frfs, (3.0, 400.0), near=[f0[0], 200.0])
    picked = extract_modes(frfs, (3.0, 400.0), near=[f0[1], f0[3]])
    assert picked.frequencies_hz == pytest.approx(f0[[1, 3]], rel=0.005)
    with pytest.raises(ExtractionError, match="must lie inside the FRFs' axis"):
        extract(frfs, (0.5, 400.0))
    noise = FRFs(frfs.frequencies_hz, np.random.default_rng(0).standard_normal(frfs.H.shape)
                 * (1 + 1j), frfs.nodes, frfs.positions, frfs.reference)
    with pytest.raises(ExtractionError, match="band 3-400 Hz"):
        extract(noise, (3.0, 400.0), n_modes=3)


def _write58(path, rows, coords=True, over=None):
    sets = []
    if coords:
        n = np.array([r[0] for r in rows])
        sets.append(pyuff.prepare_15(node_nums=n, def_cs=np.ones(n.size, int),
                                     disp_cs=np.ones(n.size, int), color=np.ones(n.size, int),
                                     x=n * 0.1, y=0.0 * n, z=0.0 * n, return_full_dict=True))
    for node, x, data in rows:
        d = dict(binary=0, func_type=4, rsp_node=node, rsp_dir=3, ref_node=1, ref_dir=3,
                 ord_data_type=6, num_pts=x.size, abscissa_spacing=1, abscissa_min=x[0],
                 abscissa_inc=x[1] - x[0], abscissa_spec_data_type=18,
                 ordinate_spec_data_type=12, orddenom_spec_data_type=13, data=data, x=x,
                 id1="t", rsp_ent_name="b", ref_ent_name="b", ver_num=0, load_case_id=0,
                 z_axis_value=0.0, z_axis_spec_data_type=0)
        d.update((over or {}).get(node, {}))
        sets.append(pyuff.prepare_58(**d))
    pyuff.UFF(str(path)).write_sets(sets, mode="overwrite")
    return path


def _line(n=64, f0=1.0):
    x = f0 + 0.5 * np.arange(n)
    return x, (1 + 1j) / (x + 1.0)


def test_malformed_files_name_the_file(tmp_path):
    x, h = _line()
    a = _write58(tmp_path / "a.uff", [(1, x, h)])
    b = _write58(tmp_path / "b.uff", [(2, *_line(64, 2.0))])
    with pytest.raises(ModalDataError, match=r"b\.uff: dataset 58 #1 \(node 2\) has another "
                                             r"frequency axis .* than .*a\.uff"):
        read_frf([a, b])
    bad = h.copy()
    bad[5] = 0.0  # pyuff writes NaN as 0; put it in the text as a logger would
    nan = _write58(tmp_path / "nan.uff", [(1, x, bad)])
    text = nan.read_text().replace("   0.00000000000e+00" * 2, f"{'NaN':>20}" * 2, 1)
    nan.write_text(text)
    with pytest.raises(ModalDataError, match=r"nan\.uff: dataset 58 #1 .* NaN or infinite "
                                             r"values at 3.5 Hz"):
        read_frf(nan)
    with pytest.raises(ModalDataError, match=r"noref\.uff: .* no reference"):
        read_frf(_write58(tmp_path / "noref.uff", [(1, x, h)], over={1: dict(ref_node=0,
                                                                           ref_dir=0)}))
    with pytest.raises(ModalDataError, match=r"tworef\.uff: FRFs of 2 references and 2 "
                                             r"responses \(MIMO\)"):
        read_frf(_write58(tmp_path / "tworef.uff", [(1, x, h), (2, x, h)],
                          over={2: dict(ref_node=2)}))
    with pytest.raises(ModalDataError, match=r"dirs\.uff: FRFs in directions \[2, 3\]"):
        read_frf(_write58(tmp_path / "dirs.uff", [(1, x, h), (2, x, h)],
                          over={2: dict(rsp_dir=2)}))
    with pytest.raises(ModalDataError, match=r"real\.uff: .* real-valued ordinates"):
        read_frf(_write58(tmp_path / "real.uff", [(1, x, h.real)], over={1: dict(
            ord_data_type=4)}))
    with pytest.raises(ModalDataError, match=r"unit\.uff: .* ordinate data type 1 is not"):
        read_frf(_write58(tmp_path / "unit.uff", [(1, x, h)],
                          over={1: dict(ordinate_spec_data_type=1)}))
    with pytest.raises(ModalDataError, match=r"twice\.uff: two FRFs for node 1"):
        read_frf(_write58(tmp_path / "twice.uff", [(1, x, h), (1, x, h)]))
    with pytest.raises(ModalDataError, match=r"nocoord\.uff: node\(s\) \[1\] have no "
                                             r"coordinates"):
        read_frf(_write58(tmp_path / "nocoord.uff", [(1, x, h)], coords=False))
    assert read_frf(tmp_path / "nocoord.uff", positions={1: 0.25}).positions.tolist() == [0.25]
    with pytest.raises(ModalDataError, match=r"modes\.uff: no dataset 58"):
        from models.measured.io import write_uff
        from models.modal import ModalData

        write_uff(ModalData([1.0], [[1.0]], [0.5]), tmp_path / "modes.uff")
        read_frf(tmp_path / "modes.uff")


@needs_samples
@pytest.mark.parametrize("name", ["Sample_UFF58_ascii.uff", "Sample_UFF58b_bin.uff"])
def test_real_uff58_exports_are_read_and_refused_for_what_they_are(name):
    """The samples hold a microphone's time record (function type 1), not an FRF."""
    with pytest.raises(ModalDataError, match=rf"{name}: dataset 58 #1 \(response node 0 dir "
                                             rf"1\) is function type 1 \(time response\)"):
        read_frf(SAMPLES / name)


def test_lscf_needs_lines_on_multiples_of_the_spacing(cantilever):
    """sdypy pads the lines below the first itself and can shift every pole by one line;
    extract pads exactly, so it refuses an axis it cannot pad."""
    _, _, _, frfs = cantilever
    shifted = FRFs(frfs.frequencies_hz + 0.013, frfs.H, frfs.nodes, frfs.positions,
                   frfs.reference)
    with pytest.raises(ExtractionError, match=r"multiples of the spacing \(0\.05 Hz\); the "
                                              r"axis starts at 2\.013 Hz"):
        extract(shifted, (3.0, 400.0))


def test_an_axis_written_as_values_is_snapped_to_its_grid(tmp_path):
    """pyuff writes an uneven abscissa as values with 6 significant digits: 1/6.98 Hz
    lines come back as 2.00573, 2.149, 2.29226 ... (up to 5e-6 off), which LSCF refused.
    Within the file's precision they are snapped to the grid, and the report says so."""
    fe = assemble(BEAM, 60)
    sensors = np.linspace(0.2, 1.0, 5)
    df = 1 / 6.98
    freq = df * np.arange(14, 2800)
    frfs = frf_of(fe, sensors, 1.0, freq, C=rayleigh(fe.M, fe.K, 0.01, 5, 300), noise=0.005,
                  rng=2)
    rows = [(j + 1, freq, frfs.H[j]) for j in range(5)]
    path = _write58(tmp_path / "values.uff", rows,
                    over={j + 1: {"abscissa_spacing": 0, "abscissa_inc": 0.0, "ref_node": 5}
                          for j in range(5)})
    back = read_frf(path, positions=dict(zip(range(1, 6), sensors, strict=True)))
    assert 0 < np.max(abs(back.frequencies_hz / freq - 1)) < 1e-5  # as the file holds it
    e = extract(back, (20.0, 380.0), n_modes=4)
    assert e.axis["spacing_hz"] == pytest.approx(df, rel=1e-8)  # from 6-digit values
    assert e.axis["first_line"] == 14 and 0 < e.axis["max_shift_hz"] < 2e-3
    f_true = np.sqrt(scipy.linalg.eigh(fe.K, fe.M, eigvals_only=True)[1:5]) / (2 * np.pi)
    np.testing.assert_allclose(e.modal.frequencies_hz, f_true, rtol=1e-3)
    assert "snapped" in __import__("tvsid.modesreport").modesreport.format_extraction(e)


def test_a_band_from_0_hz_is_extracted_on_the_default_band(tmp_path):
    # a test's FRFs often start at the 0 Hz line; the default band (all of it) found no
    # stable pole there, the accelerance's conversion dividing by omega^2 at 0 Hz
    fe = assemble(BEAM, 100, theory="timoshenko")
    fn, _ = _truth(fe)
    freq = np.arange(0.0, 420.0, 0.05)
    C = rayleigh(fe.M, fe.K, 0.01, fn[0], fn[4])
    frfs = frf_of(fe, SENSORS, BEAM.length, freq, C=C, noise=0.01, rng=2)
    write_frf(frfs, tmp_path / "from0.uff")
    e = extract(read_frf(tmp_path / "from0.uff"))
    assert e.band[0] == pytest.approx(0.05)
    assert np.allclose(e.modal.frequencies_hz[:5], fn, rtol=2e-3)


def _weak_fundamental(scale):
    """FRFs by modal superposition: 7 modes to 1.7 kHz on 0.25 Hz lines, the first at
    14.6 Hz with a modal constant ``scale`` times the others' (a low fundamental beside
    strong higher modes), 2% noise."""
    from models.measured.frf import frf_of_modes

    fn = np.array([14.6, 93.9, 262.0, 515.0, 850.0, 1270.0, 1700.0])
    phi = 0.3 * np.sin((np.arange(1, 8) - 0.5) * np.pi * SENSORS[:, None])
    phi[:, 0] *= scale
    return fn, frf_of_modes(fn, phi, phi[6], 0.005, np.arange(0.0, 1600.25, 0.25), SENSORS,
                            noise=0.02, rng=3)


def test_every_peak_above_three_rms_becomes_a_mode():
    # at LSCF orders up to 40 over 0-1600 Hz the 14.6 Hz fundamental was missed without
    # a word (93.9 Hz came first); its peak stands over 3 times the FRFs' RMS, so it is
    # sought again on its own window
    from models.measured.ema import PEAK_RATIO, _peaks

    fn, frfs = _weak_fundamental(0.6)
    low = [p for p in _peaks(frfs.H, frfs.frequencies_hz, (0.25, 1600)) if p[0] < 20]
    assert low and low[0][1] > PEAK_RATIO  # the test's premise: a peak above 3 RMS
    e = extract(frfs, max_order=20)
    md = e.modal
    assert md.n_modes == 6 and e.set_aside == ()
    # the fundamental spans less than a line (half-power band 0.15 Hz on 0.25 Hz lines):
    # within its reported standard deviation, the others within 0.2%
    assert abs(md.frequencies_hz[0] - fn[0]) < 2 * md.frequency_std[0]
    assert np.allclose(md.frequencies_hz[1:], fn[1:6], rtol=2e-3)
    phi = np.sin((np.arange(1, 7) - 0.5) * np.pi * SENSORS[:, None])
    assert np.all(np.diag(mac(md.shapes, phi)) > 0.98)


def test_a_mode_that_fails_its_checks_is_set_aside_with_its_reason():
    # a weak fundamental (its constant 0.5 of the others', peaks under the RMS) is fitted
    # poorly: with every mode asked for it is set aside, named, and the others returned;
    # asked for by number it is an error
    fn, frfs = _weak_fundamental(0.5 / 3)
    e = extract(frfs)
    assert np.allclose(e.modal.frequencies_hz[-5:], fn[1:6], rtol=2e-3)
    assert [a["kind"] for a in e.set_aside] == ["fit"]
    assert e.set_aside[0]["frequency_hz"] == pytest.approx(fn[0], rel=0.01)
    assert "rebuilt FRFs match the measured ones only to" in e.set_aside[0]["reason"]
    assert e.to_dict()["set_aside"] == list(e.set_aside)
    with pytest.raises(ExtractionError, match="only to"):
        extract(frfs, near=list(fn[:3]))


def test_roving_hammer_sets_read_like_roving_accelerometer_ones(cantilever, tmp_path):
    # a roving hammer: one accelerometer (at the tip, node 10, mounted upside down: -z)
    # and the force at every point, one file per hit; by reciprocity H(tip, j) = H(j, tip)
    _, f0, shapes, frfs = cantilever
    files = []
    for k, node in enumerate(frfs.nodes):
        d = dict(binary=0, func_type=4, rsp_node=10, rsp_dir=-3, ref_node=int(node),
                 ref_dir=3, ord_data_type=6, num_pts=FREQ.size, abscissa_spacing=1,
                 abscissa_min=FREQ[0], abscissa_inc=FREQ[1] - FREQ[0],
                 abscissa_spec_data_type=18, ordinate_spec_data_type=12,
                 orddenom_spec_data_type=13, data=-frfs.H[k], x=FREQ, id1="hit",
                 rsp_ent_name="b", ref_ent_name="b", ver_num=0, load_case_id=0,
                 z_axis_value=0.0, z_axis_spec_data_type=0)
        n = frfs.nodes
        sets = [pyuff.prepare_15(node_nums=n, def_cs=np.ones(n.size, int),
                                 disp_cs=np.ones(n.size, int), color=np.ones(n.size, int),
                                 x=frfs.positions, y=0.0 * n, z=0.0 * n,
                                 return_full_dict=True), pyuff.prepare_58(**d)]
        files.append(tmp_path / f"hit{node}.uff")
        pyuff.UFF(str(files[-1])).write_sets(sets, mode="overwrite")
    back = read_frf(files)
    assert back.reference == (10, 3) and back.driving_point == 9
    assert back.nodes.tolist() == frfs.nodes.tolist()
    assert np.allclose(back.H, frfs.H, rtol=1e-9, atol=0)
    md = extract(back, (3.0, 400.0), n_modes=5).modal
    assert np.all(abs(md.frequencies_hz / f0 - 1) < 0.005)
    assert np.all(np.diag(mac(md.shapes, shapes)) > 0.98)
