"""The gap diagnosis under the instrument prior: a gap no instrument's noise can explain is
a gap, whatever the number of modes."""


from gap import diagnose
from gap.effects import _buckling
from models.beam import Beam
from models.modal import ModalData, corrupt
from models.transfer import transfer_modal_data

# a steel tube-like strip clamped at both ends; the truth's material is off the nominal's
NOMINAL = Beam(length=1.0, width=0.02, height=0.01, youngs_modulus=200e9, density=7850,
               left="clamped", right="clamped")
TRUTH = Beam(length=1.0, width=0.02, height=0.01, youngs_modulus=203e9, density=7800,
             left="clamped", right="clamped")


def _one_mode(load_fraction, seed):
    """Mode 1 of the truth under a compression of ``load_fraction`` of its buckling load,
    by transfer matrices, 1% noise, frequency alone."""
    md = transfer_modal_data(TRUTH.with_axial_load(-load_fraction * _buckling(TRUTH)), 1,
                             [0.0, TRUTH.length])
    md = corrupt(ModalData(md.frequencies_hz, None, None, source="tube"), 1.0, seed=seed)
    return md


def test_one_mode_half_its_nominal_frequency_is_a_gap_not_noise():
    md = _one_mode(0.74, seed=5)
    nominal_hz = transfer_modal_data(NOMINAL, 1, [0.0, 1.0]).frequencies_hz[0]
    ratio = md.frequencies_hz[0] / nominal_hz
    assert 0.45 < ratio < 0.56  # about 50% below the nominal
    d = diagnose(NOMINAL, md)  # the noise not stated
    assert d.noise["sources"]["freq"] == "prior" and d.noise["freq"] <= 0.1
    # the nominal rejected, by a test: at the prior's noisiest level it still fails
    assert "none" not in d.verdict.judged.passing and d.probabilities["none"] < 1e-3
    assert d.verdict.judgement["none"].testable
    assert d.effect not in ("none", "unexplained")
    assert "axial_load" in [d.effect, *d.equivalent]
    assert not d.testable  # one frequency: an effect with a parameter fits it exactly
    assert "+" not in "".join(d.probabilities)  # no pair fitted to one number


def test_the_same_gap_with_a_prior_reaching_100_percent_is_read_as_noise():
    # the control, showing that the prior is what rejects the nominal above
    from search.noise import NoisePrior

    md = _one_mode(0.74, seed=5)
    d = diagnose(NOMINAL, md, noise_prior=NoisePrior(freq=(1e-4, 1.0)))
    assert d.effect == "none"
