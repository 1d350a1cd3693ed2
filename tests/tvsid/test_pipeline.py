"""Model ID + parameter ID against parameter ID alone (Fig. 10), growing a model outside
the space, and the time-varying tracker with its journal."""

import json

import numpy as np
import pytest

from models.modal import corrupt
from models.space import SENSOR_FRACTIONS, beam_space
from models.transfer import transfer_modal_data
from tvsid.demo import SCENARIO, run_demo, scenario_measurements
from tvsid.paper import fig10
from tvsid.pipeline import identify, parameter_only
from tvsid.tracker import Tracker, read_journal


@pytest.fixture(scope="module")
def fig10_rows():
    return {r["structure"]: r for r in fig10(trials=3, noise_percent=10.0)["rows"]}


@pytest.mark.parametrize("structure", ["cantilever_tip_mass", "supported", "clamped_supported",
                                       "clamped_spring_supported"])
def test_model_identification_lowers_ef_markedly(fig10_rows, structure):
    row = fig10_rows[structure]
    # as the paper reports (Fig. 10): markedly lower for every structure, ClSpring included
    assert row["ef_model_and_parameter_id"] * 3 < row["ef_parameter_id_only"], row


def _measured(name, noise=2.0, seed=5):
    kb = beam_space()
    x = np.asarray(SENSOR_FRACTIONS) * kb["structure"].get("length")
    truth = kb[name].get("beam")
    return truth, corrupt(transfer_modal_data(truth, 5, x), noise, seed=seed)


def test_clspring_is_grown_by_a_support_spring():
    truth, measured = _measured("clamped_spring_supported")
    res = identify(measured, truth=truth, noise_freq=0.02, noise_shape=0.02)
    assert res.model == "cantilever" and not res.exact
    gap = res.gap.to_dict()
    assert gap["effect"] == "support_flexibility" and gap["parameters"]["end"] == "right"
    assert gap["location"] == pytest.approx(truth.length)
    stiffness = gap["parameters"]["stiffness (N/m or N m/rad)"]
    assert stiffness == pytest.approx(100.0, rel=0.2)  # the true spring: 100 N/m
    # the spring shows in the lowest modes (training); the held-out ones stay within noise
    assert gap["gap_after"]["train"] < 0.5 * gap["gap_before"]["train"]
    spring = res.estimate.parameters["translational spring at 1.2 m"]
    assert spring == pytest.approx(100.0, rel=0.2)


def test_parameter_id_corrects_a_wrong_added_mass():
    truth, measured = _measured("cantilever_tip_mass", noise=1.0)
    from dataclasses import replace
    wrong = replace(truth, attachments=()).with_mass(truth.length, 0.13)  # 30% too heavy
    out = parameter_only(measured, wrong, truth=truth)
    found = out.parameters["mass at 1.2 m"]
    assert abs(found - 0.1) < 0.5 * abs(0.13 - 0.1)  # at least half the error removed
    assert out.errors["EF"] < out.errors["EF_apriori"]


def test_tracker_keeps_searches_and_journals(tmp_path):
    journal = tmp_path / "track.jsonl"
    epochs = scenario_measurements(seed=3)[:4]  # cantilever twice, tip mass twice
    with Tracker(journal=journal) as tracker:
        records = [tracker.step(m, time_s=t, truth=truth) for t, _, truth, _, m in epochs]
    assert [r["model"] for r in records] == ["cantilever"] * 2 + ["cantilever_tip_mass"] * 2
    assert [r["searched"] for r in records] == [True, False, True, False]
    # kept: only the current model and its neighbour in the net (the tip-mass child)
    assert records[1]["evaluations"] == 2
    assert records[1]["noise"]["source"] == "prior"  # at epoch 1, carried on
    on_disk, _ = read_journal(journal)
    assert [r["epoch"] for r in on_disk] == [1, 2, 3, 4]
    assert all(isinstance(r["EF"], float) for r in on_disk)


def test_resume_after_a_torn_write(tmp_path):
    journal = tmp_path / "track.jsonl"
    epochs = scenario_measurements(seed=3)[:4]
    with Tracker(journal=journal) as tracker:
        for t, _, _, _, m in epochs[:3]:
            tracker.step(m, time_s=t)
    text = journal.read_text()
    journal.write_text(text[: len(text) - 40])  # killed in the middle of record 3
    resumed = Tracker(journal=journal, resume=True)
    assert resumed.done == 2  # record 3 was torn: redone
    assert resumed.current is not None and resumed.current.model == "cantilever"
    for t, _, _, _, m in epochs[resumed.done:]:
        resumed.step(m, time_s=t)
    records, _ = read_journal(journal)
    assert [r["epoch"] for r in records] == [1, 2, 3, 4]  # none lost, none repeated
    resumed.close()
    assert journal.read_text().count("\n") == 5  # the header and four epochs
    assert all(json.loads(line) for line in journal.read_text().splitlines())


def test_demo_timeline_matches_the_scenario(tmp_path):
    result = run_demo(plots=tmp_path)
    expected = [e for _, _, e in SCENARIO for _ in range(2)]
    got = [r["model"] for r in result["timeline"]]
    inside = [(g, e) for g, e in zip(got, expected, strict=True) if e is not None]
    assert sum(g == e for g, e in inside) >= len(inside) - 1  # noise may cost one epoch
    clspring = result["timeline"][-1]
    assert not clspring["exact"] and clspring["gap"]["effect"] == "support_flexibility"
    assert (tmp_path / "timeline.png").stat().st_size > 10_000


def test_identify_at_unstated_noise_closes_the_loop():
    # a noise read off the answer itself leaves its fit untested: the diagnosis estimates
    # it afresh from its own candidates (the model as it is among them).  Truths: exact
    # transfer matrices with drawn values, 0.5% / 3% normal noise, nothing stated
    from models.beam import Beam
    from models.space import PAPER_BEAM

    nominal = Beam(**PAPER_BEAM)
    x = np.linspace(0, nominal.length, 9)
    x[1:-1] += np.random.default_rng(0).uniform(-0.02, 0.02, 7)
    root = nominal.with_ends("pinned", "free").with_spring(
        0.0, rotational=7.3 * nominal.EI / nominal.length)  # outside the space
    tip = nominal.with_mass(nominal.length, 0.137)  # inside it
    out = {}
    for name, truth in (("root", root), ("tip", tip)):
        md = corrupt(transfer_modal_data(truth, 6, x), 0.5, shape_percent=3, seed=3,
                     distribution="normal")
        out[name] = identify(md)
    root_gap = out["root"].gap
    assert root_gap.effect == "support_flexibility" and root_gap.parameters["end"] == "left"
    k = root_gap.parameters["stiffness (N/m or N m/rad)"]
    assert k == pytest.approx(7.3 * nominal.EI / nominal.length, rel=0.15)
    assert out["tip"].model == "cantilever_tip_mass" and out["tip"].gap.effect == "none"


def test_one_verdict_at_the_final_noise():
    """A cantilever whose tip rests on a soft spring (20 EI/L^3, off the prototype's), 3
    modes at the paper's sensors, 3% frequency and 5% shape noise, nothing stated: the
    answer's own residual once gave a 16.6% noise at which 'cantilever' passed, exact,
    beside a gap block naming the spring.  Now the top level is judged at the diagnosis's
    noise: not exact, outside the space, its p-value a test there (or said not to be)."""
    from dataclasses import replace

    from models.beam import Beam
    from models.space import PAPER_BEAM

    nominal = Beam(**PAPER_BEAM)
    x = np.asarray(SENSOR_FRACTIONS) * nominal.length
    truth = replace(nominal, youngs_modulus=1.02 * nominal.youngs_modulus).with_spring(
        nominal.length, translational=20 * nominal.EI / nominal.length**3)
    exact = transfer_modal_data(truth, 3, x)
    rng = np.random.default_rng(8)
    md = type(exact)(exact.frequencies_hz * (1 + 0.03 * rng.standard_normal(3)),
                     exact.shapes + 0.05 * rng.standard_normal(exact.shapes.shape),
                     exact.positions, source="soft tip spring")
    out = identify(md)
    d = out.to_dict()
    assert out.gap is not None and out.gap.effect == "support_flexibility"
    assert d["outside_space"] and not d["exact"]
    assert d["noise"] == out.gap.to_dict()["noise"]  # the one final noise
    assert d["testable"] or d["untestable_reason"]
    if d["testable"]:
        assert d["p_value"] < d["alpha"]
