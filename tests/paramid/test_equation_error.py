"""Equation-error identification (eqs. 58-59): exact recovery, noise, options, bad input."""

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from paramid import EquationError, ParamIdError, ef, guyan, serep


def spd(rng, n, scale=1.0):
    A = rng.standard_normal((n, n))
    return scale * (A @ A.T + n * np.eye(n))


def real_modes(M, K):
    w2, phi = scipy.linalg.eigh(K, M)
    return 1j * np.sqrt(w2), phi


def complex_modes(M, C, K):
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, vec = scipy.linalg.eig(A)
    keep = lam.imag > 0
    return lam[keep], vec[:n, keep]


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 7), st.integers(0, 10_000))
def test_exact_recovery_of_random_spd_systems(n, seed):
    rng = np.random.default_rng(seed)
    M, K = spd(rng, n), spd(rng, n, 100.0)
    lam, phi = real_modes(M, K)
    start = K + spd(rng, n, 30.0)  # a wrong a priori stiffness, full pattern
    est = EquationError(keep_sparsity=False, regularization=0.0).fit(lam, phi, M, start)
    assert np.abs(est.K_ - K).max() < 1e-6 * np.abs(K).max()
    assert np.allclose(est.K_, est.K_.T)


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 6), st.integers(0, 10_000))
def test_exact_recovery_with_non_proportional_damping(n, seed):
    rng = np.random.default_rng(seed)
    M, K, C = spd(rng, n), spd(rng, n, 100.0), spd(rng, n, 0.3)
    lam, phi = complex_modes(M, C, K)
    est = EquationError(keep_sparsity=False, damping=True, regularization=0.0).fit(
        lam, phi, M, 1.3 * K, 2.0 * C)
    assert np.abs(est.K_ - K).max() < 1e-6 * np.abs(K).max()
    assert np.abs(est.C_ - C).max() < 1e-5 * np.abs(C).max()


def test_normalization_recovers_mass_and_stiffness_of_a_chain():
    rng = np.random.default_rng(1)
    n = 6
    M = np.diag(rng.uniform(0.5, 2.0, n))
    K = chain_stiffness(rng.uniform(50, 150, n))
    lam, phi = real_modes(M, K)
    est = EquationError(fix="normalization", regularization=0.0).fit(
        lam, phi, np.eye(n) * M.trace() / n, K * 1.4)
    assert est.M_ == pytest.approx(M, abs=1e-6)
    assert est.K_ == pytest.approx(K, rel=1e-6, abs=1e-6)


def chain_stiffness(springs):
    """Tridiagonal K of masses joined by the given springs, the first to ground."""
    n = len(springs)
    K = np.zeros((n, n))
    for i, k in enumerate(springs):
        K[i, i] += k
        if i:
            K[i - 1, i - 1] += k
            K[i - 1, i] -= k
            K[i, i - 1] -= k
    return K


def test_incomplete_modes_with_the_sparsity_pattern():
    rng = np.random.default_rng(2)
    n = 12
    K = chain_stiffness(rng.uniform(50, 150, n))
    M = np.diag(rng.uniform(0.5, 2.0, n))
    lam, phi = real_modes(M, K)
    m = 4  # a third of the modes: the tridiagonal pattern has 2n - 1 unknowns
    est = EquationError(regularization=1e-9).fit(lam[:m], phi[:, :m], M,
                                                 chain_stiffness(np.full(n, 100.0)))
    assert ef(K, est.K_) < 1e-2 * ef(K, chain_stiffness(np.full(n, 100.0)))
    assert np.all(est.K_[np.abs(K) == 0] == 0)  # the pattern is kept


def test_partially_measured_dofs_through_serep():
    rng = np.random.default_rng(3)
    n = 8
    K, M = chain_stiffness(rng.uniform(80, 120, n)), np.eye(n)
    lam, phi = real_modes(M, K)
    dofs = np.array([0, 2, 4, 5, 7])
    expanded = serep(phi[dofs, :4], dofs, M, K)
    assert expanded == pytest.approx(phi[:, :4], abs=1e-9)  # exact when the model is true
    est = EquationError().fit(lam[:4], phi[dofs, :4], M, K * 1.2, dofs=dofs)
    assert ef(K, est.K_) < ef(K, 1.2 * K)


def test_accuracy_degrades_smoothly_with_noise():
    rng = np.random.default_rng(4)
    n = 10
    K, M = chain_stiffness(rng.uniform(80, 120, n)), np.diag(rng.uniform(0.8, 1.2, n))
    lam, phi = real_modes(M, K)
    errors = []
    for level in (0.0, 1e-3, 1e-2, 5e-2):
        trial = []
        for seed in range(8):
            r = np.random.default_rng(seed)
            noisy = phi * (1 + level * r.standard_normal(phi.shape))
            est = EquationError(regularization=1e-3).fit(lam, noisy, M, K * 1.1)
            trial.append(ef(K, est.K_))
        errors.append(np.mean(trial))
    assert errors[0] < 1e-8
    assert all(a < b for a, b in zip(errors, errors[1:], strict=False))  # monotone
    assert errors[2] < 1.0  # and gentle: 1% noise, EF well below one


def test_basis_parametrisation_finds_physical_parameters():
    n = 5
    springs = np.array([100.0, 120.0, 90.0, 110.0, 95.0])
    K, M = chain_stiffness(springs), np.eye(n)
    lam, phi = real_modes(M, K)
    basis = {"K": [(f"k{i}", chain_stiffness(np.eye(n)[i]), 100.0) for i in range(n)]}
    est = EquationError(regularization=1e-9).fit(lam, phi, M, chain_stiffness(np.full(n, 100.0)),
                                                 basis=basis)
    assert [est.parameters_[f"k{i}"] for i in range(n)] == pytest.approx(springs, rel=1e-6)


def test_guyan_condensation_is_exact_statically():
    K = chain_stiffness([100.0, 100.0, 100.0])
    _, Kc = guyan(np.eye(3), K, [2])
    assert Kc[0, 0] == pytest.approx(100.0 / 3)  # three springs in series


@pytest.mark.parametrize(("change", "message"), [
    (lambda a: a.update(M0=np.array([[1.0, 2.0], [0.0, 1.0]])), "a priori M is not symmetric"),
    (lambda a: a.update(K0=np.array([[1.0, 0.0], [0.0, -5.0]])), "a priori K is indefinite"),
    (lambda a: a.update(phi=np.ones((3, 2))), "3 rows; the a priori model has 2"),
    (lambda a: a.update(phi=np.ones((2, 3))), r"\(DOFs, 2 modes\)"),
    (lambda a: a.update(lam=np.array([1j, np.nan])), "NaN"),
    (lambda a: a.update(K0=np.ones((3, 3))), "must be 2 x 2"),
])
def test_bad_input_is_named(change, message):
    args = {"lam": np.array([1j, 2j]), "phi": np.eye(2), "M0": np.eye(2),
            "K0": np.diag([1.0, 4.0])}
    change(args)
    with pytest.raises(ParamIdError, match=message):
        EquationError().fit(args["lam"], args["phi"], args["M0"], args["K0"])


def test_bad_options():
    with pytest.raises(ParamIdError, match="fix must be"):
        EquationError(fix="everything")
    with pytest.raises(ParamIdError, match="regularization"):
        EquationError(regularization=-1)


def test_the_direct_normal_equation_solve_finds_lsqs_minimiser():
    """The sparse normal equations (one LU) minimise the same regularised residual as an
    iterative least-squares solve of the same problem (scipy.optimize.least_squares with
    LSMR, the benchmark's baseline): the same K to 1e-6."""
    from tvsid.perf.paramid import problem, scipy_baseline

    true, K0, lam, phi = problem(60, seed=3)
    ours = EquationError(regularization=1e-6).fit(lam, phi, true.M, K0).K_
    theirs = scipy_baseline(true, K0, lam, phi, regularization=1e-6)
    assert np.linalg.norm(ours - theirs) <= 1e-6 * np.linalg.norm(theirs)
    assert np.linalg.norm(ours - true.K) < 1e-3 * np.linalg.norm(true.K - K0)
