"""Replicate measurements of one state: a noise no model controls."""

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from models.beam import Beam
from models.measured.io import write_modal
from models.modal import ModalData
from models.space import PAPER_BEAM
from models.transfer import transfer_modal_data
from search.noise import StatsError, replicate_noise

NOMINAL = Beam(**PAPER_BEAM)
X = np.linspace(0.0, NOMINAL.length, 7)


def _replicate(exact, f_noise, s_noise, seed, source):
    rng = np.random.default_rng(seed)
    return ModalData(exact.frequencies_hz * (1 + f_noise * rng.standard_normal(exact.n_modes)),
                     exact.shapes + s_noise * rng.standard_normal(exact.shapes.shape),
                     exact.positions, source=source)


def _soft_tip_spring(n_modes=3):
    # off the prototype's material, a tip spring of 20 EI/L^3 (outside the space)
    truth = replace(NOMINAL, youngs_modulus=1.015 * NOMINAL.youngs_modulus,
                    density=0.997 * NOMINAL.density).with_spring(
        NOMINAL.length, translational=20 * NOMINAL.EI / NOMINAL.length**3)
    return transfer_modal_data(truth, n_modes, X)


def test_the_replicates_scatter_is_their_noise():
    exact = _soft_tip_spring(4)
    ratios_f, ratios_s = [], []
    for seed in range(8):
        reps = [_replicate(exact, 0.02, 0.05, 100 * seed + r, f"r{r}") for r in range(3)]
        mean, noise = replicate_noise(reps)
        assert noise.sources == {"freq": "replicates", "shape": "replicates"}
        assert noise.known(mean) and mean.n_modes == 4
        ratios_f.append(noise.freq * np.sqrt(3) / 0.02)
        ratios_s.append(noise.shape * np.sqrt(3) / 0.05)
        assert noise.to_dict()["dof"] == 4 * 2 + 6 * 4 * 2
    # the levels of one replicate, within the scatter of an estimate on 8 and 48 dof
    assert 0.6 < np.median(ratios_f) < 1.4 and 0.85 < np.median(ratios_s) < 1.15


def test_replicates_that_are_not_of_one_state_are_refused():
    exact = _soft_tip_spring(3)
    a = _replicate(exact, 0.01, 0.02, 1, "a.uff")
    fewer = ModalData(a.frequencies_hz[:2], a.shapes[:, :2], a.positions, source="b.uff")
    with pytest.raises(StatsError, match="b.uff: 2 modes"):
        replicate_noise([a, fewer])
    shifted = ModalData(a.frequencies_hz * np.array([1.0, 1.3, 1.0]), a.shapes, a.positions,
                        source="c.uff")
    with pytest.raises(StatsError, match="c.uff: mode 2"):
        replicate_noise([a, shifted])
    swapped = ModalData(a.frequencies_hz, a.shapes[:, [0, 2, 1]], a.positions, source="d.uff")
    with pytest.raises(StatsError, match="d.uff: mode 2's shape"):
        replicate_noise([a, swapped])
    with pytest.raises(StatsError, match="two measurements or more"):
        replicate_noise([a])


def test_with_replicates_a_structure_outside_the_space_is_rejected_by_a_test(tmp_path):
    # the soft tip spring: 3 modes, 3% / 5% noise, nothing stated; three
    # replicates give the noise, so the cantilever's misfit is tested, not absorbed
    exact = _soft_tip_spring(3)
    files = []
    for r in range(3):
        path = tmp_path / f"rep{r}.json"
        write_modal(_replicate(exact, 0.03, 0.05, 40 + r, path.name), path)
        files.append(str(path))
    run = subprocess.run([sys.executable, "-m", "tvsid", "identify", "--measured", files[0],
                          "--replicates", *files[1:], "--json"],
                         capture_output=True, text=True, check=True)
    out = json.loads(run.stdout)
    assert out["noise"]["sources"] == {"freq": "replicates", "shape": "replicates"}
    assert out["exact"] is False and out["testable"] is True and out["p_value"] < 0.01
    assert run.stderr == ""
    bad = subprocess.run([sys.executable, "-m", "tvsid", "identify", "--measured", files[0],
                          "--replicates", files[0][:-5] + "-missing.json"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "missing" in bad.stderr
