"""Wrong answers without a warning, and crashes, that were found trying tvsid as a new user
would; each test failed before its fix."""

import json
import logging
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from models.beam import Beam, assemble, fe_modal_data
from models.measured.io import write_modal
from models.modal import ModalData, corrupt
from models.space import PAPER_BEAM, SENSOR_FRACTIONS
from models.transfer import transfer_frequencies, transfer_modal_data
from tvsid.cli import main
from tvsid.modelid import identify_model
from tvsid.pipeline import identify


def _off_prototype(**ends):
    # E 0.4% up and density 0.3% down: a truth that is no candidate at its own values
    p = PAPER_BEAM | {"youngs_modulus": PAPER_BEAM["youngs_modulus"] * 1.004,
                      "density": PAPER_BEAM["density"] * 0.997}
    return Beam(**p, **ends)


@pytest.mark.parametrize("sensors", [25, 6])
def test_an_exact_twenty_mode_cantilever_is_named_the_cantilever(sensors, caplog):
    """From a converged FE (300 elements, not the closed form the space uses) with 1%
    noise: was a tip-mass beam, because the closed form invented roots from mode 12."""
    truth = _off_prototype()
    x = (np.linspace(0, 1, sensors) if sensors != 6 else np.asarray(SENSOR_FRACTIONS)) \
        * truth.length
    measured = corrupt(fe_modal_data(assemble(truth, 300), 20, x), 1, seed=3)
    with caplog.at_level(logging.WARNING):
        out = identify_model(measured, "beam")
    assert out.model == "cantilever" and out.exact
    warned = any("20 modes but 6 sensors" in r.message for r in caplog.records)
    assert warned == (sensors == 6)  # more modes than sensors: MAC cannot tell them apart


def test_frequency_only_data_reports_the_models_it_cannot_tell_apart():
    """One frequency of a supported beam, with or without a mass: both explain it (was:
    "supported", exact, alone)."""
    plain = _off_prototype(left="pinned", right="pinned")
    for k, truth in enumerate((plain, plain.with_mass(0.35 * plain.length, 0.25 * plain.mass))):
        f = corrupt(ModalData(transfer_frequencies(truth, 1)), 1, seed=k)  # 1% noise
        out = identify_model(f, "beam")
        assert out.model == "supported" and out.equivalent == ["supported_added_mass"]
    with_shapes = transfer_modal_data(plain, 5, np.asarray(SENSOR_FRACTIONS) * plain.length)
    assert identify_model(corrupt(with_shapes, 2, seed=1), "beam").equivalent == []


def test_a_diagnosed_local_stiffness_loss_goes_through_parameter_identification():
    """Was "segments must start and end at nodes": the a priori mesh had nodes at the
    sensors only, not at the ends of the diagnosed segment."""
    truth = _off_prototype().with_segment(0.50, 0.62, 0.05)
    x = np.linspace(0, truth.length, 9)
    # uniform noise of +-0.5%: a standard deviation of 0.5% / sqrt(3), stated
    out = identify(corrupt(transfer_modal_data(truth, 6, x), 0.5, seed=2), "beam",
                   noise_freq=0.005 / 3**0.5, noise_shape=0.005 / 3**0.5)
    assert out.gap.effect == "local_stiffness_loss"
    assert abs(out.gap.location - 0.56) < 0.1 * truth.length
    assert out.apriori_beam.segments and out.estimate.parameters


def test_a_beam_in_millimetres_is_refused_as_one(tmp_path):
    # the noise estimated off a 1000-fold misfit had answered "none (p = 0.47)"
    spec = tmp_path / "beam.toml"
    spec.write_text('[beam]\nlength = 1200\nwidth = 19\nheight = 4.8\n'
                    'youngs_modulus = 69e9\ndensity = 2710\n')
    truth = Beam(1.2, 0.019, 0.0048, 69.4e9, 2705.0).with_mass(1.2, 0.06)
    write_modal(corrupt(transfer_modal_data(truth, 5, np.linspace(0, 1.2, 7)), 2, seed=1),
                tmp_path / "m.json")
    run = subprocess.run([sys.executable, "-m", "tvsid", "gap", "--beam", str(spec),
                          "--measured", str(tmp_path / "m.json")], capture_output=True,
                         text=True)
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert "millimetres?" in run.stderr and "factor 2" in run.stderr


def test_paper_help_prints_without_a_traceback():
    run = subprocess.run([sys.executable, "-m", "tvsid", "paper", "--help"],
                         capture_output=True, text=True)
    assert run.returncode == 0 and "10% noise" in run.stdout and not run.stderr


def _terminal_ctrl_c():
    # the child starts with Ctrl-C delivered, as from a shell: an ignored SIGINT is
    # inherited through exec, and a test process may hold it ignored for the moment a
    # Dask cluster starts (tvsid.distributed), which made the child run to its end
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_prints_one_line_and_exits_130():
    proc = subprocess.Popen([sys.executable, "-m", "tvsid", "gap-bench", "--cases", "40"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_terminal_ctrl_c)
    time.sleep(4)  # well into the run
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    lines = [x for x in err.splitlines() if x.strip()]
    assert proc.returncode == 130, err
    assert lines[-1] == "tvsid gap-bench: interrupted" and "Traceback" not in err


def test_identify_json_carries_the_equivalent_models(tmp_path, capsys):
    truth = _off_prototype(left="pinned", right="pinned")
    path = tmp_path / "one.json"
    path.write_text(json.dumps({"frequencies_hz": transfer_frequencies(truth, 1).tolist()}))
    assert main(["identify", "--measured", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["equivalent"] == ["supported_added_mass"]


def test_the_measurement_is_an_argument_never_state_in_the_space():
    """Identification asks each model for its response at the measurement's sensors as a
    message argument: the space's own sensors and mode count stay as they were (they were
    overwritten by every measurement, so one measurement's sensors leaked into the next
    one's responses).  Measurements at other sensors, one after the other on one space,
    give what each gives alone on threads (each its own space)."""
    from concurrent.futures import ThreadPoolExecutor

    from models.space import beam_space

    kb = beam_space()
    root = kb["structure"]
    before = (list(root.get("sensor_fractions")), root.get("n_modes"))
    truth = _off_prototype(left="pinned", right="pinned").with_mass(0.4, 0.08)
    grids = [np.linspace(0, truth.length, k) for k in (7, 9, 13)]
    ms = [corrupt(transfer_modal_data(truth, n, x), 1, seed=n) for n, x in
          zip((4, 5, 6), grids, strict=True)]
    serial = [identify_model(m, "beam", kb=kb).J for m in ms]
    assert (list(root.get("sensor_fractions")), root.get("n_modes")) == before
    with ThreadPoolExecutor(3) as pool:
        threaded = list(pool.map(lambda m: identify_model(m, "beam").J, ms))
    assert threaded == serial


def test_sensors_in_any_order_give_the_answer_of_sorted_ones(tmp_path, capsys):
    # positions not increasing crashed identify ("x must be strictly increasing")
    truth = Beam(**(PAPER_BEAM | {"youngs_modulus": PAPER_BEAM["youngs_modulus"] * 1.004}))
    md = corrupt(transfer_modal_data(truth.with_mass(truth.length, 0.13), 4,
                                     np.asarray(SENSOR_FRACTIONS) * truth.length), 2, seed=5)
    order = [3, 0, 5, 1, 4, 2]
    data = md.to_dict()
    shuffled = dict(data, positions=[data["positions"][i] for i in order],
                    shapes=[[row[i] for i in order] for row in data["shapes"]])
    answers = []
    for name, d in (("sorted", data), ("shuffled", shuffled)):
        (tmp_path / f"{name}.json").write_text(json.dumps(d))
        assert main(["identify", "--measured", str(tmp_path / f"{name}.json"), "--json"]) == 0
        answers.append(json.loads(capsys.readouterr().out))
    assert answers[0]["model"] == answers[1]["model"] == "cantilever_tip_mass"
    assert answers[0]["added_mass"] == answers[1]["added_mass"]


def test_one_mode_with_shapes_is_answered(tmp_path, capsys):
    # an IndexError: the supported-mass heuristic read a second mode's node
    truth = Beam(**(PAPER_BEAM | {"left": "pinned", "right": "pinned", "youngs_modulus":
                                  PAPER_BEAM["youngs_modulus"] * 1.004})).with_mass(0.5, 0.05)
    md = corrupt(transfer_modal_data(truth, 1, np.asarray(SENSOR_FRACTIONS) * truth.length),
                 1, seed=3)
    write_modal(md, tmp_path / "one.json")
    assert main(["identify", "--measured", str(tmp_path / "one.json"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] in ("supported", "supported_added_mass")


def test_a_model_the_diagnosis_finds_lacking_is_not_called_exact():
    # issue 22's first case: a clamped beam whose far end rests on a soft spring (20 EI/L^3),
    # 3 modes, 3% / 5% noise not stated, was answered "cantilever, exact: true" beside a
    # gap block naming support_flexibility: one answer, two verdicts
    b = Beam(**(PAPER_BEAM | {"youngs_modulus": PAPER_BEAM["youngs_modulus"] * 1.003}))
    k = 20 * b.EI / b.length**3
    md = corrupt(transfer_modal_data(b.with_spring(b.length, translational=k), 3,
                                     np.asarray(SENSOR_FRACTIONS) * b.length), 3,
                 shape_percent=5, seed=4, distribution="normal")
    out = identify(md, "beam").to_dict()
    assert out["gap"]["effect"] == "support_flexibility"
    assert out["exact"] is False and out["outside_space"] is True
    assert out["gap"]["parameters"]["stiffness (N/m or N m/rad)"] == pytest.approx(k, rel=0.2)
