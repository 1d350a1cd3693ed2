"""The paper's Fig. 8 runs: 10% noise, 100 seeded trials per structure, measured responses
from exact transfer-matrix solutions (not the closed forms or FE of the models searched)."""

import numpy as np
import pytest

from models.modal import corrupt
from models.space import SENSOR_FRACTIONS, beam_space
from models.transfer import transfer_modal_data
from search.net import discrimination_net
from search.objectives import modal_objective
from search.strategies import best_first
from search.theory import evaluations_irregular
from tvsid.paper import OUTSIDE, PAPER_MODELS, search_runs


@pytest.fixture(scope="module")
def runs():
    return search_runs(trials=100, noise_percent=10.0, seed=0, independent=False)


def test_best_first_identifies_the_right_model_in_95_percent(runs):
    for row in runs["rows"]:
        if row["in_space"] and row["strategy"] == "best-first":
            assert row["correct"] >= 0.95, row
            assert row["exact_met"] >= 0.95, row


def test_clspring_returns_the_closest_model_inexactly(runs):
    rows = [r for r in runs["rows"] if r["structure"] == OUTSIDE]
    assert rows and all(r["exact_met"] == 0 for r in rows)  # never "exact"
    assert all(set(r["returned"]) <= {"cantilever", "cantilever_tip_mass"} for r in rows)


def test_strategies_compared_on_the_same_inputs(runs):
    table = {(r["structure"], r["strategy"]): r for r in runs["rows"]}
    for s in PAPER_MODELS:
        bf, hc, ex = (table[s, k] for k in ("best-first", "hill-climb", "exhaustive"))
        assert bf["correct"] >= hc["correct"] - 0.01  # no worse than hill-climbing
        assert ex["C_min"] == ex["C_max"] == 5  # C = N, eq. (21)
        assert bf["C_max"] < ex["C_min"]


@pytest.mark.parametrize("truth", PAPER_MODELS)
def test_c_per_run_is_eq23_without_a_threshold(truth):
    kb = beam_space()
    net = discrimination_net(kb, [("left", "right"), "added_mass"], root="structure")
    x = np.asarray(SENSOR_FRACTIONS) * kb["structure"].get("length")
    measured = corrupt(transfer_modal_data(kb[truth].get("beam"), 5, x), 10, seed=7)
    result = best_first(net, modal_objective(measured), threshold=0.0)
    assert result.name == truth
    branching = [len(net.children(net.root, 0))]
    if net.children(result.path[1], 1):
        branching.append(len(net.children(result.path[1], 1)))
    assert result.evaluations == evaluations_irregular(branching)


def test_the_fig8_runs_on_independent_truths_name_the_structures():
    """Without the inverse crime (truths drawn off the prototypes' values, the statistical
    judgement): best-first names each in-space structure in at least 3 of 4 trials (the
    full 20-trial run is in ``tvsid paper search``)."""
    from tvsid.paper import independent_runs

    rows = independent_runs(trials=4, strategies=["best-first"])["rows"]
    assert {r["structure"] for r in rows} == {*PAPER_MODELS, OUTSIDE}
    for r in rows:
        if r["structure"] != OUTSIDE:
            assert r["correct"] >= 0.75, r
