"""Where a nominal model misses the measurement: per mode, and along the structure.

Glossary: chi_i, the gap of mode i in units of the stated noise,
``chi_i^2 = (e_i / s_f)^2 + ((1 - MAC_i) / s_m)^2`` with e_i the relative frequency error,
s_f the frequency noise and ``s_m = 2 s_shape^2`` (1 - MAC of shapes with relative
noise s_shape on every sensor is of order s_shape^2).  A gap is ``sqrt(mean chi_i^2)``:
near 1 when the model is right and only noise remains.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from models.beam import assemble
from models.modal import pair_modes

__all__ = ["gap_terms", "mode_pairs", "pure_shape_error", "residual_forces",
           "strain_energy_change"]


def mode_pairs(measured, model, modes):
    """(measured index, model index, MAC or None) for the measured ``modes``."""
    modes = list(modes)
    if measured.shapes is not None and model.shapes is not None:
        pairs = pair_modes(measured.shapes[:, modes], model.shapes,
                           measured_hz=measured.frequencies_hz[modes],
                           model_hz=model.frequencies_hz)
        return [(modes[i], j, m) for i, j, m in pairs]
    return [(i, i, None) for i in modes if i < model.n_modes]


def gap_terms(measured, model, modes, noise_freq, noise_shape):
    """Per measured mode: (mode, relative frequency error, MAC, chi^2)."""
    s_m = max(2 * noise_shape**2, 1e-8)
    out = []
    for i, j, m in mode_pairs(measured, model, modes):
        e = (model.frequencies_hz[j] - measured.frequencies_hz[i]) / measured.frequencies_hz[i]
        chi2 = (e / noise_freq) ** 2 + (0.0 if m is None else ((1 - m) / s_m) ** 2)
        out.append((i, float(e), None if m is None else float(m), float(chi2)))
    return out


def residual_forces(nominal, measured, *, n_elements=40):
    """Residual force profile along the beam and a position estimate.

    Measured shapes are expanded through the nominal FE model (SEREP on the
    interpolation of its DOFs to the sensors); the residual forces
    ``R_j = (K - omega_j^2 M) phi_j`` are large where the model's stiffness or mass is
    wrong.  Each mode's translational residuals are scaled to a largest magnitude of 1
    and summed.  Returns ``(x nodes, profile, position, uncertainty)``; the uncertainty
    is half the width of the profile above half its peak.
    """
    if measured.shapes is None:
        return None
    fe = assemble(nominal, n_elements)
    T = fe.interpolation(measured.positions)
    k = min(measured.n_modes, T.shape[0])
    _, phi_a = scipy.linalg.eigh(fe.K, fe.M, subset_by_index=[0, min(k + 1, fe.n_dof) - 1])
    coef = np.linalg.pinv(T @ phi_a) @ measured.shapes[:, :k]
    phi = phi_a @ coef
    full = np.zeros((2 * len(fe.nodes), k))
    R = fe.K @ phi - fe.M @ phi * (measured.omega[:k] ** 2)[None, :]
    full[fe.free] = R
    w = np.abs(full[0::2])  # translational residuals at the nodes
    w = w / np.maximum(w.max(axis=0, keepdims=True), 1e-300)
    profile = w.sum(axis=1) / k
    x = fe.nodes
    i = int(np.argmax(profile))
    above = np.flatnonzero(profile >= 0.5 * profile[i])
    width = (x[above].max() - x[above].min()) / 2 if above.size else 0.0
    # the weighted centre of the peak region around the maximum
    lo, hi = i, i
    while lo > 0 and profile[lo - 1] >= 0.5 * profile[i]:
        lo -= 1
    while hi < len(x) - 1 and profile[hi + 1] >= 0.5 * profile[i]:
        hi += 1
    sel = slice(lo, hi + 1)
    position = float(np.sum(x[sel] * profile[sel]) / np.sum(profile[sel]))
    return x, profile, position, float(max(width, (x[1] - x[0]) / 2))


def strain_energy_change(nominal, measured, *, n_elements=40):
    """Modal strain energy change per element: for each mode, the fraction of strain
    energy in element e of the measured shape (expanded through the nominal FE model as
    in :func:`residual_forces`) minus that of the nominal mode, summed over modes.

    Returns ``(element mid-points, change)``; a loss of stiffness in an element shows as
    a positive change there (the measured shape bends more where the beam is weaker).
    """
    if measured.shapes is None:
        return None
    fe = assemble(nominal, n_elements)
    T = fe.interpolation(measured.positions)
    k = min(measured.n_modes, T.shape[0])
    _, phi_a = scipy.linalg.eigh(fe.K, fe.M, subset_by_index=[0, k - 1])
    phi = phi_a @ (np.linalg.pinv(T @ phi_a) @ measured.shapes[:, :k])
    Ke = [fe.element_matrix(e) for e in range(len(fe.nodes) - 1)]

    def fractions(v):
        total = v @ fe.K @ v
        return np.array([v @ K @ v for K in Ke]) / total

    change = sum(fractions(phi[:, j]) - fractions(phi_a[:, j]) for j in range(k))
    return 0.5 * (fe.nodes[:-1] + fe.nodes[1:]), change


def pure_shape_error(nominal, measured, *, spare=2, n_elements=40):
    """The shapes' noise without a candidate: ``(variance, dof)`` of the measured shapes'
    residuals from their least-squares fit by the nominal model's lowest ``m - spare``
    modes at the ``m`` sensors (its rigid-body modes included), or None when that leaves
    no basis for every measured mode.  An effect bends a mode into a mixture of the
    nominal modes, so the fit keeps the signal and the residuals are the noise; where a
    shape lies outside their span (a support's kind changed) the estimate is too large,
    never too small -- the "pure error" of a lack-of-fit test
    (:func:`search.stats.lack_of_fit`): a taper's shapes, misfitted by every candidate at
    7.4% against a measured 3.9%, gave 3.7% here."""
    if measured.shapes is None or measured.positions is None:
        return None
    m, n = measured.shapes.shape
    b = m - spare
    if b < n + 1:
        return None
    fe = assemble(nominal, n_elements)
    _, phi = fe.modes(b, skip_rigid=False)
    q, _ = np.linalg.qr(fe.interpolation(measured.positions) @ phi)
    r = measured.shapes - q @ (q.T @ measured.shapes)
    dof = n * (m - q.shape[1])
    return float(np.sum(r * r)) / dof, dof
