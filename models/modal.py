"""Modal data and modal analysis: eigensolutions, mode shapes at sensors, MAC, COMAC, noise.

Glossary: f in Hz, omega in rad/s; ``shapes`` is (n_sensors, n_modes); ``positions`` are
sensor positions in m from the left end; MAC in [0, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

__all__ = [
    "ModalData",
    "aliased_modes",
    "ModalDataError",
    "comac",
    "corrupt",
    "mac",
    "modal_analysis",
    "normalize_shapes",
    "POSITION_TOLERANCE",
    "pair_modes",
    "mismatch_message",
    "rayleigh_quotients",
    "scale_mismatch",
    "rigid_count",
]


# two sensors closer than this fraction of the beam measure one deflection (a shape's
# relative change between them is below 1e-4 of its peak, under any noise an instrument
# gives); two frequencies closer than this relative spacing are one mode given twice (a
# UFF header keeps 6 significant digits; no frequency estimate resolves 1e-6)
SENSOR_RESOLUTION = 1e-4
FREQUENCY_RESOLUTION = 1e-6
# a sensor this fraction of the length past an end is at the end: UFF dataset 15 writes a
# coordinate to 6 significant digits (E13.5), so a sensor at the tip of a 0.9455145 m beam
# comes back at 0.945515 m
POSITION_TOLERANCE = 1e-5
# a mode shape's largest magnitude (its scale is free): within this range its squares and
# their sums stay normal floats (1e200 overflowed to inf, 1e-300 underflowed to 0)
SHAPE_RANGE = (1e-100, 1e100)


class ModalDataError(ValueError):
    """Modal data that cannot be used; the message names the source and the problem."""


def _frozen(a):
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def normalize_shapes(shapes):
    """Scale each column to a largest magnitude of 1, that entry positive."""
    shapes = np.asarray(shapes, dtype=float)
    if shapes.size == 0:
        return shapes.copy()
    idx = np.argmax(abs(shapes), axis=0)
    peak = shapes[idx, np.arange(shapes.shape[1])]
    peak = np.where(peak == 0, 1.0, peak)
    return shapes / peak


@dataclass(frozen=True, repr=False, eq=False)
class ModalData:
    """Natural frequencies (Hz), optional mode shapes at sensor positions, optional damping.

    Immutable: arrays are read-only copies; operations return new objects.

    >>> md = ModalData([2.7, 16.9], shapes=[[0.0, 0.0], [0.5, -0.8], [1.0, 1.0]],
    ...                positions=[0.0, 0.6, 1.2])
    >>> md
    ModalData(2 modes 2.7-16.9 Hz, 3 sensors at 0-1.2 m)
    """

    frequencies_hz: np.ndarray
    shapes: np.ndarray | None = None
    positions: np.ndarray | None = None
    damping_ratios: np.ndarray | None = None
    source: str = "<data>"
    # the measurement's noise when it is known (DESIGN.md's JSON keys): per mode, the
    # frequency's standard deviation in Hz and the shape's relative to its largest entry
    frequency_std: np.ndarray | None = None
    shape_std: np.ndarray | None = None
    # each sensor's y across the width (m) from the centreline, when known (UFF dataset
    # 15, or the JSON's "offsets"): what tells a twisting (torsional) mode from bending
    offsets: np.ndarray | None = None

    def __post_init__(self):
        # each check runs fast on the values a model computes (one pass each) and, where
        # it fails, in detail to say what is wrong
        src = self.source
        f = np.asarray(self.frequencies_hz, dtype=float).ravel()
        if not (f.size and np.isfinite(f).all() and f[0] > 0
                and (f[1:] - f[:-1] > FREQUENCY_RESOLUTION * f[1:]).all()):
            self._bad_frequencies(f)
        object.__setattr__(self, "frequencies_hz", _frozen(f))
        if self.positions is not None:
            x = np.asarray(self.positions, dtype=float).ravel()
            ordered = np.isfinite(x).all() and (x[1:] > x[:-1]).all()
            if not ordered:
                self._bad_positions(x)
            object.__setattr__(self, "positions", _frozen(x))
        if self.shapes is not None:
            s = np.asarray(self.shapes, dtype=float)
            if s.ndim != 2 or s.shape[1] != f.size:
                raise ModalDataError(f"{self.source}: shapes must be (sensors, {f.size} "
                                     f"modes), got shape {s.shape}")
            peak = np.max(abs(s), axis=0) if s.size else np.zeros(f.size)  # NaN: a NaN held
            if not ((peak >= SHAPE_RANGE[0]) & (peak <= SHAPE_RANGE[1])).all():
                self._bad_shapes(s)
            if self.positions is not None and self.positions.size != s.shape[0]:
                raise ModalDataError(f"{self.source}: {s.shape[0]} shape rows but "
                                     f"{self.positions.size} positions")
            object.__setattr__(self, "shapes", _frozen(s))
        if self.damping_ratios is not None:
            z = np.asarray(self.damping_ratios, dtype=float).ravel()
            if z.size != f.size or not np.all(np.isfinite(z)) or np.any(z < 0):
                raise ModalDataError(f"{src}: damping ratios must be {f.size} finite values "
                                     f">= 0, got {z.tolist()}")
            object.__setattr__(self, "damping_ratios", _frozen(z))
        if self.offsets is not None:
            y = np.asarray(self.offsets, dtype=float).ravel()
            if self.positions is None or y.size != self.positions.size or not np.all(
                    np.isfinite(y)):
                raise ModalDataError(f"{src}: offsets must be one finite y (m) per sensor "
                                     f"position, got {y.tolist()}")
            object.__setattr__(self, "offsets", _frozen(y))
        if self.positions is not None and not ordered:
            # sensors in any order (a roving test's files): sorted, with their shape rows
            order = np.argsort(self.positions, kind="stable")
            object.__setattr__(self, "positions", _frozen(self.positions[order]))
            if self.shapes is not None:
                object.__setattr__(self, "shapes", _frozen(self.shapes[order]))
            if self.offsets is not None:
                object.__setattr__(self, "offsets", _frozen(self.offsets[order]))
        for name in ("frequency_std", "shape_std"):
            v = getattr(self, name)
            if v is None:
                continue
            v = np.asarray(v, dtype=float).ravel()
            if v.size != f.size or not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise ModalDataError(f"{src}: {name} must be {f.size} finite values > 0 (one "
                                     f"per mode), got {v.tolist()}")
            object.__setattr__(self, name, _frozen(v))

    def _bad_frequencies(self, f):
        src = self.source
        if f.size == 0:
            raise ModalDataError(f"{src}: no modes (no frequencies)")
        if not np.all(np.isfinite(f)):
            raise ModalDataError(f"{src}: frequencies must be finite, got {f.tolist()}")
        if np.any(f <= 0):
            raise ModalDataError(f"{src}: frequencies must be positive (Hz), got {f.tolist()}")
        if np.any(np.diff(f) < 0):
            raise ModalDataError(f"{src}: frequencies must be sorted ascending, got {f.tolist()}")
        i = int(np.flatnonzero(np.diff(f) <= FREQUENCY_RESOLUTION * f[1:])[0])
        same = ("have the same frequency" if f[i] == f[i + 1] else
                f"lie {f[i + 1] - f[i]:.3g} Hz apart, within {FREQUENCY_RESOLUTION:g} of "
                f"each other (one mode given twice?), at")
        raise ModalDataError(f"{src}: modes {i + 1} and {i + 2} {same} {f[i]:.6g} Hz; a "
                             f"beam's modes have distinct frequencies")

    def _bad_positions(self, x):
        """Refuses non-finite or repeated positions; positions in any order pass (they
        are sorted below)."""
        if not np.all(np.isfinite(x)):
            raise ModalDataError(f"{self.source}: sensor positions must be finite")
        values, counts = np.unique(x, return_counts=True)
        if np.any(counts > 1):
            raise ModalDataError(f"{self.source}: sensor position {values[counts > 1][0]:.6g} "
                                 f"m is given {counts.max()} times; each sensor needs its own")

    def _bad_shapes(self, s):
        src = self.source
        if not np.all(np.isfinite(s)):
            raise ModalDataError(f"{src}: mode shapes hold NaN or infinite values")
        zero = np.flatnonzero(~np.any(s != 0, axis=0))
        if zero.size:
            raise ModalDataError(f"{src}: the shape of mode {zero[0] + 1} is zero at every "
                                 f"sensor")
        peak = np.max(abs(s), axis=0)
        j = int(np.flatnonzero((peak < SHAPE_RANGE[0]) | (peak > SHAPE_RANGE[1]))[0])
        raise ModalDataError(f"{src}: the shape of mode {j + 1} peaks at {peak[j]:.3g}, "
                             f"outside {SHAPE_RANGE[0]:g}..{SHAPE_RANGE[1]:g}; a shape's "
                             f"scale is free, so give it near 1 (its squares "
                             f"overflow or underflow in the fits)")

    @property
    def n_modes(self):
        return self.frequencies_hz.size

    @property
    def omega(self):
        """Circular frequencies, rad/s."""
        return 2 * np.pi * self.frequencies_hz

    def __repr__(self):
        f = self.frequencies_hz
        text = f"ModalData({f.size} mode{'s' * (f.size > 1)} {f[0]:.4g}"
        text += f"-{f[-1]:.4g} Hz" if f.size > 1 else " Hz"
        if self.shapes is not None:
            text += f", {self.shapes.shape[0]} sensors"
            if self.positions is not None:
                text += f" at {self.positions.min():.4g}-{self.positions.max():.4g} m"
        else:
            text += ", frequencies only"
        if self.damping_ratios is not None:
            text += ", damped"
        return text + ")"

    def __eq__(self, other):
        if not isinstance(other, ModalData):
            return NotImplemented
        def same(a, b):
            return (a is None and b is None) or (
                a is not None and b is not None and a.shape == b.shape and np.array_equal(a, b))
        return all(same(getattr(self, f.name), getattr(other, f.name))
                   for f in fields(self) if f.name != "source")  # every array

    def check_layout(self, length):
        """The sensors can carry these shapes on a beam of ``length`` (m): on the beam, at
        least two where shapes are given, and no two closer than ``SENSOR_RESOLUTION``
        of it (there they measure one deflection twice); else a ModalDataError."""
        x = self.positions
        if x is None:
            return
        if x.min() < -POSITION_TOLERANCE * length or x.max() > length * (
                1 + POSITION_TOLERANCE):
            raise ModalDataError(f"{self.source}: sensor positions {x.min():.6g}..{x.max():.6g}"
                                 f" m lie outside the beam [0, {length:.6g}] m")
        if self.shapes is None:
            return
        if x.size < 2:
            raise ModalDataError(f"{self.source}: shapes at one sensor carry no shape (each "
                                 f"mode's is a sign); give shapes at two sensors or more, or "
                                 f"leave 'shapes' out for frequencies alone")
        gap = float(np.min(np.diff(x)))
        if gap < SENSOR_RESOLUTION * length:
            i = int(np.argmin(np.diff(x)))
            raise ModalDataError(f"{self.source}: sensors at {x[i]:.6g} and {x[i + 1]:.6g} m "
                                 f"are {gap:.3g} m apart, closer than {SENSOR_RESOLUTION:g} of "
                                 f"the beam: one deflection measured twice, not a shape")

    def unresolvable_warning(self):
        """A sentence when the shapes cannot tell every mode apart (more modes than
        sensors: the shapes span at most as many independent vectors as there are
        sensors, so MAC pairing is ambiguous), else None."""
        if self.shapes is not None and self.n_modes > self.shapes.shape[0]:
            return (f"{self.source}: {self.n_modes} modes but {self.shapes.shape[0]} sensors; "
                    f"shapes of more modes than sensors cannot all be told apart by MAC, "
                    f"so the pairing of modes leans on the frequencies")
        return None

    def normalized(self):
        """Shapes scaled to a largest magnitude of 1 (that entry positive)."""
        if self.shapes is None:
            return self
        return self._with(shapes=normalize_shapes(self.shapes))

    def first(self, n):
        """The lowest ``n`` modes."""
        if not 1 <= n <= self.n_modes:
            raise ModalDataError(f"{self.source}: asked for {n} modes, have {self.n_modes}")
        return self.select(range(n))

    def select(self, modes):
        """The modes with the given indices (kept in ascending frequency)."""
        idx = np.sort(np.asarray(list(modes), dtype=int))
        return self._with(
            frequencies_hz=self.frequencies_hz[idx],
            shapes=None if self.shapes is None else self.shapes[:, idx],
            damping_ratios=None if self.damping_ratios is None else self.damping_ratios[idx],
            frequency_std=None if self.frequency_std is None else self.frequency_std[idx],
            shape_std=None if self.shape_std is None else self.shape_std[idx])

    def without_shapes(self):
        return self._with(shapes=None)

    def _with(self, **changes):
        return ModalData(**({f.name: getattr(self, f.name) for f in fields(self)} | changes))

    def to_dict(self):
        """The JSON form of DESIGN.md."""
        out = {"frequencies_hz": self.frequencies_hz.tolist()}
        if self.positions is not None:
            out["positions"] = self.positions.tolist()
        if self.offsets is not None:
            out["offsets"] = self.offsets.tolist()
        if self.shapes is not None:
            out["shapes"] = self.shapes.T.tolist()  # one list per mode
        if self.damping_ratios is not None:
            out["damping_ratios"] = self.damping_ratios.tolist()
        for name in ("frequency_std", "shape_std"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name).tolist()
        return out


# a mode phi is rigid when K phi vanishes to round-off: ||K phi|| <= NULL_TOL ||K|| ||phi||.
# A rigid motion's residual is of eps (1e-16) times that; the softest elastic mode of an FE
# beam of n elements has (1/n)^3 / 8 of it (1e-7 at 120 elements, 1e-11 at 2000), whatever
# its masses: the test is on K alone, as the rigid motions are K's null space.
NULL_TOL = 1e-12


def rigid_count(K, phi):
    """How many of the lowest columns of ``phi`` (eigenvectors of (K, M), ascending) lie in
    K's null space, to round-off (:data:`NULL_TOL`): the rigid-body modes of matrices
    that come without their structure (an identified K); an FE beam counts them from its
    supports instead (:attr:`models.beam.Beam.rigid_modes`)."""
    K = np.asarray(K, dtype=float)
    scale = float(np.max(np.sum(abs(K), axis=1))) if K.size else 0.0
    n = 0
    for j in range(phi.shape[1]):
        v = phi[:, j]
        if np.linalg.norm(K @ v, np.inf) > NULL_TOL * scale * np.linalg.norm(v, np.inf):
            break
        n += 1
    return n


def rayleigh_quotients(K, M, phi):
    """``phi_j' K phi_j / phi_j' M phi_j`` per column: the eigenvalues of (K, M) to the
    accuracy of their vectors squared.  LAPACK's eigenvalues are accurate to eps times
    the largest, which loses a soft mode beside a stiff mesh: a cantilever of 120 elements
    under a tip mass of 234 beam masses (lambda_1 ~ 1e-13 lambda_max) came out 0.1% off,
    differently from run to run; its Rayleigh quotient is right to 1e-7."""
    num = np.einsum("ij,ij->j", phi, K @ phi)
    den = np.einsum("ij,ij->j", phi, M @ phi)
    return num / den


def modal_analysis(K, M, n_modes=None, *, skip_rigid=True, n_rigid=None, check_finite=True):
    """Natural frequencies (Hz) and mass-normalised modes of (K, M) by scipy.linalg.eigh.

    When ``skip_rigid``, the rigid-body modes are left out: the lowest ``n_rigid`` (an FE
    beam's count from its supports, :meth:`models.beam.FEModel.modes`), else those in K's
    null space (:func:`rigid_count`).  No frequency threshold: a 1000 m beam's modes lie
    below 0.01 Hz, and a heavy tip mass's below every round-off bound on the eigenvalue.
    ``check_finite=False`` skips scipy's check of K and M for NaN and infinity (matrices
    assembled from a checked Beam: a non-finite result is then refused as a frequency).

    >>> f, phi = modal_analysis(np.array([[200.0, -100.0], [-100.0, 100.0]]), np.eye(2))
    >>> np.round(f, 4)
    array([0.9836, 2.5752])
    >>> f, _ = modal_analysis(np.array([[1.0, -1.0], [-1.0, 1.0]]), np.eye(2))  # one rigid
    >>> np.round(f, 4)
    array([0.2251])
    """
    K, M = np.asarray(K, dtype=float), np.asarray(M, dtype=float)
    n = K.shape[0]
    spare = (2 if n_rigid is None else n_rigid) if skip_rigid else 0
    want = n if n_modes is None else min(n, n_modes + spare)
    lam, phi = scipy.linalg.eigh(K, M, subset_by_index=[0, want - 1],
                                 check_finite=check_finite)
    if lam[0] < -1e-8 * max(abs(lam[-1]), 1.0):
        raise ValueError(f"K is not positive semi-definite (eigenvalue {lam[0]:.4g}): an axial "
                         f"compression beyond the buckling load, or a negative stiffness")
    f = np.sqrt(np.maximum(rayleigh_quotients(K, M, phi), 0.0)) / (2 * np.pi)
    if skip_rigid:
        r = rigid_count(K, phi) if n_rigid is None else min(int(n_rigid), f.size)
        f, phi = f[r:], phi[:, r:]
    if n_modes is not None:
        f, phi = f[:n_modes], phi[:, :n_modes]
    return f, phi


def mac(a, b):
    """Modal assurance criterion matrix: MAC[i, j] of column i of ``a`` and j of ``b``.

    The paper's mode-shape correlation e_m of eq. (29).

    >>> float(mac([[1.0], [2.0]], [[2.0], [4.0]])[0, 0])
    1.0
    """
    a, b = np.atleast_2d(np.asarray(a)), np.atleast_2d(np.asarray(b))
    if a.shape[0] != b.shape[0]:
        raise ValueError(f"MAC needs shapes at the same sensors: {a.shape[0]} vs {b.shape[0]}")
    if np.isrealobj(a) and np.isrealobj(b):
        num = (a.T @ b) ** 2
        den = np.einsum("ij,ij->j", a, a)[:, None] * np.einsum("ij,ij->j", b, b)[None, :]
    else:  # complex modes: conjugated products
        a, b = a.astype(complex), b.astype(complex)
        num = abs(a.conj().T @ b) ** 2
        den = np.outer(np.sum(abs(a) ** 2, axis=0), np.sum(abs(b) ** 2, axis=0))
    return np.divide(num, den, out=np.zeros(den.shape), where=den > 0)


# the weight of a frequency misfit against a shape's in pairing modes: a factor e between
# two frequencies costs what a MAC of 0 does.  Where the MAC tells the partners apart (a
# partner above 0.9, the rest below 0.5) the shift an effect makes (a few tens of percent,
# ln^2 < 0.1) never outweighs it; where the sensors alias two modes (MAC 0.999 with both:
# sin(6 pi x/L) and sin(8 pi x/L) at 8 equally spaced sensors) the frequency decides
PAIRING_FREQUENCY_WEIGHT = 1.0
# MAC above which two modes of one model cannot be told apart at the sensors
ALIASED_MAC = 0.9


def pair_modes(measured, model, *, min_mac=0.0, measured_hz=None, model_hz=None):
    """Pair measured modes with model modes one to one (Hungarian assignment, not by index)
    on shape and, when both frequency lists are given, frequency together: the cost of a
    pair is ``1 - MAC + w ln^2(f_measured / f_model)`` (``w`` is
    :data:`PAIRING_FREQUENCY_WEIGHT`), so the order of the modes is kept where the MACs are
    ambiguous.

    Returns a list of ``(i_measured, j_model, mac)`` sorted by ``i_measured``; pairs whose
    MAC is below ``min_mac`` are left out.

    >>> x = np.linspace(0, 1, 8)[:, None]
    >>> modes = np.sin(np.arange(1, 9) * np.pi * x)  # pinned-pinned, 8 sensors
    >>> measured = modes[:, :6].copy()
    >>> measured[4, 5] += 1e-3  # mode 6, as measured: the same vector as mode 8 there
    >>> [j for _, j, _ in pair_modes(measured, modes)][4:]  # MAC alone: mode 6 with 8
    [4, 7]
    >>> f = np.arange(1, 9) ** 2 * 10.0
    >>> [j for _, j, _ in pair_modes(measured, modes, measured_hz=f[:6], model_hz=f)][4:]
    [4, 5]
    """
    m = mac(measured, model)
    cost = 1.0 - m
    if measured_hz is not None and model_hz is not None:
        fm = np.asarray(measured_hz, dtype=float)[:m.shape[0], None]
        fs = np.asarray(model_hz, dtype=float)[None, :m.shape[1]]
        cost = cost + PAIRING_FREQUENCY_WEIGHT * np.log(fm / fs) ** 2
    rows, cols = linear_sum_assignment(cost)  # rows increasing
    return [(i, j, v) for i, j, v in zip(rows.tolist(), cols.tolist(), m[rows, cols].tolist(),
                                          strict=True) if v >= min_mac]


def aliased_modes(shapes, limit=ALIASED_MAC):
    """Pairs ``(j, k)`` (j < k, indices of ``shapes``' columns) that the sensors alias: MAC
    above ``limit``.  Their pairing with a measurement leans on the frequencies.

    >>> x = np.linspace(0, 1, 8)[:, None]
    >>> aliased_modes(np.sin(np.arange(1, 9) * np.pi * x))  # 6 and 8 at 8 sensors
    [(5, 7)]
    """
    m = mac(shapes, shapes)
    n = m.shape[0]
    return [(j, k) for j in range(n) for k in range(j + 1, n) if m[j, k] > limit]


# a measurement each of whose frequencies lies more than this factor from every frequency
# of the model it is compared with is no measurement of that model: no effect the diagnosis
# knows halves or doubles every mode (a tension to 3 times the buckling load would), while
# a unit error scales them all by 1000 or its root (a beam spec in mm, rad/s for Hz)
IMPLAUSIBLE_FACTOR = 2.0


def scale_mismatch(measured_hz, models_hz):
    """The factor (measured / model, the median over the modes, paired in order) when
    *every* measured frequency lies more than :data:`IMPLAUSIBLE_FACTOR` from the
    frequency of the same order of every model in ``models_hz`` (a list of frequency
    lists), else None.

    >>> scale_mismatch([4.8, 30.1], [[4.7, 29.9, 83.0]]) is None
    True
    >>> round(scale_mismatch([4800.0, 30100.0], [[4.7, 29.9, 83.0]]))
    1014
    >>> scale_mismatch([4800.0, 30100.0], [[4.7, 29.9], [4700.0, 29000.0]]) is None
    True
    """
    factors = []
    for g in models_hz:
        n = min(len(measured_hz), len(g))
        if n == 0:
            continue
        d = np.log(np.asarray(measured_hz[:n], dtype=float) / np.asarray(g[:n], dtype=float))
        if not np.all(abs(d) > math.log(IMPLAUSIBLE_FACTOR)):
            return None
        factors.append(float(np.exp(np.median(d))))
    return factors[int(np.argmin(np.abs(np.log(factors))))] if factors else None


def mismatch_message(source, factor, what):
    """One line for :func:`scale_mismatch`'s factor: what is off and its likely causes."""
    return (f"{source}: every measured frequency lies a factor {IMPLAUSIBLE_FACTOR:g} or more "
            f"from {what}'s (median {factor:.3g} times, mode by mode): a unit error (a beam "
            f"spec in mm instead of m, rad/s or kHz for Hz) or a measurement of another "
            f"structure")


def comac(a, b):
    """Coordinate MAC per sensor of paired shape matrices ``a`` and ``b`` (same columns):
    ``(sum_j |a_ij b_ij|)^2 / (sum_j a_ij^2 sum_j b_ij^2)`` (Lieven & Ewins, 1988)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"COMAC needs paired shapes of one size: {a.shape} vs {b.shape}")
    num = np.sum(abs(a * b), axis=1) ** 2
    den = np.sum(a * a, axis=1) * np.sum(b * b, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1), 1.0)


def corrupt(modal, percent=10.0, *, shape_percent=None, seed=None, distribution="uniform"):
    """The paper's noise: frequencies and mode shapes corrupted by ``percent`` noise.

    Each frequency is multiplied by ``1 + p u`` and each shape entry gets ``p u`` times
    its mode's largest magnitude added, with ``p = percent / 100`` and ``u`` drawn
    independently, uniform on [-1, 1] (or standard normal with
    ``distribution="normal"``).  ``shape_percent`` defaults to ``percent``.  Modes are
    re-sorted by frequency should noise swap two.
    """
    rng = np.random.default_rng(seed)
    draw = {"uniform": lambda size: rng.uniform(-1, 1, size),
            "normal": lambda size: rng.standard_normal(size)}
    if distribution not in draw:
        raise ValueError(f"distribution must be 'uniform' or 'normal', got {distribution!r}")
    p = percent / 100
    ps = p if shape_percent is None else shape_percent / 100
    f = modal.frequencies_hz * (1 + p * draw[distribution](modal.n_modes))
    shapes = None
    if modal.shapes is not None:
        peak = np.max(abs(modal.shapes), axis=0)
        shapes = modal.shapes + ps * peak * draw[distribution](modal.shapes.shape)
    order = np.argsort(f, kind="stable")
    return ModalData(f[order], None if shapes is None else shapes[:, order], modal.positions,
                     None if modal.damping_ratios is None else modal.damping_ratios[order],
                     source=f"{modal.source} + {percent:g}% noise")
