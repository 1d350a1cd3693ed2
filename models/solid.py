"""A 3-D solid model of a beam (scikit-fem, triquadratic hexahedra): the physics a real
bar obeys and no beam theory has -- shear, rotary inertia, the Poisson effect across the
width, a clamp that holds the whole root face -- for "measured" modes of virtual tests.

The beam is a box L x b x h (x along it, y across, z up) of ``nx x ny x nz`` 27-node
hexahedra, isotropic with the beam's E, Poisson ratio and density.  A clamped end fixes
every displacement of its face; a free end is free (other ends are not modelled).  The
vertical bending modes are picked from the spectrum as those whose top-centreline
deflection u_z dominates u_x and u_y there and moves the two top edges alike (torsion
moves them oppositely); the shapes are u_z on the top centreline at the sensors.

Features are built as they are made (a truth differs in form from every beam candidate):

- ``slot`` ``(x m, width m, depth m)``: the elements of the top layers over that width
  removed (depth rounded to whole layers);
- ``pad`` ``(length m, factor)``: the clamped root held through a soft layer, the first
  elements over that length with E times ``factor``;
- ``block`` ``(x m, width m, mass kg)``: a block glued on the top over that width, its
  mass spread over the top layer there.
"""

from __future__ import annotations

import numpy as np

from .continuum import check_plain, clamped_modes
from .modal import ModalData, normalize_shapes

__all__ = ["solid_modal_data"]


def solid_modal_data(beam, n_modes, positions, *, nx=24, ny=2, nz=2, slot=None, pad=None,
                     block=None, source="3-D solid (scikit-fem)"):
    """Vertical bending modes of ``beam`` from the 3-D solid (see the module text)."""
    from skfem import Basis, BilinearForm, ElementHex2, ElementVector, MeshHex, asm
    from skfem.helpers import ddot, dot, sym_grad, trace

    check_plain(beam, "solid")
    L, b, h = beam.length, beam.width, beam.height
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
    basis = Basis(mesh, ElementVector(ElementHex2()), intorder=4)  # exact on a box
    E, nu = beam.youngs_modulus, beam.poisson_ratio
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    pad_len, pad_factor = pad if pad is not None else (0.0, 1.0)
    layer = h / nz
    bx, bw, extra = 0.0, 0.0, 0.0
    if block is not None:
        bx, bw, bm = block
        extra = bm / (bw * layer * b)

    @BilinearForm
    def stiffness(u, v, w):
        s = np.where(w.x[0] < pad_len, pad_factor, 1.0)
        eu, ev = sym_grad(u), sym_grad(v)
        return s * (2 * mu * ddot(eu, ev) + lam * trace(eu) * trace(ev))

    @BilinearForm
    def mass(u, v, w):
        rho = beam.density + extra * ((abs(w.x[0] - bx) < bw / 2) & (w.x[2] > h / 2 - layer))
        return rho * dot(u, v)

    K, M = asm(stiffness, basis), asm(mass, basis)
    w2, full = clamped_modes(basis, K, M, beam, 3 * n_modes + 8)
    p = mesh.p
    top = np.isclose(p[2], h / 2)
    centre = np.flatnonzero(top & np.isclose(p[1], 0.0))
    centre = centre[np.argsort(p[0, centre])]
    edges = [np.flatnonzero(top & np.isclose(p[1], s * b / 2)) for s in (-1, 1)]
    edges = [e[np.argsort(p[0, e])] for e in edges]
    u = [full[basis.nodal_dofs[k, centre]] for k in range(3)]
    uz_edges = [full[basis.nodal_dofs[2, e]] for e in edges]
    f = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    bending = []
    for j in range(len(f)):
        z = np.linalg.norm(u[2][:, j])
        if f[j] <= 1e-3 * f.max() or z <= np.linalg.norm(u[0][:, j]) or \
                z <= np.linalg.norm(u[1][:, j]):
            continue
        alike = float(uz_edges[0][:, j] @ uz_edges[1][:, j])
        if alike > 0:  # torsion moves the two top edges oppositely
            bending.append(j)
    bending = bending[:n_modes]
    if len(bending) < n_modes:
        raise RuntimeError(f"found {len(bending)} bending modes of the {n_modes} asked")
    xs = p[0, centre]
    shapes = np.column_stack([np.interp(positions, xs, u[2][:, j]) for j in bending])
    return ModalData(f[bending], normalize_shapes(shapes), positions, source=source)
