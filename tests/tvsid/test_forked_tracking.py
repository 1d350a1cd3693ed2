"""Tracking with a kept model's neighbours fitted over forked processes: the same epochs."""

import os
import sys

import pytest

import search.forked as forked
from tvsid.demo import NOISE_STD, scenario_measurements
from tvsid.tracker import Tracker


def _track(epochs):
    tracker = Tracker("beam", noise_freq=NOISE_STD, noise_shape=NOISE_STD)
    out = []
    for t, _, truth, _, measured in epochs:
        rec = tracker.step(measured, time_s=t, truth=truth)
        out.append({k: v for k, v in rec.items() if k not in ("seconds", "time_s_wall")})
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks on Linux")
def test_a_kept_models_check_over_forks_is_the_serial_one(monkeypatch):
    epochs = scenario_measurements(seed=3)[:4]  # a cantilever, then a tip mass: kept twice
    forks = []
    fork = os.fork

    def counted():
        forks.append(1)
        return fork()

    monkeypatch.setattr(forked, "_other_threads", lambda: False)  # the runner's threads
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    monkeypatch.setattr(os, "fork", counted)
    monkeypatch.delenv("TVSID_PROCESSES", raising=False)
    spread = _track(epochs)
    assert forks
    monkeypatch.setenv("TVSID_PROCESSES", "1")
    assert _track(epochs) == spread
    assert [r["searched"] for r in spread] == [True, False, True, False]
