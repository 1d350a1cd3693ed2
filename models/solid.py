"""A 3-D solid model of a beam (scikit-fem, triquadratic hexahedra): the physics a real
bar obeys and no beam theory has -- shear, rotary inertia, the Poisson effect across the
width, a clamp that holds the root face, torsion and lateral bending -- for "measured"
modes and records of virtual tests.

The beam is a box L x b x h (x along it, y across, z up) of ``nx x ny x nz`` 27-node
hexahedra, isotropic with the beam's E, Poisson ratio and density.  A clamped end fixes
every displacement of its face (or of the part ``clamp_fraction`` of its height from the
bottom: a clamp that holds part of the root face); a free end is free (other ends are
not modelled).  :func:`solid_modes` returns every mode of the solid up to the asked count
with its kind -- ``bending`` (vertical: u_z dominates the top centreline and moves the two
top edges alike), ``torsion`` (the top edges move oppositely), ``lateral`` (u_y
dominates), ``axial`` (u_x dominates) -- and its mass-normalised u_z at sensors (x, y) on
the top surface, so FRFs and ambient records can be synthesised from it.
:func:`solid_modal_data` keeps the vertical bending modes at centreline sensors.

Features are built as they are made (a truth differs in form from every beam candidate):

- ``slot`` ``(x m, width m, depth m)``: the elements of the top layers over that width
  removed (depth rounded to whole layers);
- ``pad`` ``(length m, factor)``: the clamped root held through a soft layer, the first
  elements over that length with E times ``factor``;
- ``block`` ``(x m, width m, mass kg)`` or ``blocks`` (a list of them): a block glued on
  the top over that width, its mass spread over the top layer there, exactly its mass as
  the quadrature integrates it (accelerometers are small blocks);
- ``taper``: the height at x = L over the height at x = 0 (linear between).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .continuum import check_plain, clamped_modes
from .modal import ModalData, normalize_shapes

__all__ = ["SolidModes", "solid_modal_data", "solid_modes"]


@dataclass(frozen=True, eq=False)
class SolidModes:
    """Modes of a solid: ``frequencies_hz`` (n,), ``kinds`` (n,), ``uz`` (sensors, n) the
    mass-normalised vertical displacement (m/sqrt(kg)) at ``sensors`` ((k, 2): x, y in m)."""

    frequencies_hz: np.ndarray
    kinds: tuple
    uz: np.ndarray
    sensors: np.ndarray

    def of_kind(self, kind="bending"):
        """Column indices of the modes of ``kind``."""
        return np.array([j for j, k in enumerate(self.kinds) if k == kind], dtype=int)


def _kind(u, uz_edges):
    """A mode's kind from its top-centreline (u_x, u_y, u_z) and its top edges' u_z."""
    n = [np.linalg.norm(c) for c in u]
    edges = np.linalg.norm(uz_edges[0]) + np.linalg.norm(uz_edges[1])
    alike = float(uz_edges[0] @ uz_edges[1])
    if alike < 0 and edges > n[1]:
        return "torsion"  # the two top edges move oppositely
    if n[2] > n[0] and n[2] > n[1]:
        return "bending"
    return "lateral" if n[1] >= n[0] else "axial"


def solid_modes(beam, n_modes, sensors, *, nx=24, ny=2, nz=2, slot=None, pad=None,
                block=None, blocks=(), taper=None, clamp_fraction=1.0):
    """The ``n_modes`` lowest elastic modes of ``beam`` as a solid (see the module text)."""
    from skfem import Basis, BilinearForm, ElementHex2, ElementVector, Functional, MeshHex, asm
    from skfem.helpers import ddot, dot, sym_grad, trace

    check_plain(beam, "solid")
    L, b, h = beam.length, beam.width, beam.height
    sensors = np.atleast_2d(np.asarray(sensors, dtype=float))
    if sensors.shape[1] != 2 or np.any(abs(sensors[:, 1]) > b / 2 + 1e-12):
        raise ValueError(f"sensors must be (x, y) pairs on the top surface (|y| <= "
                         f"{b / 2:g} m), got {sensors.tolist()}")
    if not 0 < clamp_fraction <= 1:
        raise ValueError(f"clamp_fraction must be in (0, 1], got {clamp_fraction!r}")
    ratio = 1.0 if taper is None else float(taper)
    if not ratio > 0:
        raise ValueError(f"taper must be a positive height ratio, got {taper!r}")

    def top(x):  # the top surface's z at x
        return h / 2 * (1 + (ratio - 1) * x / L)

    mesh = MeshHex.init_tensor(np.linspace(0, L, nx + 1), np.linspace(-b / 2, b / 2, ny + 1),
                               np.linspace(-h / 2, h / 2, nz + 1))
    if slot is not None:
        x0, width, depth = slot
        c = mesh.p[:, mesh.t].mean(axis=1)
        cut = np.flatnonzero((abs(c[0] - x0) < width / 2) & (c[2] > h / 2 - depth))
        if cut.size == 0 or not 0 < depth < h:
            raise ValueError(f"the slot {slot!r} removes no element of a {nx} x {ny} x {nz} "
                             f"mesh (or is deeper than the beam)")
        mesh = mesh.remove_elements(cut)
    if ratio != 1.0:
        p = mesh.p.copy()
        p[2] *= 1 + (ratio - 1) * p[0] / L
        mesh = MeshHex(p, mesh.t)
    basis = Basis(mesh, ElementVector(ElementHex2()), intorder=4)  # exact on a box
    E, nu = beam.youngs_modulus, beam.poisson_ratio
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    pad_len, pad_factor = pad if pad is not None else (0.0, 1.0)
    glued = [*([block] if block is not None else []), *blocks]

    @BilinearForm
    def stiffness(u, v, w):
        s = np.where(w.x[0] < pad_len, pad_factor, 1.0)
        eu, ev = sym_grad(u), sym_grad(v)
        return s * (2 * mu * ddot(eu, ev) + lam * trace(eu) * trace(ev))

    def under(x, bx, bw):  # the top layer under a block
        layer = 2 * top(bx) / nz
        return (abs(x[0] - bx) < bw / 2) & (x[2] > top(x[0]) - layer)

    # each block's density from the volume the quadrature sees under it, so that its
    # mass is exact even when it is narrower than an element (an accelerometer's 10 mm
    # on 17 mm elements: the nominal volume gave 0.5-1.5 times the mass)
    seen = [float(asm(Functional(lambda w, bx=bx, bw=bw: under(w.x, bx, bw) * 1.0),
                      basis.with_element(ElementHex2()))) for bx, bw, _ in glued]
    for (bx, bw, bm), v in zip(glued, seen, strict=True):
        if v <= 0:
            raise ValueError(f"the block {(bx, bw, bm)!r} covers no quadrature point of a "
                             f"{nx} x {ny} x {nz} mesh: widen it or refine the mesh")

    @BilinearForm
    def mass(u, v, w):
        rho = beam.density
        for (bx, bw, bm), vol in zip(glued, seen, strict=True):
            rho = rho + bm / vol * under(w.x, bx, bw)
        return rho * dot(u, v)

    K, M = asm(stiffness, basis), asm(mass, basis)
    bottom = -h / 2

    def held(x):
        return x[2] <= bottom + clamp_fraction * (top(x[0]) - bottom) + 1e-9 * h

    rigid = sum(getattr(beam, s) == "free" for s in ("left", "right")) == 2
    w2, full = clamped_modes(basis, K, M, beam, n_modes + (6 if rigid else 0),
                             held=None if clamp_fraction == 1 else held)
    p = mesh.p
    on_top = np.isclose(p[2], top(p[0]), rtol=0, atol=1e-9 * h)
    ys = np.unique(np.round(p[1, on_top], 12))

    def line(y):
        idx = np.flatnonzero(on_top & np.isclose(p[1], y, rtol=0, atol=1e-9 * b))
        return idx[np.argsort(p[0, idx])]

    lines = [line(y) for y in ys]
    centre = lines[int(np.argmin(abs(ys)))]
    u = [full[basis.nodal_dofs[k, centre]] for k in range(3)]
    uz_edges = [full[basis.nodal_dofs[2, e]] for e in (lines[0], lines[-1])]
    f = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    elastic = [j for j in range(len(f)) if f[j] > 1e-3 * f.max()][:n_modes]
    uz_lines = [(p[0, e], full[basis.nodal_dofs[2, e]]) for e in lines]
    uz = np.empty((len(sensors), len(elastic)))
    for i, (x, y) in enumerate(sensors):
        k = int(np.clip(np.searchsorted(ys, y) - 1, 0, len(ys) - 2))
        t = (y - ys[k]) / (ys[k + 1] - ys[k])
        for c, j in enumerate(elastic):
            lo = np.interp(x, uz_lines[k][0], uz_lines[k][1][:, j])
            hi = np.interp(x, uz_lines[k + 1][0], uz_lines[k + 1][1][:, j])
            uz[i, c] = (1 - t) * lo + t * hi
    kinds = tuple(_kind([c[:, j] for c in u], [e[:, j] for e in uz_edges]) for j in elastic)
    return SolidModes(f[elastic], kinds, uz, sensors)


def solid_modal_data(beam, n_modes, positions, *, source="3-D solid (scikit-fem)", **options):
    """The first ``n_modes`` vertical bending modes of ``beam`` as a solid, shapes u_z at
    ``positions`` on the top centreline; ``options`` as :func:`solid_modes`."""
    positions = np.asarray(positions, dtype=float)
    sensors = np.column_stack([positions, np.zeros_like(positions)])
    modes = solid_modes(beam, 3 * n_modes + 8, sensors, **options)
    bending = modes.of_kind("bending")[:n_modes]
    if len(bending) < n_modes:
        raise RuntimeError(f"found {len(bending)} bending modes of the {n_modes} asked")
    return ModalData(modes.frequencies_hz[bending], normalize_shapes(modes.uz[:, bending]),
                     positions, source=source)
