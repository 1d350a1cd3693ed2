"""Exact dynamic stiffness of Euler-Bernoulli beams and the Wittrick-Williams root count.

A uniform member of length h under axial load P (tension positive) vibrating at omega has
the exact solution ``W(x) = a e^(-l1 x) + b e^(-l1 (h - x)) + c cos(l2 x) + d sin(l2 x)``
(wavenumbers as in :mod:`models.exact`).  The decaying exponentials, one from each end,
keep every entry of order one at any frequency: nothing overflows and no sign is lost,
unlike the ``cosh, sinh`` basis.  Its end forces ``[Q(0), -M(0), -Q(h), M(h)]`` (M = EI W'',
Q = EI W''' - P W', the boundary terms of the energy) over its end displacements
``[w(0), theta(0), w(h), theta(h)]`` are the member's dynamic stiffness, exact, symmetric.

Wittrick & Williams (1971): the number of natural frequencies below omega is
``J = J0 + s{K(omega)}``, s the number of negative eigenvalues of the assembled dynamic
stiffness (supports removed, springs and ``-omega^2`` masses added at nodes) and J0 the
number of natural frequencies of the members with both ends clamped that lie below omega.
Each member here is cut so short (``l2 h <= 2``, below the clamped-clamped first root in
l2 h, which is at least pi for any axial load) that ``J0 = 0``: the count is the inertia
of one symmetric matrix.  It brackets every root, so none is missed or invented; each is
refined by Brent's method on a determinant the caller gives (the closed form) when its
sign changes across the bracket and the count confirms the root, else on the eigenvalue
of the dynamic stiffness that crosses zero there.

Glossary: omega in rad/s; bL = (m omega^2 / EI)^(1/4) L, dimensionless; a station is a
point where the section changes or something is attached.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

__all__ = ["count", "dsm_frequencies", "dsm_mode_shape", "mesh_for", "rigid_modes"]

# l1 h and l2 h at most this: the clamped-clamped member's first root in l2 h is 4.730
# unloaded, tends to pi under high tension and 2 pi at the buckling load, so J0 = 0 with
# room to spare; and no member is shorter than it must be (each frequency gets the
# coarsest such mesh), which keeps the basis well conditioned
MAX_LH = 2.0
RIGID_BL = 1e-2  # roots below this bL are rigid-body modes, as in models.exact
GRID_STEP = math.pi / 4  # root spacing in bL is about pi; closer roots are bisected apart


def _wavenumbers(EI, m, P, omega):
    a = P / (2 * EI)
    root = np.sqrt(a * a + m * omega * omega / EI)
    return np.sqrt(root + a), np.sqrt(root - a)


def _stations(beam):
    xs = {0.0, float(beam.length)}
    xs.update(float(a.position) for a in beam.attachments)
    for s in beam.segments:
        xs.update((float(s.start), float(s.end)))
    return np.array(sorted(xs))


class _Mesh:
    """Members (start, length, EI, m) short enough for J0 = 0 up to ``omega_max``."""

    def __init__(self, beam, omega_max):
        self.beam = beam
        self.omega_max = omega_max
        starts, lengths, eis, ms = [], [], [], []
        xs = _stations(beam)
        for x0, x1 in zip(xs[:-1], xs[1:], strict=True):
            xm, sf, mf = 0.5 * (x0 + x1), 1.0, 1.0
            for s in beam.segments:
                if s.start <= xm <= s.end:
                    sf *= s.stiffness_factor
                    mf *= s.mass_factor
            EI, m = beam.EI * sf, beam.mass_per_length * mf
            n = max(1, math.ceil(max(_wavenumbers(EI, m, beam.axial_load, omega_max))
                                 * (x1 - x0) / MAX_LH))
            h = (x1 - x0) / n
            for i in range(n):
                starts.append(x0 + i * h)
                lengths.append(h)
                eis.append(EI)
                ms.append(m)
        self.starts, self.h = np.array(starts), np.array(lengths)
        self.EI, self.m = np.array(eis), np.array(ms)
        self.nodes = np.append(self.starts, beam.length)
        n_nodes = self.nodes.size
        # point stiffness and mass per DOF (w, theta at each node)
        self.k_point, self.m_point = np.zeros(2 * n_nodes), np.zeros(2 * n_nodes)
        for a in beam.attachments:
            i = int(np.argmin(abs(self.nodes - a.position)))
            self.k_point[2 * i] += a.translational
            self.k_point[2 * i + 1] += a.rotational
            self.m_point[2 * i] += a.mass
            self.m_point[2 * i + 1] += a.rotary_inertia
        fixed = set()
        for kind, i in ((beam.left, 0), (beam.right, n_nodes - 1)):
            if kind in ("clamped", "pinned"):
                fixed.add(2 * i)
            if kind in ("clamped", "sliding"):
                fixed.add(2 * i + 1)
        self.free = np.setdiff1d(np.arange(2 * n_nodes), sorted(fixed))

    def _basis(self, omega, x):
        """(n_omega, n_members, 4 rows W..W''', 4 functions) at local ``x`` (n_members,)."""
        l1, l2 = _wavenumbers(self.EI, self.m, self.beam.axial_load, omega[:, None])
        e1, e2 = np.exp(-l1 * x), np.exp(-l1 * (self.h - x))
        c, s = np.cos(l2 * x), np.sin(l2 * x)
        rows = [[e1, e2, c, s],
                [-l1 * e1, l1 * e2, -l2 * s, l2 * c],
                [l1**2 * e1, l1**2 * e2, -(l2**2) * c, -(l2**2) * s],
                [-(l1**3) * e1, l1**3 * e2, l2**3 * s, -(l2**3) * c]]
        return np.moveaxis(np.array(rows), (0, 1), (2, 3))

    def _ends(self, omega):
        """(D, F): end displacements and end forces of the basis, per omega and member."""
        b0 = self._basis(omega, np.zeros_like(self.h))
        b1 = self._basis(omega, self.h)
        EI, P = self.EI[None, :, None], self.beam.axial_load

        def moment(b):
            return EI * b[..., 2, :]

        def shear(b):
            return EI * b[..., 3, :] - P * b[..., 1, :]

        D = np.stack([b0[..., 0, :], b0[..., 1, :], b1[..., 0, :], b1[..., 1, :]], axis=-2)
        F = np.stack([shear(b0), -moment(b0), -shear(b1), moment(b1)], axis=-2)
        return D, F

    def stiffness(self, omega):
        """Assembled dynamic stiffness over the free DOFs, (n_omega, n_free, n_free)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        D, F = self._ends(omega)
        # K = F D^-1, i.e. K^T = solve(D^T, F^T); K is symmetric (checked in the tests)
        ke = np.swapaxes(np.linalg.solve(np.swapaxes(D, -1, -2), np.swapaxes(F, -1, -2)),
                         -1, -2)
        n = self.nodes.size * 2
        K = np.zeros((omega.size, n, n))
        for parity in (0, 1):  # members of one parity share no DOF: no repeated index
            e = np.arange(parity, self.h.size, 2)
            dof = 2 * e[:, None] + np.arange(4)
            K[:, dof[:, :, None], dof[:, None, :]] += ke[:, e]
        diag = self.k_point[None, :] - omega[:, None] ** 2 * self.m_point[None, :]
        K[:, np.arange(n), np.arange(n)] += diag
        return K[:, self.free[:, None], self.free[None, :]]

    def eigenvalue(self, omega, k):
        """The k-th smallest eigenvalue (0-based) of the dynamic stiffness at one omega,
        from its band (half-bandwidth 3) alone."""
        A = self.stiffness(omega)[0]
        ab = np.zeros((4, A.shape[0]))
        for r in range(4):
            ab[3 - r, r:] = np.diagonal(A, r)
        return float(scipy.linalg.eigvals_banded(ab, select="i", select_range=(k, k))[0])

    def count(self, omega):
        """Natural frequencies below each omega (Wittrick-Williams, J0 = 0)."""
        lam = np.linalg.eigvalsh(self.stiffness(omega))
        return np.count_nonzero(lam < 0, axis=-1)

    def member_coefficients(self, omega, u_full):
        """Basis coefficients (n_members, 4) of each member for nodal displacements."""
        D, _ = self._ends(np.array([omega]))
        q = np.stack([u_full[0:-2:2], u_full[1:-2:2], u_full[2::2], u_full[3::2]], axis=-1)
        return np.linalg.solve(D[0], q[..., None])[..., 0]


def mesh_for(beam, omega_max):
    """The member mesh of ``beam`` valid (J0 = 0) up to ``omega_max`` (rad/s)."""
    return _Mesh(beam, omega_max)


class _Counter:
    """Wittrick-Williams counts at any omegas, each on a mesh at most twice as fine as the
    coarsest valid one (one mesh per octave of bL)."""

    def __init__(self, beam):
        self.beam, self.w0, self.meshes = beam, _omega_scale(beam), {}

    def mesh(self, omega):
        bl = math.sqrt(max(float(omega), 1e-300) / self.w0)
        level = max(0, math.ceil(math.log2(bl))) if bl > 1 else 0
        if level not in self.meshes:
            self.meshes[level] = _Mesh(self.beam, self.w0 * 4.0**level)
        return self.meshes[level]

    def count(self, omegas):
        omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
        meshes = [self.mesh(w) for w in omegas]
        out = np.empty(omegas.size, dtype=int)
        for mesh in {id(m): m for m in meshes}.values():
            idx = [i for i, m in enumerate(meshes) if m is mesh]
            out[idx] = mesh.count(omegas[idx])
        return out


def count(beam, omega):
    """How many natural frequencies of ``beam`` lie below ``omega`` (rad/s), exactly,
    rigid-body modes included.

    >>> from models.beam import Beam
    >>> b = Beam(1.0, 0.02, 0.005, 70e9, 2700, left="pinned", right="pinned")
    >>> w1 = (math.pi / 1.0) ** 2 * math.sqrt(b.EI / b.mass_per_length)  # n = 1
    >>> [int(count(b, w1 * r)) for r in (0.99, 1.01, 3.99, 4.01)]
    [0, 1, 1, 2]
    """
    return int(_Counter(beam).count(omega)[0])


def rigid_modes(beam):
    """How many rigid-body modes the supports and springs leave: :attr:`Beam.rigid_modes`
    (counted from the kinematics, exactly).

    >>> from models.beam import Beam
    >>> rigid_modes(Beam(1.0, 0.02, 0.005, 70e9, 2700, left="pinned", right="free"))
    1
    """
    return beam.rigid_modes


def _omega_scale(beam):
    return math.sqrt(beam.EI / beam.mass_per_length) / beam.length**2


def dsm_frequencies(beam, n_modes=5, *, det=None):
    """The lowest ``n_modes`` elastic natural frequencies (rad/s) of ``beam``, each root
    bracketed by the Wittrick-Williams count.

    ``det(omega)``, optional, is a determinant of the same frequency equation (the closed
    form); a root is refined on it when its sign changes across the bracket, and kept
    when the count confirms it, else on the eigenvalue of the dynamic stiffness that
    crosses zero in the bracket.
    """
    if n_modes < 1:
        return np.zeros(0)
    w0 = _omega_scale(beam)

    def omega(bl):
        return np.asarray(bl) ** 2 * w0

    counter = _Counter(beam)
    n_rigid = rigid_modes(beam)
    target = n_rigid + n_modes
    bl_hi = (n_modes + 2) * math.pi
    while True:
        grid = np.append(np.arange(RIGID_BL, bl_hi, GRID_STEP), bl_hi)
        counts = counter.count(omega(grid))
        if counts[-1] >= target:
            break
        if bl_hi > 1e4:
            raise RuntimeError(f"{beam!r}: found only {counts[-1] - n_rigid} natural "
                               f"frequencies below bL = {bl_hi:.4g}")
        bl_hi *= 1.5
    counts[0] = min(counts[0], n_rigid)  # the rigid-body modes lie below RIGID_BL
    brackets = []
    for k in range(n_rigid + 1, target + 1):
        i = int(np.argmax(counts >= k))
        a, b, ca, cb = grid[i - 1], grid[i], counts[i - 1], counts[i]
        for _ in range(80):  # isolate root k: exactly k - 1 below a, k below b
            if ca == k - 1 and cb == k:
                break
            mid = 0.5 * (a + b)
            cm = int(counter.count(omega(mid))[0])
            if cm >= k:
                b, cb = mid, cm
            else:
                a, ca = mid, cm
        brackets.append((a, b, k))
    roots = np.array([_refine_det(a, b, omega, det) for a, b, _ in brackets])
    # a root of ``det`` is kept where the count confirms it: k - 1 just below, k above
    ok = np.isfinite(roots)
    if ok.any():
        near = counter.count(omega(np.concatenate([roots[ok] * (1 - CONFIRM),
                                                   roots[ok] * (1 + CONFIRM)])))
        ks = np.array([k for _, _, k in brackets])[ok]
        m = ok.sum()
        ok[ok] = (near[:m] == ks - 1) & (near[m:] == ks)
    for j in np.flatnonzero(~ok):
        a, b, k = brackets[j]
        roots[j] = _refine_dsm(counter.mesh(omega(b)), omega, a, b, k)
    return omega(roots)


# a determinant's root is kept when the count changes across r (1 -+ CONFIRM): its error
# is then below CONFIRM relative (the dynamic stiffness's eigenvalue there is ~1e-10 of
# its norm, far above round-off)
CONFIRM = 1e-10


def _refine_det(a, b, omega, det):
    """The root of ``det`` in (a, b) (bL), or NaN when there is none to bracket."""
    if det is None:
        return math.nan
    da, db = det(float(omega(a))), det(float(omega(b)))
    if not (np.isfinite(da) and np.isfinite(db)) or np.sign(da) == np.sign(db):
        return math.nan
    return brentq(lambda y: det(float(omega(y))), a, b, xtol=1e-14, rtol=1e-14)


def _refine_dsm(mesh, omega, a, b, k):
    """The root k in (a, b) in bL (count k - 1 at a, k at b) on the dynamic stiffness."""
    if b - a <= 1e-13 * b:  # a repeated root, bisected to the end
        return 0.5 * (a + b)
    # the k-th eigenvalue crosses zero in (a, b): >= 0 at a, < 0 at b
    return brentq(lambda y: mesh.eigenvalue(omega(y), k - 1), a, b, xtol=1e-14, rtol=1e-14)


def dsm_mode_shape(beam, omega, x, *, mesh=None):
    """Deflection at positions ``x`` (m) of the mode at ``omega`` (rad/s), from the null
    vector of the dynamic stiffness and each member's exact solution; largest magnitude
    (over the beam) 1 and positive."""
    mesh = mesh if mesh is not None else _Counter(beam).mesh(omega)
    lam, vec = np.linalg.eigh(mesh.stiffness(omega)[0])
    u = np.zeros(2 * mesh.nodes.size)
    u[mesh.free] = vec[:, int(np.argmin(abs(lam)))]
    coef = mesh.member_coefficients(omega, u)

    def w(xs):
        xs = np.asarray(xs, dtype=float)
        e = np.clip(np.searchsorted(mesh.nodes, xs, side="right") - 1, 0, mesh.h.size - 1)
        local = xs - mesh.starts[e]
        l1, l2 = _wavenumbers(mesh.EI[e], mesh.m[e], beam.axial_load, omega)
        funcs = np.column_stack([np.exp(-l1 * local), np.exp(-l1 * (mesh.h[e] - local)),
                                 np.cos(l2 * local), np.sin(l2 * local)])
        return np.sum(funcs * coef[e], axis=1)

    fine = np.union1d(np.linspace(0.0, beam.length, 401), mesh.nodes)
    peak = w(fine)
    return w(x) / peak[np.argmax(abs(peak))]
