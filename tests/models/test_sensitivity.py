"""Eigen-sensitivities against central differences of the FE modal data (another path:
two more eigen-solves per parameter, on each point's own mesh)."""

from collections import namedtuple

import numpy as np
import pytest

from models.beam import Beam, assemble, fe_modal_data
from models.sensitivity import modal_sensitivities

BEAM = Beam(length=1.2, width=0.019, height=0.0048, youngs_modulus=69e9, density=2710.0)
X = np.linspace(0, 1.2, 11)
L = BEAM.length
Parameter = namedtuple("Parameter", "name low high log", defaults=(False,))  # as search's



def _at_sensors(beam, mass):
    for x in X[1:]:
        beam = beam.with_mass(x, mass)
    return beam


CASES = {  # make_beam, values, bounds, log flags
    "mass and its position": (lambda v: BEAM.with_mass(v[0], v[1]), [0.37 * L, 0.05],
                              [(0, L), (1e-4, 1.0)], [False, True]),
    "root spring": (lambda v: BEAM.with_ends("pinned", "free").with_spring(0, rotational=v[0]),
                    [30.0], [(0.1, 1e5)], [True]),
    "local loss (moves the mesh)": (
        lambda v: BEAM.with_segment(v[0] - 0.06, v[0] + 0.06, stiffness_factor=v[1]),
        [0.5, 0.6], [(0.1, 1.1), (0.05, 1.0)], [False, False]),
    "axial load": (lambda v: BEAM.with_axial_load(v[0]), [3.0], [(-10.0, 100.0)], [False]),
    # many attachments, one value moving them all (sensor masses) beside a root spring
    # that stays: the matrices' difference taken from the attachments alone
    "masses at the sensors": (
        lambda v: _at_sensors(BEAM.with_ends("pinned", "free").with_spring(
            0, rotational=40.0), v[0]), [0.004], [(1e-5, 0.05)], [True]),
    "rotary inertia (Timoshenko)": (
        lambda v: BEAM.with_mass(0.8, 0.05, rotary_inertia=v[0]), [2e-4], [(1e-6, 1e-2)],
        [True]),
}


@pytest.mark.parametrize("name", list(CASES))
def test_sensitivities_match_central_differences(name):
    make, values, bounds, logs = CASES[name]
    theory = "timoshenko" if "Timoshenko" in name else "euler"
    box = [Parameter(f"p{i}", lo, hi, log=lg) for i, ((lo, hi), lg) in enumerate(zip(
        bounds, logs, strict=True))]
    md, dF, dS = modal_sensitivities(make, values, 8, X, parameters=box, theory=theory)
    ref = fe_modal_data(assemble(make(values), 30, theory=theory), 8, X)
    # the full decomposition (gvd) and the subset one (evr) agree to round-off: a lowest
    # eigenvalue 1e8 times below the highest is known to ~1e-16 * 1e8 relative
    assert np.allclose(md.frequencies_hz, ref.frequencies_hz, rtol=1e-7)
    for p in range(len(values)):
        h = 1e-5 * (bounds[p][1] - bounds[p][0]) if not logs[p] else 1e-4 * values[p]
        up, down = list(values), list(values)
        up[p] += h
        down[p] -= h
        f1, f0 = (fe_modal_data(assemble(make(v), 30, theory=theory), 8, X)
                  for v in (up, down))
        fd = (f1.frequencies_hz - f0.frequencies_hz) / (2 * h)
        sd = (f1.shapes - f0.shapes) / (2 * h)
        assert np.max(abs(dF[:, p] - fd)) <= 3e-3 * np.max(abs(fd)), (name, p)
        assert np.max(abs(dS[:, :, p] - sd)) <= 3e-3 * max(np.max(abs(sd)), 1e-12), (name, p)


def test_a_step_past_buckling_is_taken_on_the_other_side():
    # just below the clamped-free Euler load pi^2 EI / (4 L^2): a step up would buckle
    pcr = np.pi**2 * BEAM.EI / (4 * L**2)
    make = lambda v: BEAM.with_axial_load(v[0])  # noqa: E731
    md, dF, _ = modal_sensitivities(make, [-0.999 * pcr], 4, X,
                                    parameters=[Parameter("P (N)", -pcr, 10 * pcr)])
    assert np.all(dF[:, 0] > 0)  # tension stiffens every mode
