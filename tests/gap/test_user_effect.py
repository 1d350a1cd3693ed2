"""A user's own effect through the public API: an Effect, a frame of the effect net."""

import numpy as np
import pytest

from gap import EFFECTS, DiagnosisError, Effect, diagnose, effect_space
from gap.bench import tapered  # the height falling linearly, in steps
from models.beam import Beam
from models.modal import corrupt
from models.transfer import transfer_modal_data

NOMINAL = Beam(1.2, 0.019, 0.0048, 69e9, 2710, poisson_ratio=0.33)
X = np.linspace(0, 1.2, 11)


# the user's candidate: six steps, its ratio fitted between 0.3 and 1
TAPER = Effect("taper", "section", "", ("tip/root height ratio",), lambda b: [(0.3, 1.0)],
               (False,), lambda b, v: tapered(b, v[0], 6))


def test_a_user_effect_explains_what_the_library_cannot():
    # the truth: a smooth taper (40 steps, transfer matrices), ratio 0.62 (not a grid value)
    md = corrupt(transfer_modal_data(tapered(NOMINAL, 0.62, 40), 6, X), 0.5, shape_percent=3,
                 seed=11)
    before = diagnose(NOMINAL, md, noise_freq=0.005, noise_shape=0.03)
    assert before.effect == "unexplained"
    after = diagnose(NOMINAL, md, noise_freq=0.005, noise_shape=0.03,
                     library=EFFECTS + (TAPER,))
    assert after.effect == "taper" and after.probabilities["taper"] > 0.9
    ratio, std = after.parameters["tip/root height ratio"], after.uncertainty[
        "tip/root height ratio"]
    assert abs(ratio - 0.62) < 3 * std + 0.01  # within its error (and the steps' bias)
    assert after.p_value >= 0.01


def test_a_user_effect_is_a_frame_of_the_net():
    kb = effect_space(EFFECTS + (TAPER,))
    assert kb["taper"].get("impl") is TAPER and kb["taper"].get("family") == "section"
    assert "section" in kb  # a new family gets a frame of its own


@pytest.mark.parametrize("kwargs, match", [
    (dict(name="Taper"), "snake_case"),
    (dict(log=(False, True)), "one flag per parameter"),
    (dict(where="middle"), "where"),
    (dict(located=True), "position"),
    (dict(apply="tapered"), "callables"),
])
def test_a_malformed_effect_is_refused_with_what_was_expected(kwargs, match):
    fields = dict(name="taper", family="section", where="", parameters=("ratio",),
                  bounds=lambda b: [(0.3, 1.0)], log=(False,), apply=lambda b, v: b)
    with pytest.raises(ValueError, match=match):
        Effect(**{**fields, **kwargs})


def test_bad_bounds_and_twice_the_same_label_are_refused_before_any_fit():
    md = transfer_modal_data(NOMINAL, 4, X)
    bad = Effect("taper", "section", "", ("ratio",), lambda b: [(1.0, 0.3)], (False,),
                 lambda b, v: b)
    with pytest.raises(DiagnosisError, match="bounds"):
        diagnose(NOMINAL, md, noise_freq=0.005, noise_shape=0.03, library=EFFECTS + (bad,))
    with pytest.raises(DiagnosisError, match="twice"):
        diagnose(NOMINAL, md, noise_freq=0.005, noise_shape=0.03,
                 library=EFFECTS + (TAPER, TAPER))
