"""Eigen-sensitivities: a beam's FE modal data and its derivatives in the parameters that
make the beam (an added mass, its position, a spring, a stiffness factor, a load).

For mass-normalised modes of ``K phi = lambda M phi`` (Fox & Kapoor 1968, AIAA J. 6(12);
Nelson 1976 for the mode's own component):

    d lambda_i = phi_i^T (dK - lambda_i dM) phi_i
    d phi_i    = sum_{j != i} phi_j phi_j^T (dK - lambda_i dM) phi_i / (lambda_i - lambda_j)
                 - 1/2 (phi_i^T dM phi_i) phi_i

with the sum over every mode of the model (the full decomposition: the expansion is then
exact).  ``dK`` and ``dM`` are differences of the assembled matrices on the same nodes,
which costs an assembly per parameter and no eigen-solve; a parameter that moves the mesh
itself (a segment's end, which must sit on a node) falls back to a difference of the modal
data.  One call gives the frequencies, the shapes at the sensors and their Jacobian for
about the cost of one response: a least-squares fit with ``k`` parameters saves ``k``
solves per iteration.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import scipy.linalg

from .beam import Beam, assemble, attachment_blocks, fe_modal_data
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
    lam, phi = scipy.linalg.eigh(fe.K, fe.M, driver="gvd")
    if lam[0] < -1e-8 * max(abs(lam[-1]), 1.0):
        raise ValueError(f"K is not positive semi-definite (eigenvalue {lam[0]:.4g}): an axial "
                         f"compression beyond the buckling load, or a negative stiffness")
    r = fe.beam.rigid_modes  # counted from the supports, as FEModel.modes
    sel = np.arange(r, min(r + n_modes, lam.size))
    lam = lam.copy()
    lam[sel] = rayleigh_quotients(fe.K, fe.M, phi[:, sel])  # as modal_analysis's
    f_all = np.sqrt(np.clip(lam, 0.0, None)) / (2 * math.pi)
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
        back, near = None, phi
        if column[0] == "delta":  # the matrices' difference itself, on the DOFs it touches
            dofs, dK, dM = column[1], column[2] / h, column[3] / h
            near = phi[dofs]
        elif len(column) == 2:
            fe2 = column[1]
            dK, dM = (fe2.K - fe.K) / h, (fe2.M - fe.M) / h
        else:  # nodes moved: K goes as a length^-3, central differences (h^2 error)
            fe2, back = column[1], column[2]
            dK, dM = (fe2.K - back.K) / (2 * h), (fe2.M - back.M) / (2 * h)
        A, B = near.T @ dK @ near[:, sel], near.T @ dM @ near[:, sel]
        G = A - B * lam_s[None, :]
        dlam = G[sel, cols]
        C = G / denom
        C[sel, cols] = -0.5 * B[sel, cols]
        dU = T @ (phi @ C)
        if back is not None:  # nodes that follow a segment's end: T moves too
            dT = (fe2.interpolation(positions) - back.interpolation(positions)) / (2 * h)
            dU = dU + dT @ phi[:, sel]
        dF[:, p] = dlam / (8 * math.pi**2 * np.maximum(md.frequencies_hz, 1e-300))
        dc = dU[peak_at, cols]
        dS[:, :, p] = dU / c - U * (dc / c**2)
    return dF, dS


def _column(make_beam, values, p, h, theory, n_elements, positions, fe, sel, md, cache):
    """Parameter ``p`` moved by ``h``: ("delta", DOFs, dK h, dM h) where only attachments change
    (:func:`_attachment_delta`), ("matrices", the model on the same nodes), or -- a
    segment's end moving -- ("matrices", the models at +h and -h on these nodes with the
    nodes at its ends moved with them: the same DOFs), or -- when no node can follow (a
    segment end appears, or leaves an end of the beam) -- ("modal", dF, dS) from the modal
    data's difference."""
    moved = values.copy()
    moved[p] += h
    beam = make_beam(list(moved))
    nodes = _following(fe.nodes, fe.beam, beam)
    if nodes is fe.nodes and _only_attachments_differ(fe.beam, beam):
        return "delta", *_attachment_delta(fe, beam)
    if nodes is fe.nodes:
        return "matrices", assemble(beam, theory=theory, nodes=nodes, cache=cache)
    if nodes is not None:
        moved[p] -= 2 * h
        before = make_beam(list(moved))
        nodes_before = _following(fe.nodes, fe.beam, before)
        if nodes_before is not None and nodes_before is not fe.nodes:
            return ("matrices", assemble(beam, theory=theory, nodes=nodes, cache=cache),
                    assemble(before, theory=theory, nodes=nodes_before, cache=cache))
    md2 = fe_modal_data(assemble(beam, n_elements, theory=theory, cache=cache), sel.size,
                        positions)
    s2 = md2.shapes * np.sign(np.sum(md2.shapes * md.shapes, axis=0))
    return "modal", (md2.frequencies_hz - md.frequencies_hz) / h, (s2 - md.shapes) / h


_BEAM_FIELDS = tuple(f.name for f in fields(Beam) if f.name != "attachments")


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
    at = np.minimum(np.searchsorted(fe.free, dofs), len(fe.free) - 1)
    free = fe.free[at] == dofs  # a constrained DOF's entries act on nothing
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
