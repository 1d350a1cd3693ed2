"""Eigen-sensitivities: a beam's FE modal data and its derivatives in the parameters that
make the beam (an added mass, its position, a spring, a stiffness factor, a load).

For mass-normalised modes of ``K phi = lambda M phi`` (Fox & Kapoor 1968, AIAA J. 6(12);
Nelson 1976 for the mode's own component):

    d lambda_i = phi_i^T (dK - lambda_i dM) phi_i
    d phi_i    = sum_{j != i} phi_j phi_j^T (dK - lambda_i dM) phi_i / (lambda_i - lambda_j)
                 - 1/2 (phi_i^T dM phi_i) phi_i

with the sum over every mode of the model (the full decomposition: the expansion is then
exact).  ``dK`` and ``dM`` are differences on the same DOFs, taken where the parameter
acts and no eigen-solve: of the attachments alone where only they change, of the elements
beside the node that a segment's end carries with it (central differences, the sensors'
interpolation moving too), else of the assembled matrices on the same nodes; a parameter
no node can follow (a segment end appearing, or leaving an end of the beam) falls back to
a difference of the modal data.  One call gives the frequencies, the shapes at the sensors
and their Jacobian for about the cost of one response: a least-squares fit with ``k``
parameters saves ``k`` solves per iteration.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import scipy.linalg

from .beam import (
    Beam,
    _place,
    assemble,
    attachment_blocks,
    element_blocks,
    fe_modal_data,
    interpolation_matrix,
)
from .modal import ModalData, rayleigh_quotients

__all__ = ["modal_sensitivities"]



def _step(value, low, high, log):
    """A forward step (backward at the upper bound) of ``value`` within [low, high]."""
    h = 1e-6 * (abs(value) if log else (high - low))
    h = max(h, 1e-12 * max(abs(value), 1.0))
    return -h if value + h > high else h


def modal_sensitivities(make_beam, values, n_modes, positions, *, parameters,
                        theory="euler", n_elements=30, lazy=False, cache=None):
    """The modal data of ``make_beam(values)`` (FE, ``n_elements``, shapes at
    ``positions`` scaled to a largest entry of +1) and its derivatives: ``(md, dF, dS)``
    with ``dF`` (modes, k) in Hz per parameter unit and ``dS`` (sensors, modes, k).
    ``parameters`` (each with ``low``, ``high`` and ``log``: :class:`search.stats.Parameter`)
    keep the difference steps inside their ranges.  ``lazy=True``: ``(md, derivatives)``
    with ``derivatives()`` giving ``(dF, dS)`` when called (an optimizer's rejected trial
    point never needs them).  ``cache``: where the assemblies' pieces are kept
    (:class:`models.cache.ModelCache`)."""
    values = np.asarray(values, dtype=float)
    bounds = [(p.low, p.high) for p in parameters]
    logs = [p.log for p in parameters]
    fe = assemble(make_beam(list(values)), n_elements, theory=theory, cache=cache)
    lam, phi = scipy.linalg.eigh(fe.K, fe.M, driver="gvd", check_finite=False)
    if lam[0] < -1e-8 * max(abs(lam[-1]), 1.0):
        raise ValueError(f"K is not positive semi-definite (eigenvalue {lam[0]:.4g}): an axial "
                         f"compression beyond the buckling load, or a negative stiffness")
    r = fe.beam.rigid_modes  # counted from the supports, as FEModel.modes
    sel = np.arange(r, min(r + n_modes, lam.size))
    lam = lam.copy()
    lam[sel] = rayleigh_quotients(fe.K, fe.M, phi[:, sel])  # as modal_analysis's
    f_all = np.sqrt(np.maximum(lam, 0.0)) / (2 * math.pi)
    T = fe.interpolation(positions)
    U = T @ phi[:, sel]
    peak_at = np.argmax(abs(U), axis=0)
    cols = np.arange(sel.size)
    c = U[peak_at, cols]
    c = np.where(c == 0, 1.0, c)
    md = ModalData(f_all[sel], U / c, np.asarray(positions, dtype=float),
                   source=f"{fe!r} (sensitivities)")
    def derivatives():
        return _derivatives(make_beam, values, bounds, logs, theory, n_elements, positions,
                            fe, lam, phi, sel, T, U, c, peak_at, md, cache)
    if lazy:
        return md, derivatives
    return (md, *derivatives())


def _derivatives(make_beam, values, bounds, logs, theory, n_elements, positions, fe, lam,
                 phi, sel, T, U, c, peak_at, md, cache):
    k = values.size
    cols = np.arange(sel.size)
    dF, dS = np.zeros((sel.size, k)), np.zeros((U.shape[0], sel.size, k))
    lam_s = lam[sel]
    denom = lam_s[None, :] - lam[:, None]  # (all modes, selected): lambda_i - lambda_j
    denom[sel, cols] = np.inf  # the mode's own term is Nelson's, below
    for p in range(k):
        lo, hi = bounds[p]
        step = _step(values[p], lo, hi, logs[p])
        for h in (step, -step):  # the other side when a step leaves the solvable (buckling)
            try:
                column = _column(make_beam, values, p, h, theory, n_elements, positions,
                                 fe, sel, md, cache)
                break
            except (ValueError, np.linalg.LinAlgError):
                column = None
        if column is None:
            raise ValueError(f"no response on either side of parameter {p} = {values[p]:g}")
        if column[0] == "modal":
            dF[:, p], dS[:, :, p] = column[1], column[2]
            continue
        _, dofs, dK, dM, dT = column  # d/dp of K, M on the free DOFs ``dofs`` (None: all)
        near = phi if dofs is None else phi[dofs]
        A, B = near.T @ dK @ near[:, sel], near.T @ dM @ near[:, sel]
        G = A - B * lam_s[None, :]
        dlam = G[sel, cols]
        C = G / denom
        C[sel, cols] = -0.5 * B[sel, cols]
        dU = T @ (phi @ C)
        if dT is not None:  # nodes that follow a segment's end: T moves too
            dU = dU + dT @ phi[:, sel]
        dF[:, p] = dlam / (8 * math.pi**2 * np.maximum(md.frequencies_hz, 1e-300))
        dc = dU[peak_at, cols]
        dS[:, :, p] = dU / c - U * (dc / c**2)
    return dF, dS


def _column(make_beam, values, p, h, theory, n_elements, positions, fe, sel, md, cache):
    """The derivatives in parameter ``p`` (a step ``h``): ("matrices", dofs, dK, dM, dT),
    d/dp of K and M on the free DOFs ``dofs`` (None: all of them) and of the sensors'
    interpolation T (None: unmoved), or -- when no node can follow (a segment end appears,
    or leaves an end of the beam) -- ("modal", dF, dS) from the modal data's difference.
    Where only attachments change, from theirs alone (:func:`_attachment_delta`); where a
    segment's end moves, on these nodes with the node at that end moved with it (the same
    DOFs), by central differences of the elements beside the moved nodes
    (:func:`_moved_delta`: K goes as a length^-3, and a one-sided difference's h error,
    cancelling in the modes' projections, is 1% of a frequency's derivative)."""
    moved = values.copy()
    moved[p] += h
    beam = make_beam(list(moved))
    nodes = _following(fe.nodes, fe.beam, beam)
    if nodes is fe.nodes and _only_attachments_differ(fe.beam, beam):
        dofs, dK, dM = _attachment_delta(fe, beam)
        return "matrices", dofs, dK / h, dM / h, None
    if nodes is fe.nodes:
        fe2 = assemble(beam, theory=theory, nodes=nodes, cache=cache)
        dK, dM = fe2.K - fe.K, fe2.M - fe.M
        touched = np.flatnonzero(np.any(dK != 0, axis=1) | np.any(dM != 0, axis=1))
        ix = np.ix_(touched, touched)  # a segment's factor: the elements inside it alone
        return "matrices", touched, dK[ix] / h, dM[ix] / h, None
    if nodes is not None:
        moved[p] -= 2 * h
        before = make_beam(list(moved))
        nodes_before = _following(fe.nodes, fe.beam, before)
        if nodes_before is not None and nodes_before is not fe.nodes:
            return _moved_delta(fe, (beam, nodes), (before, nodes_before), 2 * h, positions,
                                theory, cache)
    md2 = fe_modal_data(assemble(beam, n_elements, theory=theory, cache=cache), sel.size,
                        positions)
    s2 = md2.shapes * np.sign(np.sum(md2.shapes * md.shapes, axis=0))
    return "modal", (md2.frequencies_hz - md.frequencies_hz) / h, (s2 - md.shapes) / h


def _moved_delta(fe, after, before, step, positions, theory, cache):
    """("matrices", dofs, dK, dM, dT): the central difference over ``step`` of the models
    ``after`` and ``before`` ((Beam, nodes) each: ``fe``'s beam with a segment's end moved,
    and its nodes following it), from the elements beside the moved nodes and the
    attachments whose place moved with them; the whole assemblies' difference when the
    two differ in more (a segment's factor, a field of the beam)."""
    (b1, n1), (b0, n0) = after, before
    same = all(getattr(b1, f) == getattr(b0, f) == getattr(fe.beam, f)
               for f in _FIELDS_BUT_PARTS)
    factors = [[(s.stiffness_factor, s.mass_factor) for s in b.segments]
               for b in (b1, b0, fe.beam)]
    if not same or factors[0] != factors[1] or factors[0] != factors[2] or len(
            b1.attachments) != len(b0.attachments):
        fe1 = assemble(b1, theory=theory, nodes=n1, cache=cache)
        fe0 = assemble(b0, theory=theory, nodes=n0, cache=cache)
        return ("matrices", None, (fe1.K - fe0.K) / step, (fe1.M - fe0.M) / step,
                (fe1.interpolation(positions) - fe0.interpolation(positions)) / step)
    at = np.flatnonzero((n1 != fe.nodes) | (n0 != fe.nodes))
    elements = np.unique(np.clip(np.concatenate([at - 1, at]), 0, len(fe.nodes) - 2))
    (k1, m1), (k0, m0) = (element_blocks(b, n, elements, theory=theory) for b, n in
                          ((b1, n1), (b0, n0)))
    dofs = 2 * elements[:, None] + np.arange(4)
    # the attachments whose place on the mesh moved (inside an element beside a moved node)
    moving = [i for i, (a1, a0) in enumerate(zip(b1.attachments, b0.attachments, strict=True))
              if a1 != a0 or _place(n1, a1.position) != _place(n0, a0.position)]
    parts = []
    if moving:
        for b, n, sign in ((b1, n1, 1.0), (b0, n0, -1.0)):
            parts.append(attachment_blocks(n, [b.attachments[i] for i in moving],
                                           [sign] * len(moving)))
    union = np.unique(np.concatenate([dofs.ravel(), *(d for d, _, _ in parts)]))
    dK, dM = np.zeros((union.size, union.size)), np.zeros((union.size, union.size))
    for i, k, m in zip(np.searchsorted(union, dofs[:, 0]), k1 - k0, m1 - m0, strict=True):
        dK[i:i + 4, i:i + 4] += k  # an element's four DOFs are consecutive
        dM[i:i + 4, i:i + 4] += m
    for d, k, m in parts:
        ix = np.ix_(np.searchsorted(union, d), np.searchsorted(union, d))
        dK[ix] += k
        dM[ix] += m
    dofs, dK, dM = _on_free(fe, union, dK / step, dM / step)
    dT = (interpolation_matrix(n1, fe.free, positions, cache)
          - interpolation_matrix(n0, fe.free, positions, cache)) / step
    return "matrices", dofs, dK, dM, dT


_BEAM_FIELDS = tuple(f.name for f in fields(Beam) if f.name != "attachments")
_FIELDS_BUT_PARTS = tuple(f for f in _BEAM_FIELDS if f != "segments")


def _only_attachments_differ(old, new):
    """Whether ``new`` is ``old`` but for the values or places of as many attachments."""
    return len(old.attachments) == len(new.attachments) and all(
        getattr(old, name) == getattr(new, name) for name in _BEAM_FIELDS)


def _attachment_delta(fe, beam):
    """``(dofs, dK, dM)``: ``beam``'s assembly on ``fe``'s nodes less ``fe``'s, on the free
    DOFs ``dofs`` where they differ, when the two differ only in attachments
    (:func:`_only_attachments_differ`): the changed ones' contributions alone, without the
    elements' (which would cancel in round-off)."""
    changed = [i for i, (a, b) in enumerate(zip(fe.beam.attachments, beam.attachments,
                                                strict=True)) if a != b]
    dofs, dK, dM = attachment_blocks(
        fe.nodes, [beam.attachments[i] for i in changed] + [fe.beam.attachments[i]
                                                            for i in changed],
        [1.0] * len(changed) + [-1.0] * len(changed))
    return _on_free(fe, dofs, dK, dM)


def _on_free(fe, dofs, dK, dM):
    """``(free dofs, dK, dM)``: matrices over the mesh's DOFs ``dofs`` (increasing) kept
    on those of them that are free in ``fe``, numbered among its free DOFs (a constrained
    DOF's entries act on nothing)."""
    at = np.minimum(np.searchsorted(fe.free, dofs), len(fe.free) - 1)
    free = fe.free[at] == dofs
    if free.all():  # the commonest case: away from a support
        return at, dK, dM
    return at[free], dK[np.ix_(free, free)], dM[np.ix_(free, free)]


def _ends(beam):
    return sorted({x for sg in beam.segments for x in (sg.start, sg.end)})


def _following(nodes, old, new):
    """``nodes`` (those of ``old``) with each node at a segment end of ``old`` moved to the
    end of ``new`` it became; ``nodes`` itself when no end moved, None when the nodes
    cannot follow (the ends differ in number, an end of the beam would move, or the nodes
    would no longer increase)."""
    a, b = _ends(old), _ends(new)
    if a == b:
        return nodes
    L = old.length
    tol = 1e-9 * L
    if len(a) != len(b):
        return None
    out = np.array(nodes, dtype=float)
    for x, y in zip(a, b, strict=True):
        if x == y:
            continue
        if min(x, y) <= tol or max(x, y) >= L - tol:
            return None
        i = int(np.argmin(abs(out - x)))
        if abs(out[i] - x) > tol:
            return None
        out[i] = y
    if np.any(np.diff(out) <= tol):
        return None
    out.flags.writeable = False
    return out
