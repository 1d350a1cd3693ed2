"""Equation-error identification of symmetric M, C, K from modal data (MCKID-like).

Glossary: n DOFs, m modes; ``lam`` (m,) eigenvalues, complex ``-zeta w + i w_d`` for damped
systems, ``i omega`` for undamped ones (omega in rad/s); ``phi`` (n, m) mode shapes at all
n DOFs (expanded from the measured ones if need be).

The error matrix of eqs. (58)-(59), column j for mode j,

    E = M U + C V + K W,     U = phi Lambda^2,  V = phi Lambda,  W = phi,

is linear in the entries of M, C and K.  The identifier minimises the Euclidean
(Frobenius) norm of E over the free entries of the symmetric matrices (one unknown per
pair (i, j), i <= j), with real and imaginary parts stacked for complex modes, plus a
regularisation toward the a priori matrices; the trivial zero solution is excluded by
keeping the mass matrix fixed or by a total-mass normalisation.

Options and what they assume:

``fix="mass"`` (default)
    M is taken as known (the a priori M, or one given) and only K (and C) are found.
    Assumes the mass model is trustworthy: with a wrong M, the K found makes up for it.
``fix="normalization"``
    M, K (and C) are all found, with the sum of M's diagonal held to the a priori's
    (one heavily weighted equation).  Assumes the total lumped mass is known.
``fix="none"``
    With a ``basis`` for M that leaves part of it fixed (say the beam's own element
    masses, known from its material and section, while added point masses are found):
    that fixed part excludes the zero solution.
``keep_sparsity=True`` (default)
    Only entries nonzero in the a priori matrices are free: the connectivity of the FE
    model is kept, and far fewer modes than DOFs suffice.
``regularization=r`` (relative, default 1e-6)
    Adds ``r^2 ||A|| ^2 sum_k ((theta_k - theta_0k) / theta_0k)^2``: the minimum-deviation
    solution, each entry's change weighed relative to its a priori value; needed when
    modes are fewer than the free entries (incomplete modes), and the knob between
    trusting the data and trusting the a priori model.
``damping=True``
    C is identified too (complex modes; non-proportional damping is allowed).  With real
    normal modes (``lam`` purely imaginary) C is not identifiable and stays zero.
partially measured DOFs
    ``fit(..., dofs=...)`` takes shapes at a subset of DOFs and expands them through the
    a priori model first (SEREP, :func:`paramid.expansion.serep`), which assumes the
    a priori mode shapes span the true ones.  No more modes are used than there are
    measured DOFs that move (sensors on supports read nothing): the lowest ones.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg
from scipy.optimize import lsq_linear
from scipy.sparse.linalg import norm as sparse_norm

from .expansion import informative_dofs, serep

__all__ = ["EquationError", "ParamIdError", "check_system", "undamped_eigenvalues"]

log = logging.getLogger(__name__)


class ParamIdError(ValueError):
    """Input that the identifier cannot use; the message names the matrix or array."""


def undamped_eigenvalues(frequencies_hz):
    """``i omega`` for real normal modes at ``frequencies_hz``."""
    return 2j * np.pi * np.asarray(frequencies_hz, dtype=float)


def check_system(name, A, n=None, *, definite=True):
    """A finite, symmetric, positive (semi)definite n x n matrix, or ParamIdError."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ParamIdError(f"{name} must be a square matrix, got shape {A.shape}")
    if n is not None and A.shape[0] != n:
        raise ParamIdError(f"{name} must be {n} x {n}, got {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ParamIdError(f"{name} holds NaN or infinite entries")
    scale = max(np.abs(A).max(), 1e-300)
    if np.abs(A - A.T).max() > 1e-9 * scale:
        raise ParamIdError(f"{name} is not symmetric (largest |A - A^T| = "
                           f"{np.abs(A - A.T).max():.3g})")
    A = 0.5 * (A + A.T)
    if definite:
        # positive semidefinite to 1e-10 of its scale <=> A + 1e-10 scale I is positive
        # definite: a Cholesky factorisation says so in n^3/3 (eigvalsh took 10x longer,
        # half of a 250-DOF identification); the eigenvalue only to report a failure
        try:
            scipy.linalg.cholesky(A + 1e-10 * scale * np.eye(A.shape[0]), check_finite=False)
        except np.linalg.LinAlgError:
            low = np.linalg.eigvalsh(A)[0]
            raise ParamIdError(f"{name} is indefinite (smallest eigenvalue {low:.4g})"
                               ) from None
    return A


def _pattern(A0, keep_sparsity):
    n = A0.shape[0]
    iu = np.triu_indices(n)
    if keep_sparsity:
        keep = A0[iu] != 0
        return iu[0][keep], iu[1][keep]
    return iu


def _design(rows, cols, phi, d, n):
    """Sparse (n*m, p) matrix of the linear map theta -> vec(X phi diag(d)), X symmetric
    with X[rows[k], cols[k]] = X[cols[k], rows[k]] = theta[k]; row index i*m + j.

    Built column by column in CSC form: column k holds phi[cols_k, :] d at rows
    rows_k*m + j and, off the diagonal, phi[rows_k, :] d at rows cols_k*m + j; with
    rows_k <= cols_k (the upper triangle) both blocks are sorted, so nothing is sorted or
    summed (COO to CSR took 40% of a 1000-DOF identification)."""
    m = phi.shape[1]
    p = rows.size
    if np.any(rows > cols):
        raise ValueError("the pattern must be the upper triangle (rows <= cols)")
    j = np.arange(m)
    off = rows != cols
    indptr = np.concatenate([[0], np.cumsum(m * (1 + off))])
    indices = np.empty(indptr[-1], dtype=np.int64)
    data = np.empty(indptr[-1], dtype=np.result_type(phi, d))
    first = indptr[:-1, None] + j[None, :]  # where each column's blocks go
    second = indptr[:-1][off, None] + m + j[None, :]
    indices[first] = rows[:, None] * m + j[None, :]
    data[first] = phi[cols, :] * d[None, :]
    indices[second] = cols[off, None] * m + j[None, :]
    data[second] = phi[rows[off], :] * d[None, :]
    return sp.csc_matrix((data, indices, indptr), shape=(n * m, p))


def _symmetric(rows, cols, theta, n):
    X = np.zeros((n, n))
    X[rows, cols] = theta
    X[cols, rows] = theta
    return X


class EquationError:
    """Equation-error identifier of M, C, K (eqs. 58-59); see the module text.

    Parameters are set here, the data given to :meth:`fit`, the results read from the
    attributes with a trailing underscore (``M_``, ``C_``, ``K_``, ``residual_``).

    >>> import numpy as np
    >>> M = np.diag([1.0, 2.0]); K = np.array([[300.0, -100.0], [-100.0, 100.0]])
    >>> w2, phi = np.linalg.eig(np.linalg.solve(M, K))
    >>> lam = 1j * np.sqrt(w2)
    >>> est = EquationError(keep_sparsity=False).fit(lam, phi, M, np.eye(2) * 150.0)
    >>> np.round(est.K_, 6)
    array([[ 300., -100.],
           [-100.,  100.]])
    """

    def __init__(self, *, fix="mass", keep_sparsity=True, regularization=1e-6, damping=False,
                 normalization_weight=1e3):
        if fix not in ("mass", "normalization", "none"):
            raise ParamIdError(f"fix must be 'mass', 'normalization' or 'none', got {fix!r}")
        if regularization < 0:
            raise ParamIdError(f"regularization must be >= 0, got {regularization!r}")
        self.fix, self.keep_sparsity, self.regularization = fix, keep_sparsity, regularization
        self.damping, self.normalization_weight = damping, normalization_weight

    def __repr__(self):
        return (f"EquationError(fix={self.fix!r}, keep_sparsity={self.keep_sparsity}, "
                f"regularization={self.regularization:g}, damping={self.damping})")

    def _block(self, name, A0, d, phi, basis):
        """Design columns, start and builder of one unknown matrix."""
        n = A0.shape[0]
        if basis is None:  # every (pattern) entry of the symmetric matrix is unknown
            rows, cols = _pattern(A0 if self.keep_sparsity else np.ones_like(A0),
                                  self.keep_sparsity)
            # relative to the a priori entries (entries a priori zero: to the largest),
            # so the regularisation weighs relative changes alike
            big = max(np.abs(A0).max(), 1e-300)
            scale = np.where(A0[rows, cols] != 0, np.abs(A0[rows, cols]), big)
            D = _design(rows, cols, phi, d, n) @ sp.diags(scale)
            trace = np.where(rows == cols, scale, 0.0)
            return {"name": name, "D": D, "x0": A0[rows, cols] / scale, "scale": scale,
                    "d": d, "rest": np.zeros((n, n)), "trace": trace, "labels": None,
                    "weight": np.ones(rows.size),
                    "build": lambda x: _symmetric(rows, cols, x * scale, n)}
        basis = [tuple(item) + (1.0,) * (4 - len(item)) for item in basis]
        labels = [item[0] for item in basis]
        mats = [check_system(f"basis matrix {item[0]!r} of {name}", item[1], n, definite=False)
                for item in basis]
        start = np.array([float(item[2]) for item in basis])
        weight = np.array([float(item[3]) for item in basis])
        big = max(np.abs(start).max(), 1.0)
        scale = np.where(start != 0, np.abs(start), big)
        D = sp.csc_matrix(np.column_stack([(B @ phi * d[None, :]).reshape(-1) * sc
                                           for B, sc in zip(mats, scale, strict=True)]))
        rest = A0 - sum(v * B for v, B in zip(start, mats, strict=True))
        trace = np.array([np.trace(B) for B in mats]) * scale
        return {"name": name, "D": D, "x0": start / scale, "scale": scale, "d": d,
                "rest": rest, "trace": trace, "labels": labels, "weight": weight,
                "build": lambda x: rest + sum(v * B for v, B in zip(x * scale, mats,
                                                                     strict=True))}

    def fit(self, lam, phi, M0, K0, C0=None, *, dofs=None, basis=None):
        """Identify M, C, K from eigenvalues ``lam`` (m,) and shapes ``phi``.

        ``phi`` is (n, m) over all DOFs, or (len(dofs), m) at the DOF indices ``dofs``
        (expanded by SEREP through the a priori model).  ``M0``, ``K0`` (and ``C0``) are the
        a priori matrices: the start, the sparsity pattern and the regularisation target.

        ``basis`` (optional) parametrises a matrix by physical parameters instead of its
        entries: ``{"K": [(label, B, value0[, weight]), ...], "M": [...], "C": [...]}``
        makes ``K = K0 + sum (value - value0) B``; for example per-element stiffness
        factors and the springs of the supports.  ``weight`` (default 1) scales the
        regularisation of that parameter: how much the a priori value is trusted.  The
        values found are in ``parameters_``.  A model
        parametrised so can only change what it has: no new component appears.
        """
        M0 = check_system("a priori M", M0)
        n = M0.shape[0]
        K0 = check_system("a priori K", K0, n)
        C0 = np.zeros((n, n)) if C0 is None else check_system("a priori C", C0, n)
        lam = np.asarray(lam, dtype=complex).ravel()
        phi = np.asarray(phi)
        if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(phi))):
            raise ParamIdError("eigenvalues or mode shapes hold NaN or infinite values")
        if phi.ndim != 2 or phi.shape[1] != lam.size:
            raise ParamIdError(f"mode shapes must be (DOFs, {lam.size} modes), got {phi.shape}")
        if dofs is not None:
            dofs = np.asarray(dofs, dtype=int)
            if phi.shape[0] != dofs.size:
                raise ParamIdError(f"{phi.shape[0]} shape rows for {dofs.size} measured DOFs")
            if dofs.min() < 0 or dofs.max() >= n:
                raise ParamIdError(f"measured DOFs must be indices 0..{n - 1}")
            moving = informative_dofs(dofs, M0, K0, lam.size)
            if lam.size > moving.size:  # more modes than moving sensors: not expandable
                keep = np.argsort(np.abs(lam))[:moving.size]
                log.info("paramid: %d modes but %d moving measured DOFs: using the lowest %d",
                         lam.size, moving.size, moving.size)
                lam, phi = lam[keep], phi[:, keep]
            phi = serep(phi, dofs, M0, K0, n_modes=lam.size)
        elif phi.shape[0] != n:
            raise ParamIdError(f"mode shapes have {phi.shape[0]} rows; the a priori model has "
                               f"{n} DOFs (pass dofs= for partially measured shapes)")
        damped = self.damping and np.any(np.abs(lam.real) > 1e-12 * np.abs(lam).max())
        basis = basis or {}
        unknown = {"K": (K0, np.ones(lam.size, dtype=complex))}
        if damped:
            unknown["C"] = (C0, lam)
        if self.fix == "normalization" or (self.fix == "none" and "M" in basis):
            unknown["M"] = (M0, lam**2)
        if self.fix == "none" and "M" not in basis:
            raise ParamIdError("fix='none' needs a basis for M that leaves part of it fixed "
                               "(for example the beam's own mass), or the zero solution wins")
        known = {"M": (M0, lam**2), "C": (C0, lam)}
        fixed = sum(A0 @ phi * d[None, :] for name, (A0, d) in known.items()
                    if name not in unknown)
        blocks = [self._block(name, A0, d, phi, basis.get(name))
                  for name, (A0, d) in unknown.items()]
        if self.fix == "none" and not np.any(blocks[-1]["rest"]):
            raise ParamIdError("fix='none': the M basis covers all of M; keep part of it "
                               "fixed or use fix='normalization'")
        for blk in blocks:  # what the parametrisation leaves out stays as it is
            fixed = fixed + blk["rest"] @ phi * blk["d"][None, :]
        A = sp.hstack([blk["D"] for blk in blocks], format="csc")
        b = -np.asarray(fixed).reshape(-1)
        if np.abs(A.data.imag).max(initial=0) > 0 or np.abs(b.imag).max(initial=0) > 0:
            A = sp.vstack([A.real, A.imag], format="csc")  # complex modes: both parts vanish
            b = np.concatenate([b.real, b.imag])
        else:
            A, b = A.real, b.real
        if self.fix == "normalization":  # trace(M) = trace(M0), heavily weighted
            row = np.concatenate([blk["trace"] if blk["name"] == "M" else
                                  np.zeros(blk["x0"].size) for blk in blocks])
            target = np.trace(M0) - np.trace(blocks[-1]["rest"])
            # weighted far above the modal equations (whose right side may be all zero)
            w = self.normalization_weight * sparse_norm(A) / max(np.linalg.norm(row), 1e-300)
            A = sp.vstack([A, sp.csc_matrix(w * row)], format="csc")
            b = np.concatenate([b, [w * target]])
        x0 = np.concatenate([blk["x0"] for blk in blocks])
        weight = np.concatenate([blk["weight"] for blk in blocks])
        # minimise ||A x - b||^2 + mu^2 ||x - x0||^2 as lsqr's damped problem in y = x - x0
        rhs = b - A @ x0
        norm = max(sparse_norm(A), 1e-300)
        mu = self.regularization * norm
        if all(blk["labels"] is not None for blk in blocks):
            # physical parameters (factors, springs, masses) cannot be negative: a bounded
            # least-squares problem, small enough to solve densely
            stacked = np.vstack([A.toarray(), mu * np.diag(weight)]) / norm
            target = np.concatenate([b, mu * weight * x0]) / norm
            x = lsq_linear(stacked, target, bounds=(0.0, np.inf)).x
        else:
            # the normal equations (A^T A + mu^2 I) y = A^T rhs, y = x - x0, with unit
            # columns (Jacobi scaling) and one sparse LU: the unknowns follow the FE band,
            # so A^T A is banded and small (1000 DOF: 3000 unknowns, 0.1 s); LSQR took
            # hundreds of iterations over n x m rows (19 s at 1000 DOF).  The solution
            # agrees with LSQR's to 1e-9 (tests/paramid), and mu keeps it well posed
            An = (A / norm).tocsc()
            col2 = np.asarray(An.multiply(An).sum(axis=0)).ravel() + (mu / norm) ** 2
            scale = sp.diags(1.0 / np.sqrt(col2))
            As = An @ scale
            N = (As.T @ As + sp.diags(scale.diagonal() ** 2 * (mu / norm) ** 2)).tocsc()
            z = scipy.sparse.linalg.spsolve(N, As.T @ (rhs / norm))
            x = x0 + scale @ z
        out, k = {}, 0
        self.parameters_ = {}
        for blk in blocks:
            xk = x[k:k + blk["x0"].size]
            out[blk["name"]] = blk["build"](xk)
            if blk["labels"] is not None:
                self.parameters_.update(zip(blk["labels"], xk * blk["scale"], strict=True))
            k += blk["x0"].size
        self.K_ = out["K"]
        self.C_ = out.get("C", C0 if not damped else np.zeros((n, n)))
        self.M_ = out.get("M", M0)
        self.phi_ = phi
        self.lam_ = lam
        E = self.M_ @ phi * (lam**2)[None, :] + self.C_ @ phi * lam[None, :] + self.K_ @ phi
        self.residual_ = float(np.linalg.norm(E) / max(np.linalg.norm(self.K_ @ phi), 1e-300))
        log.debug("paramid: %d unknowns, %d equations, relative residual %.3g",
                  A.shape[1], A.shape[0], self.residual_)
        return self

    def fit_modal(self, modal, M0, K0, C0=None, *, dofs=None, shapes=None, basis=None):
        """Fit from a :class:`models.ModalData` (real normal modes; damping ratios, if any,
        give complex eigenvalues ``-zeta w + i w sqrt(1 - zeta^2)``)."""
        w = modal.omega
        if modal.damping_ratios is not None:
            z = modal.damping_ratios
            lam = -z * w + 1j * w * np.sqrt(1 - z**2)
        else:
            lam = 1j * w
        phi = modal.shapes if shapes is None else shapes
        if phi is None:
            raise ParamIdError(f"{modal.source}: parameter identification needs mode shapes")
        return self.fit(lam, phi, M0, K0, C0, dofs=dofs, basis=basis)
