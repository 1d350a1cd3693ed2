"""The instrument prior on the noise: its posterior, and what it changes in a judgement
(a noise no candidate can inflate past what an instrument gives)."""

import math

import numpy as np
import pytest

from models.modal import ModalData
from search.noise import DEFAULT_PRIOR, NoisePrior, posterior_level
from search.stats import Candidate, fit, judge, noise_of


def test_posterior_level_inside_the_prior_is_the_residual_level():
    rng = np.random.default_rng(3)
    e = rng.normal(0, 0.02, 40)
    med, low, high = posterior_level(float(e @ e), 40, *DEFAULT_PRIOR.freq)
    assert low < med < high
    assert low < 0.02 < high  # the truth inside the 90% interval
    assert med == pytest.approx(math.sqrt(float(e @ e) / 40), rel=0.05)


def test_posterior_level_is_bounded_by_the_prior():
    med, low, high = posterior_level(0.25, 1, *DEFAULT_PRIOR.freq)
    assert high <= 0.1 and med > 0.05  # a 50% residual: the posterior piles at 10%
    med, low, high = posterior_level(0.0, 3, *DEFAULT_PRIOR.freq)
    assert med == low == high == DEFAULT_PRIOR.freq[0]


def test_posterior_interval_covers_the_truth_at_its_rate():
    # the 90% interval of a level drawn inside the prior covers it about 90% of the time
    rng = np.random.default_rng(11)
    hits = 0
    trials = 400
    for _ in range(trials):
        s = math.exp(rng.uniform(math.log(3e-4), math.log(0.05)))
        dof = int(rng.integers(3, 30))
        e = rng.normal(0, s, dof)
        _, low, high = posterior_level(float(e @ e), dof, *DEFAULT_PRIOR.freq)
        hits += low <= s <= high
    assert 0.85 <= hits / trials <= 0.95


def test_prior_bounds_are_checked():
    with pytest.raises(ValueError, match="0 < low < high"):
        NoisePrior(freq=(0.1, 0.01))
    with pytest.raises(ValueError, match="noise prior shape"):
        NoisePrior(shape=(0.0, 0.3))
    assert NoisePrior().pooled == (1e-3, 0.1)


def _one_mode(f_hz):
    return ModalData(np.array([f_hz]), None, None, source="one mode")


def test_a_fifty_percent_gap_is_no_noise():
    # one frequency 50% below the nominal's: with the noise estimated under the prior the
    # nominal is rejected (no instrument gives 50%), and that rejection is a test
    measured = _one_mode(5.0)
    nominal = ModalData(np.array([10.0]), None, None, source="nominal")
    shifted = ModalData(np.array([5.02]), None, None, source="shifted")
    fits = [fit(Candidate("none", (), lambda v: nominal), measured, noise_of(measured)),
            fit(Candidate("effect", (), lambda v: shifted), measured, noise_of(measured))]
    j = judge(fits, measured, noise_of(measured))
    assert j.noise.sources["freq"] == "prior" and j.noise.freq <= 0.1
    assert j["none"].p_value < 1e-4 and j["none"].testable
    assert j["effect"].probability > 0.99


def test_without_the_prior_bound_the_same_gap_would_be_read_as_noise():
    # the control: a prior reaching 100% lets the nominal's own residual be the noise
    measured = _one_mode(5.0)
    nominal = ModalData(np.array([10.0]), None, None, source="nominal")
    wide = noise_of(measured, prior=NoisePrior(freq=(1e-4, 1.0)))
    j = judge([fit(Candidate("none", (), lambda v: nominal), measured, wide)], measured, wide)
    assert j["none"].p_value > 0.01 and not j["none"].testable


def test_the_candidate_the_shape_level_was_read_off_is_tested_in_its_frequencies():
    # frequencies from the file (0.05%), shapes unstated: the best-fitting candidate's
    # shapes give the shape level, but its frequency 0.25% (5 of its noise) off must still
    # fail: it passed untested, its chi-square skipped because the noise was read off it,
    # and at the prior's noisiest shape level its whole chi-square (25 on 21) passes
    x = np.linspace(0.0, 1.0, 7)
    shapes = np.column_stack([np.sin((k + 1) * np.pi * x / 2) + 0.1 * x for k in range(3)])
    rng = np.random.default_rng(4)
    f = np.array([10.0, 40.0, 90.0])
    measured = ModalData(f, shapes + 0.02 * rng.standard_normal(shapes.shape), x,
                         source="m", frequency_std=5e-4 * f)
    off = ModalData(f * np.array([1.0, 1.0025, 1.0]), shapes, x, source="off")
    worse = ModalData(f, shapes + 0.05 * rng.standard_normal(shapes.shape), x, source="w")
    noise = noise_of(measured)
    fits = [fit(Candidate(n, (), lambda v, m=m: m), measured, noise)
            for n, m in (("off", off), ("worse", worse))]
    j = judge(fits, measured, noise)
    assert j.noise.sources == {"freq": "file", "shape": "prior"} and j.noise.model == "off"
    assert j["off"].testable and j["off"].p_value < 1e-3
