"""The gap diagnosis over forked processes: the same answer, to the last digit, as in one."""

import os
import sys

import numpy as np
import pytest

import search.forked as forked
from gap import diagnose
from models.beam import Beam
from models.cache import ModelCache
from models.modal import corrupt
from models.space import PAPER_BEAM
from models.transfer import transfer_modal_data


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks on Linux")
def test_a_forked_diagnosis_is_the_serial_one(monkeypatch):
    nominal = Beam(**PAPER_BEAM)
    x = np.linspace(0, nominal.length, 9)
    truth = nominal.with_mass(0.83 * nominal.length, 0.07)  # off the prototype's values
    md = corrupt(transfer_modal_data(truth, 4, x), 0.5, shape_percent=3, seed=3)
    forks = []
    fork = os.fork

    def counted():
        forks.append(1)
        return fork()

    monkeypatch.setattr(forked, "_other_threads", lambda: False)  # the runner's threads
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    monkeypatch.setattr(os, "fork", counted)
    monkeypatch.delenv("TVSID_PROCESSES", raising=False)
    spread = diagnose(nominal, md, noise_freq=0.005, noise_shape=0.03, cache=ModelCache())
    assert forks  # the candidates were fitted in two processes
    monkeypatch.setenv("TVSID_PROCESSES", "1")
    n = len(forks)
    here = diagnose(nominal, md, noise_freq=0.005, noise_shape=0.03, cache=ModelCache())
    assert len(forks) == n
    assert spread.to_dict() == here.to_dict()
    assert spread.effect == "added_mass"
