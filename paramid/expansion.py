"""Expansion of mode shapes measured at some DOFs to all DOFs of an a priori model."""

import numpy as np
import scipy.linalg

__all__ = ["guyan", "informative_dofs", "serep"]


def informative_dofs(dofs, M0, K0, n_modes, *, tol=1e-2):
    """The measured DOFs at which the lowest ``n_modes`` a priori modes move (more than
    ``tol`` of their largest amplitude in some mode): a sensor on a support reads
    nothing, and only the others can take part in an expansion."""
    dofs = np.asarray(dofs, dtype=int)
    k = min(n_modes, M0.shape[0])
    _, phi_a = scipy.linalg.eigh(K0, M0, subset_by_index=[0, k - 1])
    rows = np.abs(phi_a[dofs])
    return dofs[rows.max(axis=1) > tol * rows.max()]


def serep(phi_measured, dofs, M0, K0, *, n_modes=None):
    """SEREP (O'Callahan, Avitabile & Riemer, 1989): ``phi = Phi_a Phi_a,s^+ phi_s``.

    ``Phi_a`` are the lowest ``n_modes`` (at most the number of measured DOFs) modes of the
    a priori model (M0, K0), ``Phi_a,s`` their rows at the measured ``dofs``.  Assumes the
    true modes lie in the span of those a priori modes; exact when they do.
    """
    dofs = np.asarray(dofs, dtype=int)
    moving = informative_dofs(dofs, M0, K0, dofs.size if n_modes is None else n_modes)
    k = moving.size if n_modes is None else min(n_modes, moving.size)
    _, phi_a = scipy.linalg.eigh(K0, M0, subset_by_index=[0, k - 1])
    return phi_a @ np.linalg.pinv(phi_a[dofs]) @ np.asarray(phi_measured)


def guyan(M, K, master):
    """Guyan (static) condensation of (M, K) onto the ``master`` DOFs:
    ``T = [I; -K_ss^-1 K_sm]``, returns ``(T^T M T, T^T K T)`` in the order of ``master``."""
    M, K = np.asarray(M, dtype=float), np.asarray(K, dtype=float)
    master = np.asarray(master, dtype=int)
    slave = np.setdiff1d(np.arange(K.shape[0]), master)
    T = np.zeros((K.shape[0], master.size))
    T[master, np.arange(master.size)] = 1.0
    if slave.size:
        T[slave] = -np.linalg.solve(K[np.ix_(slave, slave)], K[np.ix_(slave, master)])
    return T.T @ M @ T, T.T @ K @ T
