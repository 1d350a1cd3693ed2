"""A 2-D plane-stress continuum model of a beam (scikit-fem): physics independent of the
beam theories, for "measured" data where shear deformation and rotary inertia matter.

The beam is a rectangle L x h meshed with biquadratic (Q2) quadrilaterals, thickness b,
plane-stress Lame parameters.  A clamped end fixes both displacements over its whole
edge; free ends are free.  Flexural modes are picked from the 2-D spectrum as those whose
mid-line deflection u_y dominates u_x; shapes are u_y on the mid-line at the sensors.

Two defects are cut into the continuum itself (so the truth differs in form from every
beam-theory candidate): a ``notch`` ``(x m, width m, depth m)`` -- the elements of the top
layers over that width removed -- and a bonded ``block`` ``(x m, width m, mass kg)`` -- the
top layer over that width made denser by the block's mass, spread over its volume.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spl

from .modal import ModalData, normalize_shapes

__all__ = ["check_plain", "clamped_modes", "plane_stress_modal_data"]


def clamped_modes(basis, K, M, beam, n_want, held=None):
    """The ``n_want`` lowest eigenpairs ``(omega^2, full-length vectors)`` of ``K, M``
    on ``basis``, each clamped end's face (x = 0 or L) fixed -- where ``held(x)`` (the
    points' coordinates, rows x, y, z) is true, if given -- ascending; the vectors are
    mass-normalised.  The start vector
    is seeded: ARPACK's own is random, and a truth that differed in its 12th digit from
    run to run made the gap-bench's answers on a notch differ between runs."""
    from skfem import condense

    fixed = [basis.get_dofs(lambda x, x0=x0: np.isclose(x[0], x0)
                            & (True if held is None else held(x))).flatten()
             for side, x0 in (("left", 0.0), ("right", beam.length))
             if getattr(beam, side) == "clamped"]
    D = np.concatenate(fixed) if fixed else np.array([], dtype=int)
    if D.size:
        Kc, Mc, _, interior = condense(K, M, D=D)
    else:
        Kc, Mc, interior = K, M, np.arange(K.shape[0])
    v0 = np.random.default_rng(0).uniform(-1.0, 1.0, Kc.shape[0])
    w2, vec = spl.eigsh(Kc, n_want, Mc, sigma=-1.0, which="LM", v0=v0)
    order = np.argsort(w2)
    full = np.zeros((K.shape[0], vec.shape[1]))
    full[interior] = vec[:, order]
    return w2[order], full


def check_plain(beam, model):
    """A ValueError unless ``beam`` is a plain beam with clamped or free ends: what a
    continuum ``model`` (named in the message) builds; its features are its own."""
    for side in ("left", "right"):
        if getattr(beam, side) not in ("clamped", "free"):
            raise ValueError(f"the {model} model takes clamped or free ends, not "
                             f"{getattr(beam, side)!r} ({side})")
    if beam.attachments or beam.segments or beam.axial_load:
        raise ValueError(f"the {model} model is of the plain beam only")


def plane_stress_modal_data(beam, n_modes, positions, *, nx=120, ny=6, notch=None,
                            block=None, source="2-D plane stress (scikit-fem)"):
    """Flexural modes of ``beam`` (clamped or free ends) from a 2-D continuum model, with
    an optional ``notch`` or bonded ``block`` (see the module text)."""
    from skfem import Basis, BilinearForm, ElementQuad2, ElementVector, MeshQuad, asm
    from skfem.helpers import dot
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    check_plain(beam, "continuum")
    L, h = beam.length, beam.height
    mesh = MeshQuad.init_tensor(np.linspace(0, L, nx + 1), np.linspace(-h / 2, h / 2, ny + 1))
    if notch is not None:
        x0, width, depth = notch
        if not (0 < depth < h / 2 and width > 0):
            raise ValueError(f"a notch must be 0 < depth < h/2 = {h / 2:g} m deep and of "
                             f"positive width, got {notch!r}")
        c = mesh.p[:, mesh.t].mean(axis=1)  # element centres
        cut = np.flatnonzero((abs(c[0] - x0) < width / 2) & (c[1] > h / 2 - depth))
        if cut.size == 0:
            raise ValueError(f"the notch {notch!r} removes no element of a {nx} x {ny} mesh")
        mesh = mesh.remove_elements(cut)
    basis = Basis(mesh, ElementVector(ElementQuad2()), intorder=4)
    lam, mu = lame_parameters(beam.youngs_modulus, beam.poisson_ratio)
    thickness = beam.width
    K = thickness * asm(linear_elasticity(2 * lam * mu / (lam + 2 * mu), mu), basis)

    layer = h / ny
    if block is not None:
        bx, bw, bm = block
        extra = bm / (bw * layer * thickness)  # kg/m^3 over the top layer's strip
    else:
        bx, bw, extra = 0.0, 0.0, 0.0

    @BilinearForm
    def mass(u, v, w):
        rho = beam.density + extra * ((abs(w.x[0] - bx) < bw / 2) & (w.x[1] > h / 2 - layer))
        return rho * thickness * dot(u, v)

    M = asm(mass, basis)
    w2, full = clamped_modes(basis, K, M, beam, 3 * n_modes + 6)
    mid = np.flatnonzero(np.isclose(mesh.p[1], 0.0))
    mid = mid[np.argsort(mesh.p[0, mid])]
    ux = full[basis.nodal_dofs[0, mid]]
    uy = full[basis.nodal_dofs[1, mid]]
    f = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    flexural = [j for j in range(len(f)) if f[j] > 1e-2 * f.max() * 1e-3 and
                np.linalg.norm(uy[:, j]) > np.linalg.norm(ux[:, j])]
    rigid_tol = 1e-3 * f[flexural].max() if flexural else 0
    flexural = [j for j in flexural if f[j] > rigid_tol][:n_modes]
    if len(flexural) < n_modes:
        raise RuntimeError(f"found {len(flexural)} flexural modes of the {n_modes} asked")
    xs = mesh.p[0, mid]
    shapes = np.column_stack([np.interp(positions, xs, uy[:, j]) for j in flexural])
    return ModalData(f[flexural], normalize_shapes(shapes), positions, source=source)
