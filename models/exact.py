"""Closed-form (transcendental) solutions of uniform Euler-Bernoulli beams.

The deflection of a uniform beam under axial load P (tension positive) in free vibration
at omega is ``W(x) = A cosh(l1 x) + B sinh(l1 x) + C cos(l2 x) + D sin(l2 x)`` with

    l1^2, l2^2 = sqrt((P / 2EI)^2 + m omega^2 / EI) +- P / 2EI.

Each end gives two conditions (the natural boundary conditions of the energy, with a
translational spring kt, a rotational spring kr, a point mass M and a rotary inertia J at
the end; an infinite spring is a fixed DOF).  At the right end (outward normal +x):

    EI W'' + (kr - omega^2 J) W' = 0,        -(EI W''' - P W') + (kt - omega^2 M) W = 0,

and with the signs of the EI terms reversed at the left end.  The frequency equation is
det(4 x 4) = 0; every root is bracketed by the Wittrick-Williams count (an exact
dynamic-stiffness model, :mod:`models.dynstiff`) and refined with Brent's method.
The named classical equations (``cos bL cosh bL = -1`` for the cantilever, ...) are given
too, and checked against this determinant and the published roots in the tests.

Glossary: beta = (m omega^2 / EI)^(1/4), 1/m; bL = beta L (dimensionless).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from .dynstiff import dsm_frequencies
from .modal import ModalData, normalize_shapes

__all__ = [
    "CLASSICAL",
    "END_STIFFNESS",
    "axially_loaded_pinned_frequencies",
    "classical_roots",
    "exact_modal_data",
    "frequencies",
    "has_closed_form",
    "mode_shape",
    "timoshenko_pinned_frequencies",
    "tip_mass_equation",
]

INF = math.inf
END_STIFFNESS = {"clamped": (INF, INF), "pinned": (INF, 0.0), "sliding": (0.0, INF),
                 "free": (0.0, 0.0)}

# the classical frequency equations in bL for end pairs (either order), each divided by
# cosh bL (and tan forms multiplied by cos bL) so they stay finite and pole-free:
# 1 + cos cosh = 0, 1 - cos cosh = 0, sin = 0, tan = tanh, tan = -tanh, cos = 0
CLASSICAL = {
    frozenset(["clamped", "free"]): lambda x: math.cos(x) + 1 / math.cosh(x),
    frozenset(["clamped"]): lambda x: math.cos(x) - 1 / math.cosh(x),
    frozenset(["free"]): lambda x: math.cos(x) - 1 / math.cosh(x),
    frozenset(["pinned"]): math.sin,
    frozenset(["clamped", "pinned"]): lambda x: math.sin(x) - math.cos(x) * math.tanh(x),
    frozenset(["free", "pinned"]): lambda x: math.sin(x) - math.cos(x) * math.tanh(x),
    frozenset(["clamped", "sliding"]): lambda x: math.sin(x) + math.cos(x) * math.tanh(x),
    frozenset(["free", "sliding"]): lambda x: math.sin(x) + math.cos(x) * math.tanh(x),
    frozenset(["sliding", "pinned"]): math.cos,
    frozenset(["sliding"]): math.sin,
}


def has_closed_form(beam):
    """Uniform beam, attachments only at the ends: the determinant applies."""
    return beam.is_uniform


def _end(beam, side):
    kt, kr = END_STIFFNESS[getattr(beam, side)]
    skt, skr, mass, inertia = beam.end_attachment(side)
    return kt + skt, kr + skr, mass, inertia


def _wavenumbers(beam, omega, xp=math):
    EI, P, m = beam.EI, beam.axial_load, beam.mass_per_length
    a = P / (2 * EI)
    root = xp.sqrt(a * a + m * omega * omega / EI)
    return xp.sqrt(root + a), xp.sqrt(root - a)


def _basis(l1, l2, x, L, xp=math):
    """Rows W, W', W'', W''' at x of e^(-l1 x), e^(-l1 (L - x)), cos l2 x, sin l2 x.

    The decaying exponentials, one from each end, keep every entry of order one at any
    frequency; cosh and sinh grow like e^(l1 L) and drowned the sign of the determinant
    from about the 12th mode on (false roots)."""
    e1, e2 = xp.exp(-l1 * x), xp.exp(-l1 * (L - x))
    c, s = xp.cos(l2 * x), xp.sin(l2 * x)
    return np.array([
        [e1, e2, c, s],
        [-l1 * e1, l1 * e2, -l2 * s, l2 * c],
        [l1**2 * e1, l1**2 * e2, -(l2**2) * c, -(l2**2) * s],
        [-(l1**3) * e1, l1**3 * e2, l2**3 * s, -(l2**3) * c],
    ])


def _matrix(beam, omega, xp=math):
    """The frequency-equation matrix at ``omega``: 4 x 4 for a number (``xp=math``, fast
    for Brent's method), or a stack (n, 4, 4) for an array of omegas with ``xp=numpy``;
    the same arithmetic either way."""
    l1, l2 = _wavenumbers(beam, omega, xp)
    EI, P, L = beam.EI, beam.axial_load, beam.length
    rows = []
    for side, x, sign in (("left", 0.0, -1.0), ("right", L, 1.0)):
        kt, kr, mass, inertia = _end(beam, side)
        B = _basis(l1, l2, x, L, xp)
        scale = l1  # rows in comparable units: divide by powers of l1
        if math.isinf(kr):
            rows.append(B[1] / scale)
        else:
            rows.append((sign * EI * B[2] + (kr - omega**2 * inertia) * B[1]) / (EI * scale**2))
        if math.isinf(kt):
            rows.append(B[0])
        else:
            rows.append((-sign * (EI * B[3] - P * B[1]) + (kt - omega**2 * mass) * B[0])
                        / (EI * scale**3))
    rows = np.array(rows)
    return rows if rows.ndim == 2 else np.moveaxis(rows, -1, 0)


def _det(beam, omega):
    return float(np.linalg.det(_matrix(beam, omega)))


def frequencies(beam, n_modes=5):
    """The lowest ``n_modes`` elastic natural frequencies (Hz) from the frequency equation.

    Every root is bracketed by the Wittrick-Williams count of :mod:`models.dynstiff`, so
    none is missed or invented, and refined on the closed-form determinant.  Rigid-body
    modes (0 Hz) are not returned.  Raises ``ValueError`` for a beam with interior
    attachments or segments (use :mod:`models.transfer` or the finite-element model).

    >>> from models.beam import Beam
    >>> b = Beam(1.0, 0.02, 0.005, 70e9, 2700, left="pinned", right="pinned")
    >>> f = frequencies(b, 2)
    >>> [round(float(x / f[0]), 4) for x in f]  # pinned-pinned: n^2
    [1.0, 4.0]
    """
    if not has_closed_form(beam):
        raise ValueError("no closed form: the beam has interior attachments or segments")
    omega = dsm_frequencies(beam, n_modes, det=lambda w: _det(beam, w))
    return omega / (2 * math.pi)


def mode_shape(beam, frequency_hz, x):
    """Deflection of the mode at ``frequency_hz`` at positions ``x`` (m), largest
    magnitude 1 and positive, from the null vector of the frequency-equation matrix."""
    omega = 2 * math.pi * frequency_hz
    _, _, vt = np.linalg.svd(_matrix(beam, omega))
    coef = vt[-1]
    l1, l2 = _wavenumbers(beam, omega)
    L = beam.length
    x = np.asarray(x, dtype=float)
    fine = np.linspace(0, L, 401)

    def w(xs):  # the deflection row of _basis, vectorised over positions
        xs = np.asarray(xs, dtype=float)
        return np.column_stack([np.exp(-l1 * xs), np.exp(-l1 * (L - xs)), np.cos(l2 * xs),
                                np.sin(l2 * xs)]) @ coef

    peak = w(fine)
    ref = peak[np.argmax(abs(peak))]
    return w(x) / ref


def exact_modal_data(beam, n_modes, positions, *, source="closed form"):
    """ModalData of the closed-form solution at sensor ``positions``."""
    f = frequencies(beam, n_modes)
    shapes = np.column_stack([mode_shape(beam, fi, positions) for fi in f])
    return ModalData(f, normalize_shapes(shapes), positions, source=source)


def classical_roots(left, right, n_modes=5):
    """Roots bL of the classical frequency equation of an end pair (elastic modes only)."""
    eq = CLASSICAL[frozenset([left, right])]
    roots, x, step = [], 0.3, 0.01
    prev = eq(x)
    while len(roots) < n_modes:
        y = eq(x + step)
        if np.sign(y) != np.sign(prev):
            roots.append(brentq(eq, x, x + step, xtol=1e-14))
        x, prev = x + step, y
    return np.array(roots)


def tip_mass_equation(bl, mass_ratio):
    """Cantilever with a tip mass M, ``mass_ratio`` a = M / (m L):
    ``1 + cos bL cosh bL + a bL (cos bL sinh bL - sin bL cosh bL) = 0``."""
    c, s, ch, sh = math.cos(bl), math.sin(bl), math.cosh(bl), math.sinh(bl)
    return 1 + c * ch + mass_ratio * bl * (c * sh - s * ch)


def axially_loaded_pinned_frequencies(beam, n_modes=5):
    """Pinned-pinned beam under axial load P (tension positive), exactly:
    ``omega_n = (n pi / L)^2 sqrt(EI / m) sqrt(1 + P L^2 / (n^2 pi^2 EI))``, Hz."""
    n = np.arange(1, n_modes + 1)
    EI, m, L, P = beam.EI, beam.mass_per_length, beam.length, beam.axial_load
    w = (n * np.pi / L) ** 2 * np.sqrt(EI / m) * np.sqrt(1 + P * L**2 / (n**2 * np.pi**2 * EI))
    return w / (2 * np.pi)


def timoshenko_pinned_frequencies(beam, n_modes=5):
    """Pinned-pinned Timoshenko beam (shear deformation and rotary inertia), exactly.

    With ``w = W sin(kx)``, ``psi = Psi cos(kx)``, ``k = n pi / L``, the equations
    ``kGA (w'' - psi') + rho A omega^2 w = 0`` and
    ``EI psi'' + kGA (w' - psi) + rho I omega^2 psi = 0`` give for each n the quadratic
    ``(rho A w2 - kGA k^2)(rho I w2 - EI k^2 - kGA) - (kGA k)^2 = 0`` in w2 = omega^2;
    the lower root is the flexural mode.  Hz.
    """
    rho_a = beam.mass_per_length
    rho_i = beam.density * beam.second_moment
    kga = beam.kappa * beam.shear_modulus * beam.area
    EI = beam.EI
    out = []
    for n in range(1, n_modes + 1):
        k = n * math.pi / beam.length
        a = rho_a * rho_i
        b = -(rho_a * (EI * k * k + kga) + rho_i * kga * k * k)
        c = kga * k * k * (EI * k * k + kga) - (kga * k) ** 2
        w2 = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
        out.append(math.sqrt(w2) / (2 * math.pi))
    return np.array(out)
