"""The command line: exit codes, JSON on stdout, one-line errors."""

import json
import os
import subprocess
import sys

import pytest

from tvsid.cli import main


def test_demo_json_timeline(tmp_path, capsys):
    assert main(["demo", "--json", "--plots", str(tmp_path / "plots")]) == 0
    data = json.loads(capsys.readouterr().out)
    keys = {"epoch", "model", "J", "evaluations", "searched", "EF", "seconds", "truth"}
    assert len(data["timeline"]) == 12 and all(keys <= set(r) for r in data["timeline"])
    assert (tmp_path / "plots" / "timeline.png").exists()


def test_help_lists_every_subcommand():
    run = subprocess.run([sys.executable, "-m", "tvsid", "--help"], capture_output=True,
                         text=True)
    assert run.returncode == 0
    for name in ["demo", "paper", "identify", "track", "gap", "gap-bench", "modes", "bench"]:
        assert name in run.stdout


def test_unknown_arguments_exit_2():
    run = subprocess.run([sys.executable, "-m", "tvsid", "demo", "--bogus"],
                         capture_output=True, text=True)
    assert run.returncode == 2 and "Traceback" not in run.stderr


def test_paper_fig8_json(capsys):
    assert main(["paper", "fig8", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {r["model"] for r in data["frequencies"]} == {
        "cantilever", "supported", "clamped_supported"}
    assert all(abs(r["relative_difference"]) < 0.01 for r in data["frequencies"])
    assert all(abs(r["paper"] - r["computed"]) < 0.002 for r in data["cantilever_mode_1"])


def test_paper_fig8_text(capsys):
    assert main(["paper", "fig8"]) == 0
    assert "2.6996" in capsys.readouterr().out


@pytest.fixture(scope="module")
def measured_files(tmp_path_factory):
    import numpy as np

    from models.measured.io import write_modal
    from models.modal import corrupt
    from models.space import SENSOR_FRACTIONS, beam_space
    from models.transfer import transfer_modal_data

    d = tmp_path_factory.mktemp("measured")
    kb = beam_space()
    x = np.asarray(SENSOR_FRACTIONS) * kb["structure"].get("length")
    out = {}
    for name in ("supported_added_mass", "clamped_spring_supported", "cantilever_tip_mass"):
        md = corrupt(transfer_modal_data(kb[name].get("beam"), 5, x), 2, seed=3)
        out[name] = d / f"{name}.uff"
        write_modal(md, out[name])
    write_modal(md.without_shapes(), d / "freq_only.json")
    out["freq_only"] = d / "freq_only.json"
    kb.save(d / "space.toml")
    out["space"] = d / "space.toml"
    return out


def test_identify_json_keys(measured_files, capsys):
    assert main(["identify", "--measured", str(measured_files["supported_added_mass"]),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"model", "boundary", "added_mass", "J", "evaluations", "exact", "path"} <= set(out)
    assert out["model"] == "supported_added_mass" and out["exact"]
    assert out["boundary"] == {"left": "pinned", "right": "pinned"}
    assert out["added_mass"]["mass"] == pytest.approx(0.1, rel=0.15)
    assert out["added_mass"]["position"] == pytest.approx(0.619 * 1.20015, abs=0.1)
    assert out["path"] == ["structure", "supported", "supported_added_mass"]
    # the statistical judgement's keys (issue 13)
    assert {"noise", "chi2", "dof", "p_value", "probabilities", "equivalent",
            "fit_evaluations"} <= set(out)
    assert out["noise"]["source"] == "prior" and out["noise"]["freq"] > 0
    assert out["J"] == out["chi2"] and out["dof"] > 0 and 0 <= out["p_value"] <= 1
    assert abs(sum(out["probabilities"].values()) - 1) < 1e-9
    assert max(out["probabilities"], key=out["probabilities"].get) == out["model"]
    assert out["fit_evaluations"] > out["evaluations"]
    assert out["added_mass"]["mass_std"] > 0 and out["added_mass"]["position_std"] > 0
    assert main(["identify", "--measured", str(measured_files["supported_added_mass"]),
                 "--noise-freq", "0.02", "--noise-shape", "0.02", "--alpha", "0.05"]) == 0
    text = capsys.readouterr().out
    assert "as stated" in text and "probability:" in text and "±" in text


def test_identify_outside_the_space_and_from_a_kb_file(measured_files, capsys):
    # the noise stated: estimated from the best model's own residual, its fit is no test
    assert main(["identify", "--measured", str(measured_files["clamped_spring_supported"]),
                 "--space", str(measured_files["space"]), "--strategy", "exhaustive",
                 "--noise-freq", "0.02", "--noise-shape", "0.02", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "cantilever" and out["exact"] is False and out["evaluations"] == 5
    assert out["p_value"] < 0.01 and out["noise"]["source"] == "stated"
    assert main(["identify", "--measured", str(measured_files["clamped_spring_supported"]),
                 "--objective", "relative", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "cantilever" and out["exact"] is False and out["chi2"] is None


def test_identify_frequency_only_tip_mass(measured_files, capsys):
    assert main(["identify", "--measured", str(measured_files["freq_only"]), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "cantilever_tip_mass"
    assert out["added_mass"]["mass"] == pytest.approx(0.1, rel=0.15)


@pytest.mark.parametrize("args", [
    ["identify", "--measured", "no/such/file.uff"],
    ["identify", "--measured", "x.txt"],
    ["identify", "--measured", "PLACEHOLDER", "--space", "nowhere.toml"],
    ["identify", "--measured", "PLACEHOLDER", "--space", "bridge"],
])
def test_identify_bad_input_exits_2_with_one_line(args, measured_files):
    args = [str(measured_files["cantilever_tip_mass"]) if a == "PLACEHOLDER" else a
            for a in args]
    run = subprocess.run([sys.executable, "-m", "tvsid", *args], capture_output=True, text=True)
    assert run.returncode == 2, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and "Traceback" not in run.stderr
    assert run.stdout == ""


def test_identify_positions_outside_the_beam(tmp_path):
    import numpy as np

    from models.measured.io import write_modal
    from models.modal import ModalData

    path = tmp_path / "far.json"
    write_modal(ModalData([2.7, 17.0], np.eye(3)[:, :2], [0.0, 1.0, 5.0]), path)
    run = subprocess.run([sys.executable, "-m", "tvsid", "identify", "--measured", str(path)],
                         capture_output=True, text=True)
    assert run.returncode == 2 and "outside the beam" in run.stderr


def test_paper_search_json(capsys):
    assert main(["paper", "search", "--trials", "3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {r["strategy"] for r in data["rows"]} == {"best-first", "hill-climb", "exhaustive"}


def test_paper_fig10_json(tmp_path, capsys):
    assert main(["paper", "fig10", "--trials", "1", "--json", "--plot", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    old = {"structure", "ef_model_and_parameter_id", "ef_parameter_id_only"}
    assert len(data["rows"]) == 6 and all(old <= set(r) for r in data["rows"])
    assert (tmp_path / "fig10.png").exists()  # the full rows: tests/tvsid/test_paper.py


@pytest.fixture(scope="module")
def stream(tmp_path_factory):
    from models.measured.io import write_modal
    from tvsid.demo import scenario_measurements

    d = tmp_path_factory.mktemp("stream")
    for i, (_, _, _, _, m) in enumerate(scenario_measurements(seed=1)[:4]):
        write_modal(m, d / f"epoch{i:02d}.uff")
    (d / "epoch01b.uff").write_text("not a universal file")
    return d


def test_track_json_lines_and_skips_bad_files(stream, tmp_path):
    journal = tmp_path / "j.jsonl"
    run = subprocess.run([sys.executable, "-m", "tvsid", "track", "--stream", str(stream),
                          "--journal", str(journal), "--json"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    lines = [json.loads(x) for x in run.stdout.splitlines()]
    assert len(lines) == 5 and "skipped" in run.stderr
    good = [r for r in lines if "error" not in r]
    keys = {"epoch", "file", "model", "boundary", "added_mass", "J", "evaluations", "searched"}
    assert all(keys <= set(r) for r in good)
    assert [r["model"] for r in good] == ["cantilever"] * 2 + ["cantilever_tip_mass"] * 2
    assert journal.read_text().count("\n") == 6  # the header and five epochs


def test_track_resume_continues(stream, tmp_path):
    journal = tmp_path / "j.jsonl"
    args = [sys.executable, "-m", "tvsid", "track", "--stream", str(stream), "--journal",
            str(journal), "--json"]
    subprocess.run(args, capture_output=True, text=True, check=True)
    lines = journal.read_text().splitlines(keepends=True)
    journal.write_text("".join(lines[:3]) + lines[3][:30])  # header, 2 epochs, a kill in 3
    run = subprocess.run(args + ["--resume"], capture_output=True, text=True)
    assert run.returncode == 0 and "resuming after epoch 2" in run.stderr
    epochs = [json.loads(x)["epoch"] for x in journal.read_text().splitlines()[1:]]
    assert epochs == [1, 2, 3, 4, 5]


def test_track_missing_stream_exits_2(tmp_path):
    run = subprocess.run([sys.executable, "-m", "tvsid", "track", "--stream",
                          str(tmp_path / "none")], capture_output=True, text=True)
    assert run.returncode == 2 and "no such file or folder" in run.stderr


def test_bench_report_table_and_json(capsys):
    assert main(["bench", "--only", "models", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [r["area"] for r in report["table"]] == ["models"] * 3
    for r in report["table"]:
        assert r["value"] > 0 and r["baseline_value"] > 0
        assert r["ratio"] == pytest.approx(r["value"] / r["baseline_value"])
    assert set(report["seconds"]) == {"models"}
    assert main(["bench", "--only", "nothing"]) == 2  # argparse's refusal, returned


def test_blas_runs_on_one_thread_unless_the_user_says(monkeypatch):
    # (numpy and scipy's BLAS loaded: a library loaded later reads the environment)
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_info, threadpool_limits

    from tvsid import cli

    for name in cli.BLAS_THREADS:
        monkeypatch.delenv(name, raising=False)
    with threadpool_limits(2, user_api="blas"):
        cli._one_blas_thread()
        assert all(os.environ[name] == "1" for name in cli.BLAS_THREADS)
        assert {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"} == {1}
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")  # the user's choice stands
    monkeypatch.delenv("OMP_NUM_THREADS")
    with threadpool_limits(2, user_api="blas"):
        cli._one_blas_thread()
        assert "OMP_NUM_THREADS" not in os.environ
        assert {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"} == {2}


def test_the_progress_bars_start_no_monitor_thread():
    # tqdm's monitor thread would keep the diagnosis's candidates on one core (search.forked
    # forks only where no other thread runs)
    import threading

    from tqdm import tqdm

    from tvsid.cli import _bars

    if tqdm.monitor is not None:  # an earlier bar's, in this process
        tqdm.monitor.exit()
        tqdm.monitor = None
    before = threading.active_count()
    bar = _bars()(total=3, disable=False, file=open(os.devnull, "w"))  # noqa: SIM115
    bar.update(1)
    assert threading.active_count() == before
    bar.close()
