"""The judgement core's own rules: parameters and their unit box, the one odds rule."""

import math

import numpy as np
import pytest

from models.modal import ModalData
from search.evidence import EQUIVALENT_ODDS, probabilities, simplest, within_odds
from search.stats import (
    Candidate,
    Fitted,
    Noise,
    Parameter,
    fit,
    from_unit,
    judge,
    select,
    to_unit,
)


def test_a_parameter_is_declared_and_checked():
    with pytest.raises(ValueError, match="low < high"):
        Parameter("k (N/m)", 2.0, 1.0)
    with pytest.raises(ValueError, match="low > 0"):
        Parameter("k (N/m)", 0.0, 1.0, log=True)
    with pytest.raises(ValueError, match="finite"):
        Parameter("x (m)", 0.0, math.inf)
    assert Parameter("x (m)", 0.0, 1.2, located=True).clip(1.5) == 1.2


def test_the_unit_box_maps_both_ways_in_log_and_linear_units():
    box = (Parameter("x (m)", 0.0, 2.0), Parameter("k (N/m)", 1e2, 1e6, log=True))
    assert np.allclose(from_unit(box, [0.5, 0.5]), [1.0, 1e4])
    rng = np.random.default_rng(0)
    for _ in range(50):
        u = rng.uniform(0, 1, 2)
        assert np.allclose(to_unit(box, from_unit(box, u)), u)
    assert np.allclose(to_unit(box, [-1.0, 1e9]), [0.0, 1.0])  # clipped to the bounds


def test_the_odds_rule_is_one_rule():
    criteria = {"a": 10.0, "b": 10.0 + 2 * math.log(EQUIVALENT_ODDS) - 1e-9, "c": 20.0}
    assert sorted(within_odds(criteria, "a")) == ["a", "b"]
    assert simplest(criteria, {"a": 2, "b": 1, "c": 0}.get) == "b"  # c is beyond the odds
    p = probabilities(criteria)
    assert math.isclose(sum(p.values()), 1.0) and p["a"] / p["b"] == pytest.approx(10.0)


def _fitted(name, k, chi2, n=20, parts=1):
    e = np.full(n, math.sqrt(chi2 / n) * 0.01)  # noise 1%: chi2 as asked
    return Fitted(name, {f"p{i}": 1.0 for i in range(k)}, e, None, np.zeros((n, k)),
                  parts=parts)


def test_select_takes_the_simplest_of_those_the_data_cannot_tell_apart():
    md = ModalData(np.arange(1, 21) * 10.0)
    noise = Noise(0.01, None, "stated")
    # b fits a little better with one parameter more: within odds 10 of a, which wins
    j = judge([_fitted("a", 1, 18.0), _fitted("b", 2, 15.5), _fitted("pair", 2, 14.5, parts=2),
               _fitted("bad", 0, 200.0)], md, noise)
    v = select(j)
    assert v.answer == "a" and v.passes and set(v.equivalent) == {"b", "pair"}
    assert j.best == "pair"  # the most probable is not the answer
    # none passes: the most probable, which fails, with no equivalents
    j = judge([_fitted("a", 1, 90.0), _fitted("b", 0, 95.0)], md, noise)
    v = select(j)
    assert (v.answer, v.passes, v.equivalent) == ("a", False, [])


def test_a_candidate_without_a_response_misses_every_mode():
    md = ModalData([10.0, 20.0, 30.0])

    def evaluate(values):
        if values[0] > 0.5:
            raise ValueError("past buckling")
        return ModalData([10.0 * (1 + values[0]), 20.0, 30.0])

    c = Candidate("c", (Parameter("p", 0.0, 1.0),), evaluate)
    assert c.respond((0.9,)) is None
    f = fit(c, md, Noise(0.01, None, "stated"), seeds=[(0.9,), (0.2,)])
    assert f.values["p"] < 0.1  # away from where nothing responds, to the truth at 0


def test_each_candidate_is_weighed_at_a_discrepancy_of_its_own():
    # a beam model's own error grows with the mode (c s_i); a simple candidate leaves it
    # all, a flexible one (three parameters) half of it.  With the discrepancy read off
    # the flexible one and plugged into both, the simple one's residual is many noise
    # units and the flexible one took P 1.00 (a 3-D solid control read as a rotary mass,
    # the virtual suite's seed 4); each at a level of its own, the simple one is in play
    from dataclasses import replace

    from models.beam import Beam
    from search.noise import Discrepancy, discrepancy_evidence, discrepancy_of

    beam = Beam(0.8, 0.04, 0.008, 70e9, 2700.0)
    f = np.array([10.4, 65.2, 182.6, 357.8, 591.5, 883.6])
    md = ModalData(f, frequency_std=2e-4 * f)
    scale = np.asarray(discrepancy_of(beam, f).scale)
    error = 0.06 * scale * np.array([1, -1, 1, 1, -1, 1])  # relative, per mode

    def fitted(name, k, part):
        return Fitted(name, {f"p{i}": 1.0 for i in range(k)}, part * error, None,
                      np.zeros((f.size, k)))

    simple, flexible = fitted("simple", 1, 1.0), fitted("flexible", 3, 0.33)
    noise = Noise(None, None, "file", freq_hz=tuple(2e-4 * f),
                  discrepancy=discrepancy_of(beam, f))
    j = judge([simple, flexible], md, noise)
    assert j.noise.discrepancy.model == "flexible"  # read off the best fit
    assert j["simple"].probability > 0.05  # weighed at its own level: in play
    plug = {c.name: c.bic(j.noise, md) for c in (simple, flexible)}
    assert plug["simple"] - plug["flexible"] > 15  # the plug-in's verdict: odds e^7.5
    own = discrepancy_evidence([simple, flexible], j.noise, md)
    assert own["simple"] - own["flexible"] < 2 * math.log(10)  # within odds 10
    # with no model error at all, the simple one fits as well and wins on its parameters
    exact = [replace(c, e_f=np.zeros(f.size)) for c in (simple, flexible)]
    e = discrepancy_evidence(exact, replace(noise, discrepancy=Discrepancy(
        tuple(scale), model="flexible")), md)
    assert e["simple"] < e["flexible"]
