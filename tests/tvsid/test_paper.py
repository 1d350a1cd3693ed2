"""The paper reproduced from code: Fig. 8 to four digits (every configuration, the tip-mass
run under the reading taken, the 5-DOF mass matrices)."""

import json

import pytest

from tvsid.cli import main


@pytest.fixture(scope="module")
def fig8():
    from tvsid.paper import fig8

    return fig8()


def test_every_configuration_of_fig8_to_four_digits(fig8):
    names = [c["model"] for c in fig8["configurations"]]
    assert names == ["cantilever", "supported", "clamped_supported", "cantilever_tip_mass"]
    for c in fig8["configurations"]:
        assert abs(c["relative_difference"]) <= 5e-4, c["model"]
        legible = [r for r in c["shape"] if r["paper"] is not None]
        assert len(legible) >= 5 and all(abs(r["difference"]) <= 1e-3 for r in legible)


def test_the_tip_mass_run_reading_and_the_other(fig8):
    run = fig8["configurations"][3]
    assert 16 < run["tip_mass_beam_masses"] < 17  # what reproduces 0.3248 Hz and its shape
    other = run["other_reading"]  # the printed .3937 lb s^2/in: 234 beam masses, 0.087 Hz
    assert 230 < other["tip_mass_beam_masses"] < 240
    assert other["computed_hz"] == pytest.approx(0.0868, abs=5e-4)


def test_the_mass_matrices_of_fig8(fig8):
    by = {m["model"]: m for m in fig8["mass_matrices"]}
    assert len(by["cantilever"]["paper"]) == 5 and len(by["supported"]["paper"]) == 4
    # four printed digits: the diagonal to 0.05%, every entry to 1%
    for m in by.values():
        assert m["max_relative_difference"] < 0.01
        assert all(abs(m["relative_difference"][i][i]) < 5e-4 for i in range(len(m["paper"])))


def test_paper_fig8_json_holds_it_all(capsys):
    assert main(["paper", "fig8", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"configurations", "mass_matrices", "beam"} <= set(data)


def test_paper_theory_json_per_node_verdicts_and_bounds(capsys):
    assert main(["paper", "theory", "--trials", "4", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["structure"] for r in data["rows"]] == [
        "cantilever", "cantilever_tip_mass", "supported", "supported_added_mass",
        "clamped_supported"]
    for r in data["rows"]:
        assert r["nodes"] and r["levels"]
        for n in r["nodes"]:  # each verdict is what its numbers say
            assert n["eq43"] == (n["dh_star"] > n["dh_bar"])
            assert n["eq45"] == (2 * n["dh_bar"] < n["dh_star"])
    for r in data["rows"]:  # the theorem: where (43) holds in every trial, best-first
        if r["eq43_fraction"] == 1.0:  # finds the truth in every trial
            assert r["best_first_correct"] == 1.0
    # (with modes paired by MAC alone, 10% noise swapped modes of the cantilever family
    # and widened it past the supported beams' level-1 separation: (43) failed in most
    # trials; paired on shape and frequency together it holds)
    bounds = {(b["model"], b["parameter"]): b for b in data["parameter_bounds"]}
    assert set(bounds) == {("cantilever_tip_mass", "added_mass"),
                           ("supported_added_mass", "added_mass"),
                           ("supported_added_mass", "mass_position_fraction")}
    for b in bounds.values():
        assert 0 < b["delta_b"] and b["eq47_holds"]
    assert "sufficient, not necessary" in data["discussion"] or "fails" in data["discussion"]


def test_paper_fig10_json_has_every_structure_with_spread(capsys, tmp_path):
    """Fig. 10 as the paper ran it, and labelled so in its JSON ("truth"): each in-space
    truth is a candidate at its prototype values (transfer-matrix response, 10% noise),
    an inverse-crime setup kept for the reproduction; the off-prototype identification
    tests are in test_correctness.py.  ClSpring lies outside the space."""
    assert main(["paper", "fig10", "--trials", "2", "--json", "--plot", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    rows = {r["structure"]: r for r in data["rows"]}
    assert set(rows) == {"cantilever", "cantilever_tip_mass", "supported",
                         "supported_added_mass", "clamped_supported",
                         "clamped_spring_supported"}
    for r in rows.values():
        for run in ("model_and_parameter_id", "parameter_id_only"):
            for m in ("EF", "M_error", "K_error", "frequency_error", "mac_min"):
                assert {"mean", "std", "median", "min", "max"} <= set(r[run][m])
    cl = rows["clamped_spring_supported"]  # outside the space: the gap step's own gain
    assert cl["gap_effects"] == {"support_flexibility": 2}
    assert (cl["model_and_parameter_id"]["frequency_error"]["mean"] < 0.1
            < cl["model_and_parameter_id_without_gap"]["frequency_error"]["mean"])
    # model ID pays off where the a priori cantilever is the wrong form
    for name in ("supported", "clamped_supported", "cantilever_tip_mass"):
        assert (rows[name]["model_and_parameter_id"]["frequency_error"]["mean"]
                < 0.1 < rows[name]["parameter_id_only"]["frequency_error"]["mean"])
    assert "frequency_error" in data["read"] and (tmp_path / "fig10.png").exists()
