"""Exact natural frequencies of stepped Euler-Bernoulli beams by transfer matrices.

An independent solver: no discretisation.  The state ``s = [w, theta, M, Q]`` (deflection,
rotation, bending moment ``EI w''``, generalised shear ``EI w''' - P w'``) is carried
exactly along each uniform segment by ``T = S(l) S(0)^-1`` (S: the four closed-form
solutions of ``EI w'''' - P w'' = m omega^2 w`` and their derivatives), and across each
point attachment (mass M, rotary inertia J, springs kt, kr) by the jumps that the energy
gives::

    M+ = M- + (kr - omega^2 J) theta,        Q+ = Q- - (kt - omega^2 M) w.

Each end condition leaves two unknowns at the left end and two conditions at the right;
the frequency equation is a 2 x 2 determinant.  Every root is bracketed by the
Wittrick-Williams count of the same beam's exact dynamic stiffness
(:mod:`models.dynstiff`), so no root is missed or invented; it is refined on this
determinant where the count confirms it, else (high modes, where the products of
``cosh`` terms drown the determinant's sign) on the dynamic stiffness.  Mode shapes come
from the dynamic stiffness's null vector and each member's exact solution.  Attachments
at the ends and interior ones are treated alike.  Used to make "measured" data from
physics independent of the finite elements that are identified.
"""

from __future__ import annotations

import math

import numpy as np

from .dynstiff import dsm_frequencies, dsm_mode_shape
from .modal import ModalData, normalize_shapes

__all__ = ["transfer_frequencies", "transfer_modal_data", "transfer_mode_shape"]


def _stations(beam):
    """Sorted breakpoints: segment boundaries, attachments and the ends."""
    xs = {0.0, beam.length}
    xs.update(a.position for a in beam.attachments)
    for s in beam.segments:
        xs.update((s.start, s.end))
    return sorted(xs)


def _section(beam, x0, x1):
    xm = 0.5 * (x0 + x1)
    sf = mf = 1.0
    for s in beam.segments:
        if s.start <= xm <= s.end:
            sf *= s.stiffness_factor
            mf *= s.mass_factor
    return beam.EI * sf, beam.mass_per_length * mf


def _S(EI, P, l1, l2, x):
    ch, sh, c, s = math.cosh(l1 * x), math.sinh(l1 * x), math.cos(l2 * x), math.sin(l2 * x)
    w = [ch, sh, c, s]
    w1 = [l1 * sh, l1 * ch, -l2 * s, l2 * c]
    w2 = [l1**2 * ch, l1**2 * sh, -(l2**2) * c, -(l2**2) * s]
    w3 = [l1**3 * sh, l1**3 * ch, l2**3 * s, -(l2**3) * c]
    return np.array([w, w1, [EI * v for v in w2],
                     [EI * a - P * b for a, b in zip(w3, w1, strict=True)]])


def _field(EI, m, P, omega, length):
    a = P / (2 * EI)
    root = math.sqrt(a * a + m * omega * omega / EI)
    l1, l2 = math.sqrt(root + a), math.sqrt(root - a)
    return _S(EI, P, l1, l2, length) @ np.linalg.inv(_S(EI, P, l1, l2, 0.0))


def _point(beam, x, omega):
    at = [a for a in beam.attachments if a.position == x]
    kt = sum(a.translational for a in at) - omega**2 * sum(a.mass for a in at)
    kr = sum(a.rotational for a in at) - omega**2 * sum(a.rotary_inertia for a in at)
    P = np.eye(4)
    P[2, 1] = kr
    P[3, 0] = -kt
    return P


# which state components are free (unknown) at the left end, and which must vanish at the
# right end, per end condition (state order w, theta, M, Q)
_FREE_AT_LEFT = {"clamped": (2, 3), "pinned": (1, 3), "sliding": (0, 2), "free": (0, 1)}
_ZERO_AT_RIGHT = {"clamped": (0, 1), "pinned": (0, 2), "sliding": (1, 3), "free": (2, 3)}


def _end_matrix(beam, omega):
    """The 2 x 2 block of the whole beam's transfer matrix that the end conditions keep."""
    xs = _stations(beam)
    T = _point(beam, xs[0], omega)
    for x0, x1 in zip(xs, xs[1:], strict=False):
        EI, m = _section(beam, x0, x1)
        T = _point(beam, x1, omega) @ _field(EI, m, beam.axial_load, omega, x1 - x0) @ T
    return T[np.ix_(_ZERO_AT_RIGHT[beam.right], _FREE_AT_LEFT[beam.left])]


def _det(beam, omega):
    D = _end_matrix(beam, omega)
    scale = max(np.abs(D).max(), 1e-300)
    return float(np.linalg.det(D / scale))


def transfer_frequencies(beam, n_modes=5):
    """The lowest ``n_modes`` elastic natural frequencies (Hz) of ``beam``, exactly.

    >>> from models.beam import Beam
    >>> b = Beam(1.0, 0.02, 0.005, 70e9, 2700)  # a cantilever: bL = 1.8751, 4.6941
    >>> f = transfer_frequencies(b, 2)
    >>> round(float(f[1] / f[0]), 4)  # (4.69409 / 1.87510)^2
    6.2669
    """
    omega = dsm_frequencies(beam, n_modes, det=lambda w: _det(beam, w))
    return omega / (2 * math.pi)


def transfer_mode_shape(beam, frequency_hz, x):
    """Deflection at ``x`` (m) of the mode at ``frequency_hz``, largest magnitude 1."""
    return dsm_mode_shape(beam, 2 * math.pi * frequency_hz, x)


def transfer_modal_data(beam, n_modes, positions, *, source="transfer matrices"):
    """ModalData of the exact solution at sensor ``positions``."""
    f = transfer_frequencies(beam, n_modes)
    shapes = np.column_stack([transfer_mode_shape(beam, fi, positions) for fi in f])
    return ModalData(f, normalize_shapes(shapes), positions, source=source)
