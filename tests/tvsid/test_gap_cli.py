"""tvsid gap and tvsid gap-bench on the command line."""

import json
import subprocess
import sys

import numpy as np
import pytest

from models.beam import Beam
from models.measured.io import write_modal
from models.modal import corrupt
from models.transfer import transfer_modal_data

SPEC = """[beam]
length = 1.2
width = 0.019
height = 0.0048
youngs_modulus = 69e9
density = 2710
left = "clamped"
right = "free"
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("gap")
    (d / "beam.toml").write_text(SPEC)
    truth = Beam(1.2, 0.019, 0.0048, 69.2e9, 2705).with_mass(0.8, 0.06)  # off the spec
    md = corrupt(transfer_modal_data(truth, 6, np.linspace(0, 1.2, 11)), 0.5, shape_percent=3,
                 seed=4)
    write_modal(md, d / "measured.uff")
    write_modal(md.first(2), d / "two.json")
    return d


def run(*args):
    return subprocess.run([sys.executable, "-m", "tvsid", *map(str, args)],
                          capture_output=True, text=True)


def test_gap_json_has_exactly_the_keys(files, tmp_path):
    r = run("gap", "--beam", files / "beam.toml", "--measured", files / "measured.uff",
            "--noise-shape", "0.03", "--json", "--plot", tmp_path)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) == {"nominal", "modes_used", "gap_before", "where", "effect", "location",
                        "parameters", "gap_after", "shrink_heldout", "ranking", "noise",
                        "probabilities", "equivalent", "uncertainty", "location_interval",
                        "at_bound", "p_value", "evidence_only", "testable",
                        "untestable_reason", "location_likelihood", "location_alternatives",
                        "set_aside"}
    assert out["set_aside"] == []
    assert out["noise"]["sources"] == {"freq": "prior", "shape": "stated"}
    assert abs(sum(out["probabilities"].values()) - 1) < 1e-9 and out["at_bound"] is False
    assert out["effect"] == "added_mass" and out["location"] == pytest.approx(0.8, abs=0.12)
    assert set(out["where"]) == {"modes", "position", "per_mode", "aliased"}
    assert (tmp_path / "gap.png").exists()


@pytest.mark.parametrize(("edit", "message"), [
    (lambda s: s.replace('"free"', '"floating"'), "floating"),
    (lambda s: s.replace("1.2", "-1.2"), "length"),
    (lambda s: s.replace("[beam]", "[bridge]"), "[beam]"),
])
def test_gap_bad_beam_exits_2(files, tmp_path, edit, message):
    bad = tmp_path / "bad.toml"
    bad.write_text(edit(SPEC))
    r = run("gap", "--beam", bad, "--measured", files / "measured.uff")
    assert r.returncode == 2 and message in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and r.stdout == ""


def test_gap_too_few_modes_and_positions_outside(files, tmp_path):
    # two modes: nothing to hold out, judged by the evidence alone (was refused)
    r = run("gap", "--beam", files / "beam.toml", "--measured", files / "two.json")
    assert r.returncode == 0 and "the evidence alone decides" in r.stdout, r.stderr
    r = run("gap", "--beam", files / "beam.toml", "--measured", files / "two.json",
            "--holdout", "1")
    assert r.returncode == 2 and "three modes" in r.stderr
    short = tmp_path / "short.toml"
    short.write_text(SPEC.replace("length = 1.2", "length = 0.5"))
    r = run("gap", "--beam", short, "--measured", files / "measured.uff")
    assert r.returncode == 2 and "outside the beam" in r.stderr


@pytest.mark.slow
def test_gap_bench_small(tmp_path):
    r = run("gap-bench", "--suite", "library", "--cases", "3", "--seed", "1", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["cases"] == 3 and "confusion" in out and len(out["records"]) == 3



def test_two_modes_plot_and_give_a_location_likelihood(files, tmp_path):
    """With nothing held out the ranking panel shows the probabilities (it drew the
    held-out gaps, all None, and the command died in a traceback), and the located
    candidates' location likelihoods are drawn beside the localization."""
    r = run("gap", "--beam", files / "beam.toml", "--measured", files / "two.json",
            "--noise-freq", "0.005", "--noise-shape", "0.03", "--json", "--plot", tmp_path)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["evidence_only"] and "added_mass" in out["location_likelihood"]
    assert (tmp_path / "gap.png").exists()
    assert "Warning" not in r.stderr and "Traceback" not in r.stderr


def test_the_report_says_when_the_model_discrepancy_reaches_its_prior_bound():
    # a taper's modes (virtual suite, seed 0, case 5) took a discrepancy of 0.94% in every
    # mode and 2.8% in the shapes, against bounds of 1% and 3%: the report gave the noise
    # alone, and the answer at P 0.94 read as if beam theory had held
    from search.noise import Discrepancy, Noise
    from tvsid.identifyreport import format_noise

    def text(a, shape):
        d = Discrepancy((0.01, 0.04), a=a, c=0.05, shape=shape, model="stiffness_scale",
                        interval={"a": (a, 0.9 * a, 1.05 * a), "c": (0.05, 0.02, 0.1),
                                  "shape": (shape, 0.9 * shape, 1.05 * shape)})
        return format_noise(Noise(2e-4, 1e-3, "file", discrepancy=d).to_dict())

    d = Discrepancy((0.01, 0.04), a=0.0094, c=0.05, shape=0.028, model="stiffness_scale")
    assert Noise(2e-4, 1e-3, "file", discrepancy=d).to_dict()["discrepancy"][
        "at_prior_bound"] == ["a", "shape"]  # in the JSON too
    at_bound = text(0.0094, 0.028)
    assert at_bound.splitlines()[1].startswith("discrepancy: frequencies 0.94%")
    assert "stiffness_scale" in at_bound and "upper bound (frequencies at 1%, shapes at 3%)" \
        in at_bound and "outside the library" in at_bound
    inside = text(0.0005, 0.004)
    assert "discrepancy: frequencies 0.05%" in inside and "upper bound" not in inside
    # at its floor (not estimated) nothing is said of it
    floor = Noise(2e-4, 1e-3, "file", discrepancy=Discrepancy((0.01, 0.04))).to_dict()
    assert "discrepancy" not in format_noise(floor)
