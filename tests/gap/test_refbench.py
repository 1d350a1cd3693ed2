"""A seeded subset of ``gap-bench --suite reference`` (the whole suite is the bench's:
quoted in the issue note), one case of each family, on a seed the method was not chosen
on; and model updating, the peer, on a crack."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from gap.refbench import cases, measure, run_case, update
from gap.reference import calibrate, shifted


def test_a_seeded_subset_of_the_reference_suite():
    rows = []
    with ThreadPoolExecutor(2) as pool:
        for case in cases(6, seed=3):  # crack, notch, mass, loosened, axial, control
            rows.append(run_case(case, pool, baseline=False, alone=False))
    right = [r["right"] for r in rows]
    assert sum(right) >= 5, [(r["label"], r["predicted"]) for r in rows]
    confident = [r for r in rows if (r["probability"] or 0) >= 0.9]
    assert all(r["right"] for r in confident)
    assert all(r["calibration"] != "nominal" for r in rows if r["family"] != "notch")


def test_model_updating_finds_the_cracked_element():
    case = cases(1, seed=5)[0]  # a crack
    assert case.family == "crack"
    ref, now, *_ = measure(case)
    cal = calibrate(case.nominal, ref, noise_freq=case.noise_freq,
                    noise_shape=case.noise_shape)
    md, _ = shifted(cal.response, ref, now)
    n = md.n_modes
    theta, centres, held, calls = update(cal.beam, md, list(range(n - 2)), [n - 2, n - 1],
                                         (case.noise_freq * 2**0.5, case.noise_shape * 2**0.5))
    k = int(np.argmin(theta))
    assert abs(centres[k] - case.location) <= 0.1 * case.nominal.length
    assert theta[k] < 0.95 and held is not None and calls > 0
