"""Beams: the immutable beam description and its finite-element model (Euler-Bernoulli or
Timoshenko, two-node elements with a deflection and a rotation per node).

Glossary
--------
x : position along the beam from the left end, m.
w, theta : transverse deflection (m) and rotation (rad), the two DOFs of a node.
EI : bending stiffness, N m^2.   m : mass per length, kg/m.
M, K : n x n mass and stiffness matrices of the free DOFs.
P : axial load, N (tension positive).
End conditions: ``clamped`` (w = theta = 0), ``pinned`` (w = 0), ``sliding`` (theta = 0),
``free`` (neither); springs and masses may be added at any end or interior point.
"""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace

import numpy as np

from .cache import SHARED

__all__ = [
    "END_CONDITIONS",
    "Attachment",
    "Beam",
    "FEModel",
    "Segment",
    "assemble",
    "attachment_blocks",
    "attachment_rows",
    "cowper_shear_coefficient",
    "element_blocks",
    "elements_for",
    "fe_modal_data",
    "interpolation_matrix",
]

END_CONDITIONS = ("clamped", "pinned", "free", "sliding")
# dense matrices: 5000 elements are 10,002 DOFs, 800 MB per matrix; 10^6 asked for 29 TB
MAX_ELEMENTS = 5000


def cowper_shear_coefficient(poisson_ratio):
    """Cowper's (1966) shear coefficient of a rectangular section: 10(1+nu)/(12+11nu)."""
    return 10 * (1 + poisson_ratio) / (12 + 11 * poisson_ratio)


@dataclass(frozen=True)
class Attachment:
    """A point mass and/or springs at ``position`` (m from the left end).

    ``mass`` in kg, ``rotary_inertia`` in kg m^2, ``translational`` spring in N/m,
    ``rotational`` spring in N m/rad.
    """

    position: float
    mass: float = 0.0
    rotary_inertia: float = 0.0
    translational: float = 0.0
    rotational: float = 0.0


@dataclass(frozen=True)
class Segment:
    """Bending stiffness and mass per length scaled by factors between ``start`` and
    ``end`` (m): a local stiffness loss is ``stiffness_factor < 1``."""

    start: float
    end: float
    stiffness_factor: float = 1.0
    mass_factor: float = 1.0


def _check_positive(name, value):
    if not (isinstance(value, int | float) and not isinstance(value, bool)
            and math.isfinite(value) and value > 0):
        raise ValueError(f"beam {name} must be a positive finite number, got {value!r}")


@dataclass(frozen=True)
class Beam:
    """A straight beam of rectangular section; SI units.  Operations return new beams.

    >>> b = Beam(length=1.2, width=0.019, height=0.0048, youngs_modulus=69e9, density=2710)
    >>> b.with_mass(1.2, 0.05)
    Beam(L=1.2 m, clamped-free, EI=12.08 N m^2, m=0.2472 kg/m, 1 attachment(s))
    """

    length: float
    width: float
    height: float
    youngs_modulus: float
    density: float
    poisson_ratio: float = 0.3
    left: str = "clamped"
    right: str = "free"
    attachments: tuple[Attachment, ...] = ()
    segments: tuple[Segment, ...] = ()
    axial_load: float = 0.0
    shear_coefficient: float | None = None  # None: Cowper's value for a rectangle

    def __post_init__(self):
        self._check()

    def _check(self, changed=None):
        """The checks of the fields ``changed`` (names; None: all), what a new beam must
        pass; the sizes' checks run when any size or the length changed (the attachments
        and segments must then lie on it too)."""
        sized = changed is None or not _SIZES.isdisjoint(changed)
        if sized:
            self._check_sizes()
        if changed is None or "poisson_ratio" in changed:
            if not (0 <= self.poisson_ratio < 0.5):
                raise ValueError(f"beam poisson_ratio must be in [0, 0.5), got "
                                 f"{self.poisson_ratio!r}")
        if changed is None or "left" in changed or "right" in changed:
            for side in ("left", "right"):
                if getattr(self, side) not in END_CONDITIONS:
                    raise ValueError(f"beam {side} end {getattr(self, side)!r} is not one of "
                                     f"{', '.join(END_CONDITIONS)}")
        if sized or "attachments" in changed:
            for a in self.attachments:
                if not 0 <= a.position <= self.length:
                    raise ValueError(f"attachment at {a.position!r} m lies outside the beam "
                                     f"[0, {self.length}] m")
                if min(a.mass, a.rotary_inertia, a.translational, a.rotational) < 0:
                    raise ValueError(f"attachment at {a.position} m has a negative value: {a}")
        if sized or "segments" in changed:
            for sg in self.segments:
                if not 0 <= sg.start < sg.end <= self.length:
                    raise ValueError(f"segment [{sg.start}, {sg.end}] m is not inside the beam")
                if sg.stiffness_factor <= 0 or sg.mass_factor <= 0:
                    raise ValueError(f"segment factors must be positive: {sg}")

    def _check_sizes(self):
        sizes = (self.length, self.width, self.height, self.youngs_modulus, self.density)
        if not all(type(v) in (float, int) and 0 < v < math.inf for v in sizes):
            for name in ("length", "width", "height", "youngs_modulus", "density"):
                _check_positive(name, getattr(self, name))
        # the section and the frequency scale sqrt(EI / m) / L^2 (rad/s) must be normal
        # floats that leave room for the squares the solvers take of omega^2 (up to a
        # thousand modes): 1e308 Pa overflowed there, a width of 4.9e-324 m divided by 0
        section = (self.area, self.second_moment, self.EI, self.mass_per_length)
        if not all(1e-300 < v < 1e300 for v in section):
            raise ValueError(f"beam width {self.width:g} m, height {self.height:g} m, "
                             f"youngs_modulus {self.youngs_modulus:g} Pa and density "
                             f"{self.density:g} kg/m^3 give a section beyond what floating "
                             f"point can hold")
        try:
            w0 = math.sqrt(self.EI / self.mass_per_length) / self.length**2
        except OverflowError:  # a length of 1e308 m
            w0 = 0.0
        if not 1e-60 < w0 < 1e60:
            raise ValueError(f"beam youngs_modulus {self.youngs_modulus:g} Pa, density "
                             f"{self.density:g} kg/m^3 and dimensions give a frequency scale "
                             f"of {w0:.3g} rad/s, beyond what floating point can solve")

    # -- derived section properties (eq. 17: I = b h^3 / 12, m = rho b h) --------------
    @property
    def area(self):
        return self.width * self.height

    @property
    def second_moment(self):
        return self.width * self.height**3 / 12

    @property
    def EI(self):  # noqa: N802 - the field's name
        return self.youngs_modulus * self.second_moment

    @property
    def mass_per_length(self):
        return self.density * self.area

    @property
    def mass(self):
        """Mass of the beam alone, kg."""
        return self.mass_per_length * self.length

    @property
    def kappa(self):
        if self.shear_coefficient is not None:
            return self.shear_coefficient
        return cowper_shear_coefficient(self.poisson_ratio)

    @property
    def shear_modulus(self):
        return self.youngs_modulus / (2 * (1 + self.poisson_ratio))

    def __repr__(self):
        extra = f", {len(self.attachments)} attachment(s)" if self.attachments else ""
        extra += f", {len(self.segments)} segment(s)" if self.segments else ""
        extra += f", P={self.axial_load:g} N" if self.axial_load else ""
        return (f"Beam(L={self.length:g} m, {self.left}-{self.right}, EI={self.EI:.4g} N m^2, "
                f"m={self.mass_per_length:.4g} kg/m{extra})")

    # -- variations (immutable: each returns a new beam) ------------------------------
    def _changed(self, **changes):
        """This beam with ``changes`` (fields by name), checked: dataclasses.replace without
        its walk over the fields (a fit builds thousands of beams)."""
        new = object.__new__(Beam)
        new.__dict__.update({name: self.__dict__[name] for name in _FIELDS}, **changes)
        new._check(changes)  # what changed (this beam passed the rest); nothing of this
        return new  # beam's cached (its rigid_modes) is carried over

    def with_ends(self, left, right):
        return self._changed(left=left, right=right)

    def with_mass(self, position, mass, rotary_inertia=0.0):
        return self._changed(attachments=self.attachments + (
            Attachment(position, mass=mass, rotary_inertia=rotary_inertia),))

    def with_spring(self, position, translational=0.0, rotational=0.0):
        return self._changed(attachments=self.attachments + (
            Attachment(position, translational=translational, rotational=rotational),))

    def with_segment(self, start, end, stiffness_factor=1.0, mass_factor=1.0):
        return self._changed(segments=self.segments + (
            Segment(start, end, stiffness_factor, mass_factor),))

    def supports_as_springs(self, translational, rotational):
        """The same beam with free ends and each constrained end DOF replaced by a spring
        (N/m, N m/rad): every end condition then shares one set of DOFs (12 for five
        elements), so matrices of different models can be compared entry by entry."""
        b = replace(self, left="free", right="free")
        for side, x in (("left", 0.0), ("right", self.length)):
            kind = getattr(self, side)
            kt = translational if kind in ("clamped", "pinned") else 0.0
            kr = rotational if kind in ("clamped", "sliding") else 0.0
            if kt or kr:
                b = b.with_spring(x, translational=kt, rotational=kr)
        return b

    def bare(self):
        """The same beam and ends without attachments, segments or axial load."""
        return replace(self, attachments=(), segments=(), axial_load=0.0)

    def with_axial_load(self, load):
        return self._changed(axial_load=load)

    @property
    def is_uniform(self):
        """No segments and attachments only at the ends: closed forms may apply."""
        return not self.segments and all(
            a.position in (0.0, self.length) for a in self.attachments)

    @functools.cached_property  # a Beam is a value: counted once
    def rigid_modes(self):
        """How many rigid-body modes (w = a + b x at 0 Hz) the supports and springs leave:
        the dimension of the rigid motions {a + b x} that no support or spring resists.

        Counted from the kinematics, exactly: a count at a small frequency would weigh
        omega^2 m L against the stiffness of the members, below round-off (a heavy tip mass
        puts an elastic mode at 1e-13 of the mesh's largest eigenvalue).  Under axial load
        the rotation is no rigid-body mode: tension gives it a frequency (an elastic root),
        compression makes it unstable (a negative omega^2, below every count, so among
        these).

        >>> [Beam(1.0, 0.02, 0.005, 70e9, 2700, left=a, right="free").rigid_modes
        ...  for a in ("clamped", "pinned", "sliding", "free")]
        [0, 1, 1, 2]
        """
        # the rigid motions are a + b x: each distinct place whose deflection is held, and
        # any held slope, removes one of the two (a spring holds what a support does)
        ends = ((self.left, 0.0), (self.right, self.length))
        places = {x for kind, x in ends if kind in ("clamped", "pinned")} | {
            a.position for a in self.attachments if a.translational > 0}
        slope = (any(kind in ("clamped", "sliding") for kind, _ in ends)
                 or any(a.rotational > 0 for a in self.attachments) or self.axial_load > 0)
        return 2 - min(2, len(places) + int(slope))

    def end_attachment(self, side):
        """The springs and masses summed at one end: (kt, kr, mass, inertia)."""
        x = 0.0 if side == "left" else self.length
        at = [a for a in self.attachments if a.position == x]
        return (sum(a.translational for a in at), sum(a.rotational for a in at),
                sum(a.mass for a in at), sum(a.rotary_inertia for a in at))


_FIELDS = tuple(f.name for f in fields(Beam))
_SIZES = frozenset({"length", "width", "height", "youngs_modulus", "density"})


@dataclass(frozen=True, repr=False)
class FEModel:
    """Assembled matrices of the free DOFs and what is needed to read shapes back."""

    beam: Beam
    nodes: np.ndarray  # node positions, m
    M: np.ndarray
    K: np.ndarray
    free: np.ndarray  # indices of the free DOFs among the 2 * n_nodes DOFs
    theory: str = "euler"
    lumped: bool = False
    extra: dict = field(default_factory=dict)

    def __repr__(self):
        return (f"FEModel({self.theory}, {len(self.nodes) - 1} elements, "
                f"{len(self.free)} free DOFs, {'lumped' if self.lumped else 'consistent'} mass)")

    @property
    def n_dof(self):
        return len(self.free)

    def modes(self, n_modes=None, *, skip_rigid=True):
        """The lowest ``n_modes`` natural frequencies (Hz) and mass-normalised modes
        (:func:`models.modal.modal_analysis`), the beam's rigid-body modes
        (:attr:`Beam.rigid_modes`, counted from its supports) left out when
        ``skip_rigid``."""
        from .modal import modal_analysis

        return modal_analysis(self.K, self.M, n_modes, skip_rigid=skip_rigid,
                              n_rigid=self.beam.rigid_modes, check_finite=False)

    def full(self, phi):
        """Free-DOF vectors (n_free, k) expanded with zeros at the constrained DOFs."""
        phi = np.asarray(phi)
        out = np.zeros((2 * len(self.nodes),) + phi.shape[1:], dtype=phi.dtype)
        out[self.free] = phi
        return out

    def interpolation(self, positions):
        """Matrix T (n_positions, n_free) with w(x) = T @ q (Hermite cubic shape functions;
        read-only: cached by mesh and positions, which a fit keeps)."""
        from .modal import POSITION_TOLERANCE

        positions = np.asarray(positions, dtype=float)
        tol = POSITION_TOLERANCE * self.beam.length  # a file's rounding: read at the end
        if positions.size and (positions.min() < -tol or positions.max() > self.beam.length
                               + tol):
            raise ValueError(f"positions must lie on the beam [0, {self.beam.length}] m")
        return interpolation_matrix(self.nodes, self.free, positions,
                                    self.extra.get("cache", SHARED))

    def element_matrix(self, e, which="K"):
        """Element ``e``'s stiffness (``"K"``) or mass (``"M"``) block in the free DOFs."""
        idx, k, m = self.extra["elements"][e]
        out = np.zeros((self.n_dof, self.n_dof))
        block = k if which == "K" else m
        keep = [i for i, d in enumerate(idx) if d is not None]
        dofs = [idx[i] for i in keep]
        out[np.ix_(dofs, dofs)] = block[np.ix_(keep, keep)]
        return out

    def dof(self, position, kind="w"):
        """Index among the free DOFs of the node at ``position`` (``kind`` "w" or "theta")."""
        i = int(np.argmin(abs(self.nodes - position)))
        if abs(self.nodes[i] - position) > 1e-9 * self.beam.length:
            raise ValueError(f"no node at {position} m")
        full = 2 * i + (kind == "theta")
        hit = np.flatnonzero(self.free == full)
        if not hit.size:
            raise ValueError(f"the {kind} DOF at {position} m is constrained")
        return int(hit[0])


def interpolation_matrix(nodes, free, positions, cache=None):
    """Matrix T (n_positions, n_free) with w(x) = T @ q on the mesh ``nodes`` over its
    DOFs ``free`` (Hermite cubic shape functions; read-only, kept in ``cache``)."""
    key = (np.asarray(nodes, dtype=float).tobytes(), np.asarray(free, dtype=np.intp).tobytes(),
           np.asarray(positions, dtype=float).tobytes())
    return (SHARED if cache is None else cache).get("interpolation", key,
                                                    lambda: _interpolation(*key))


def _interpolation(nodes_bytes, free_bytes, positions_bytes):
    nodes, positions = np.frombuffer(nodes_bytes), np.frombuffer(positions_bytes)
    free = np.frombuffer(free_bytes, dtype=np.intp)
    m = positions.size
    T = np.zeros((m, 2 * len(nodes)))
    # ufuncs rather than np.clip: this runs once per mesh a fit makes
    e = np.minimum(np.maximum(np.searchsorted(nodes, positions, side="right") - 1, 0),
                   len(nodes) - 2)
    h = nodes[e + 1] - nodes[e]
    xi = np.minimum(np.maximum((positions - nodes[e]) / h, 0.0), 1.0)
    xi2, xi3 = xi**2, xi**3
    vals = np.empty((m, 4))
    vals[:, 0] = 1 - 3 * xi2 + 2 * xi3
    vals[:, 1] = h * (xi - 2 * xi2 + xi3)
    vals[:, 2] = 3 * xi2 - 2 * xi3
    vals[:, 3] = h * (xi3 - xi2)
    T[np.arange(m)[:, None], 2 * e[:, None] + np.arange(4)] = vals
    T = T[:, free]
    T.flags.writeable = False
    return T


def _pattern(a, b, c, d, e, f):
    """A consistent mass's symmetric 4 x 4 pattern from its six distinct entries."""
    return [[a, b, c, -d], [b, e, d, -f], [c, d, a, -b], [-d, -f, -b, e]]


# each element matrix as coefficients of phi^0, phi^1, phi^2 (phi: the Timoshenko shear
# parameter 12 EI / (kappa G A h^2), 0 for Euler-Bernoulli) with the h^(n_i + n_j) of its
# rotational DOFs factored out, and with its prefactor below: Friedman & Kosmatka 1993,
# Computers & Structures 47(3) (at phi = 0 the Euler-Bernoulli Hermite element: the
# stiffness EI/h^3, the consistent mass m h/420 [156, 22, 54, -13; ...])
_K = np.array([[[12, 6, -12, 6], [6, 4, -6, 2], [-12, -6, 12, -6], [6, 2, -6, 4]],
               [[0, 0, 0, 0], [0, 1, 0, -1], [0, 0, 0, 0], [0, -1, 0, 1]],
               np.zeros((4, 4))], dtype=float)  # x EI / ((1 + phi) h^3)
_MT = np.array([_pattern(78, 11, 27, 6.5, 2, 1.5), _pattern(147, 19.25, 63, 15.75, 3.5, 3.5),
                _pattern(70, 8.75, 35, 8.75, 1.75, 1.75)])  # x m h / (210 (1 + phi)^2)
_MR = np.array([[[36, 3, -36, 3], [3, 4, -3, -1], [-36, -3, 36, -3], [3, -1, -3, 4]],
                [[0, -15, 0, -15], [-15, 5, 15, -5], [0, 15, 0, 15], [-15, -5, 15, 5]],
                [[0, 0, 0, 0], [0, 10, 0, 5], [0, 0, 0, 0], [0, 5, 0, 10]]],
               dtype=float)  # x rho I / (30 (1 + phi)^2 h)
_KG = np.array([[36, 3, -36, 3], [3, 4, -3, -1], [-36, -3, 36, -3], [3, -1, -3, 4]],
               dtype=float)  # x 1 / (30 h): the geometric stiffness of a unit tension
_ROTATIONS = np.array([False, True, False, True])  # the element's DOFs w1, t1, w2, t2


def _element_matrices(h, EI, m, theory, beam, lumped, axial=True):
    """Element stiffness, mass and unit-load geometric stiffness, each (elements, 4, 4),
    of elements of lengths ``h`` with bending stiffnesses ``EI`` and masses per length
    ``m`` (arrays, one entry per element); the geometric stiffness None unless
    ``axial``."""
    h, EI, m = (np.asarray(v, dtype=float) for v in (h, EI, m))
    d = np.where(_ROTATIONS, h[:, None], 1.0)
    scale = d[:, :, None] * d[:, None, :]  # h^(n_i + n_j)
    if theory == "euler":  # phi = 0: the coefficients of phi^0 alone
        phi = 0.0

        def matrix(coefficients, prefactor):
            return (prefactor[:, None] * coefficients[0].reshape(1, 16)).reshape(
                -1, 4, 4) * scale
    else:
        factor = EI / beam.EI  # segments scale E I and, with it, the shear stiffness
        phi = 12 * EI / (beam.kappa * beam.shear_modulus * beam.area * factor * h * h)
        powers = np.stack([np.ones_like(phi), phi, phi * phi], axis=1)

        def matrix(coefficients, prefactor):
            return (prefactor[:, None] * (powers @ coefficients.reshape(3, 16))).reshape(
                -1, 4, 4) * scale

    k = matrix(_K, EI / ((1 + phi) * h**3))
    mm = matrix(_MT, m * h / (210 * (1 + phi) ** 2))
    if theory != "euler":  # rotary inertia per length rho I = m I / A (kg m)
        mm = mm + matrix(_MR, m / beam.area * beam.second_moment / (30 * (1 + phi) ** 2 * h))
    if lumped:  # HRZ: diagonal scaled so the translational masses sum to m h
        diag = np.diagonal(mm, axis1=1, axis2=2)
        mm = (diag * (m * h / (diag[:, 0] + diag[:, 2]))[:, None])[:, :, None] * np.eye(4)
    kg = None if not axial else (1 / (30 * h))[:, None, None] * _KG * scale
    return k, mm, kg


def _place(nodes, x):
    """Where the position ``x`` acts on the mesh ``nodes``: ``(d, w, t, node)``, the first
    of the four DOFs (w1, t1, w2, t2) of the element it lies in and the coefficients
    giving w(x) and theta(x) from them (the element's Hermite shape functions and their
    slopes); at a node (within 1e-9 of the length), that node's own DOFs alone, and
    ``node`` its index (else None)."""
    n = len(nodes)
    j = int(np.searchsorted(nodes, x))
    i = j - 1 if j == n or (j > 0 and x - nodes[j - 1] <= nodes[j] - x) else j  # nearest
    if abs(nodes[i] - x) <= 1e-9 * (nodes[-1] - nodes[0]):  # on a node
        if i < n - 1:
            return 2 * i, (1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), i
        return 2 * i - 2, (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0), i
    e = min(max(j - 1, 0), n - 2)
    h = float(nodes[e + 1] - nodes[e])
    xi = float(x - nodes[e]) / h
    return 2 * e, (1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3),
                   3 * xi**2 - 2 * xi**3, h * (-xi**2 + xi**3)), \
        ((-6 * xi + 6 * xi**2) / h, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / h,
         -2 * xi + 3 * xi**2), None


def _shape_rows(nodes, x):
    """Rows (over all 2 * n_nodes DOFs) giving w(x) and theta(x) from the nodal DOFs."""
    d, w4, t4, _ = _place(nodes, x)
    w, t = np.zeros(2 * len(nodes)), np.zeros(2 * len(nodes))
    w[d:d + 4], t[d:d + 4] = w4, t4
    return w, t


def attachment_rows(nodes, attachments, free=None):
    """``(attachment, n_w, n_t)`` of each of ``attachments`` on the mesh ``nodes``: the rows
    giving w and theta at its position (:func:`_shape_rows`), over the DOFs ``free`` when
    given, else over all of them."""
    rows = [(a, *_shape_rows(nodes, a.position)) for a in attachments]
    return rows if free is None else [(a, w[free], t[free]) for a, w, t in rows]


def _attachment_block(a, w, t):
    """The stiffness and mass attachment ``a`` adds on the DOFs of the rows ``w`` and
    ``t`` (w(x) = w q, theta(x) = t q): its springs and its masses on each."""
    ww, tt = np.outer(w, w), np.outer(t, t)
    return a.translational * ww + a.rotational * tt, a.mass * ww + a.rotary_inertia * tt


def attachment_blocks(nodes, attachments, signs):
    """``(dofs, K_a, M_a)``: the stiffness and mass the ``attachments`` add, each times its
    ``signs`` entry (+1 or -1: a difference of two sets), on the DOFs ``dofs`` (of all the
    mesh's, increasing) that they touch, the four of the element each acts in
    (:func:`_place`)."""
    places = [_place(nodes, a.position) for a in attachments]
    dofs = np.array(sorted({p[0] + k for p in places for k in range(4)}), dtype=np.intp)
    K, M = np.zeros((dofs.size, dofs.size)), np.zeros((dofs.size, dofs.size))
    _add_attachments(K, M, attachments, places, signs, dofs)
    return dofs, K, M


def _add_attachments(K, M, attachments, places, signs=None, dofs=None):
    """``K`` and ``M`` with the ``attachments`` added (each times its ``signs`` entry), each
    at its place (:func:`_place`): on the four DOFs of the element it acts in, or on its
    node's own two; the rows and columns of ``K`` and ``M`` are the mesh's DOFs, or
    ``dofs`` of them."""
    for n, (a, (d, w, t, node)) in enumerate(zip(attachments, places, strict=True)):
        sign = 1.0 if signs is None else signs[n]
        at = d if dofs is None else int(np.searchsorted(dofs, d))  # four consecutive DOFs
        if node is not None:  # on its node's own DOFs, w and theta
            i = at + 2 * node - d
            K[i, i] += sign * a.translational
            K[i + 1, i + 1] += sign * a.rotational
            M[i, i] += sign * a.mass
            M[i + 1, i + 1] += sign * a.rotary_inertia
            continue
        k, m = _attachment_block(a, w, t)
        K[at:at + 4, at:at + 4] += sign * k
        M[at:at + 4, at:at + 4] += sign * m


def _mesh(beam, n_elements, cache):
    """Uniform nodes plus a node at every attachment and segment boundary (read-only).

    A uniform node closer than 0.3 of an element to such a feature is moved onto it
    rather than kept beside it (an attachment that close to an end gets no node: the end
    stays): a sliver element's stiffness grows as 1/h^3 (a 0.1 mm element in a 3 mm mesh
    is ~1e7 times its neighbours') and drowns the low eigenvalues in round-off
    (tests/models/test_roots.py: a mass near an end cuts no sliver element)."""
    key = (beam.length, tuple(a.position for a in beam.attachments),
           tuple((s.start, s.end) for s in beam.segments), n_elements)
    return cache.get("nodes", key, lambda: _nodes(*key))


def _nodes(L, attached, segments, n_elements):
    """:func:`_mesh` of a beam of length ``L`` with attachments at ``attached`` and
    ``segments`` (start, end)."""
    h = L / n_elements
    base = np.arange(n_elements + 1) * h
    base[-1] = L
    # an attachment within 0.3 of an element of an end (which stays) gets no node of its
    # own: it acts inside the end element through the shape functions, where a node of
    # its own would cut a sliver element; the response then also varies smoothly as the
    # attachment moves past 0.3 h, which a fit of its position needs
    inner = [x for x in attached if 0.3 * h <= x <= L - 0.3 * h or x in (0.0, L)]
    extra = np.array(sorted(set(inner + [x for s in segments for x in s])), dtype=float)
    if extra.size:
        near = np.min(abs(base[:, None] - extra[None, :]), axis=1) < 0.3 * h
        near[[0, -1]] = False  # the ends stay
        base = base[~near]
    nodes = np.sort(np.concatenate([base, extra]))
    tol = 1e-9 * L
    keep = np.ones(nodes.size, bool)
    keep[1:] = nodes[1:] - nodes[:-1] > tol  # each node once, near-duplicates too
    nodes = nodes[keep]
    for x in extra:  # snap near-duplicates onto the requested positions
        nodes[np.argmin(abs(nodes - x))] = x
    nodes.flags.writeable = False
    return nodes



# what the element matrices depend on: every field of a Beam but its attachments and ends
_ELEMENT_FIELDS = ("length", "width", "height", "youngs_modulus", "density", "poisson_ratio",
                   "segments", "axial_load", "shear_coefficient")


def element_blocks(beam, nodes, elements=slice(None), *, theory="euler", lumped=False):
    """The stiffness (the axial load's geometric stiffness included) and mass blocks,
    each (elements, 4, 4) over the DOFs w1, t1, w2, t2, of ``elements`` (indices, default
    all) of ``beam`` on the mesh ``nodes``: each element's length, and its bending
    stiffness and mass per length times the factors of the segments its mid-point lies
    in."""
    lengths = (nodes[1:] - nodes[:-1])[elements]
    mids = (0.5 * (nodes[:-1] + nodes[1:]))[elements]
    sf, mf = np.ones(lengths.size), np.ones(lengths.size)
    for s in beam.segments:
        inside = (mids >= s.start) & (mids <= s.end)
        sf[inside] *= s.stiffness_factor
        mf[inside] *= s.mass_factor
    k, me, kg = _element_matrices(lengths, beam.EI * sf, beam.mass_per_length * mf, theory,
                                  beam, lumped, axial=beam.axial_load != 0)
    return (k if kg is None else k + beam.axial_load * kg), me


@functools.lru_cache(maxsize=64)
def _block_places(n_elements):
    """Where each element's 4 x 4 block goes in the flattened matrix over all
    ``2 (n_elements + 1)`` DOFs (read-only; the same for every mesh of that size)."""
    n = 2 * (n_elements + 1)
    dofs = 2 * np.arange(n_elements)[:, None] + np.arange(4)  # (elements, 4)
    flat = (dofs[:, :, None] * n + dofs[:, None, :]).ravel()
    flat.flags.writeable = False
    return flat


def _elements(beam, nodes_bytes, theory, lumped):
    """The element part of ``assemble`` (K and M over all DOFs before attachments and
    supports, and the element blocks).  Cached by ``assemble``: a fit that moves a mass or
    stiffens a spring reassembles only those (an eigen-sensitivity's matrix difference
    costs 0.1 ms, not 0.5); keyed by :data:`_ELEMENT_FIELDS`, what the elements depend on
    (``beam``'s attachments and ends are not read)."""
    nodes = np.frombuffer(nodes_bytes)
    n = 2 * len(nodes)
    ke, me = element_blocks(beam, nodes, theory=theory, lumped=lumped)
    flat = _block_places(len(nodes) - 1)
    K = np.bincount(flat, ke.ravel(), minlength=n * n).reshape(n, n)
    M = np.bincount(flat, me.ravel(), minlength=n * n).reshape(n, n)
    for a in (K, M, ke, me):
        a.flags.writeable = False
    return K, M, ke, me


def assemble(beam, n_elements=40, *, theory="euler", lumped=False, nodes=None, cache=None):
    """Finite-element matrices of ``beam`` with at least ``n_elements`` elements.

    Parameters
    ----------
    beam : Beam
    n_elements : int
        Uniform elements; a node is added at every attachment and segment boundary.
    theory : {"euler", "timoshenko"}
        Euler-Bernoulli Hermite cubic elements, or Timoshenko elements with shear
        deformation and rotary inertia (shear coefficient ``beam.kappa``).
    lumped : bool
        HRZ-lumped (diagonal) mass instead of the consistent mass.
    nodes : array, optional
        Explicit node positions (m), from 0 to L, instead of the uniform mesh; segments
        must start and end at nodes, attachments may sit inside elements.
    cache : models.cache.ModelCache, optional
        Where the mesh, the element matrices and the interpolation matrices are kept
        (default :data:`models.cache.SHARED`).

    Returns
    -------
    FEModel with M, K over the free DOFs (K includes the geometric stiffness of the axial
    load and every spring; M every point mass and rotary inertia).

    >>> b = Beam(length=1.0, width=0.02, height=0.005, youngs_modulus=70e9, density=2700)
    >>> fe = assemble(b, 10)
    >>> fe
    FEModel(euler, 10 elements, 20 free DOFs, consistent mass)
    """
    if theory not in ("euler", "timoshenko"):
        raise ValueError(f"theory must be 'euler' or 'timoshenko', got {theory!r}")
    if (not isinstance(n_elements, numbers.Integral) or isinstance(n_elements, bool)
            or not 1 <= n_elements <= MAX_ELEMENTS):
        raise ValueError(f"n_elements must be a whole number from 1 to {MAX_ELEMENTS} (the "
                         f"matrices are dense), got {n_elements!r}")
    n_elements = int(n_elements)
    cache = SHARED if cache is None else cache
    if nodes is None:
        nodes = _mesh(beam, n_elements, cache)
    else:
        nodes = np.asarray(nodes, dtype=float)
        tol = 1e-9 * beam.length
        if (nodes.size < 2 or np.any(np.diff(nodes) <= tol) or abs(nodes[0]) > tol
                or abs(nodes[-1] - beam.length) > tol):
            raise ValueError(f"nodes must increase from 0 to L = {beam.length} m, each by "
                             f"more than 1e-9 L")
        missing = [sg for sg in beam.segments
                   if min(np.min(abs(nodes - sg.start)), np.min(abs(nodes - sg.end))) > tol]
        if missing:
            raise ValueError(f"segments must start and end at nodes: {missing}")
    key = (tuple(getattr(beam, name) for name in _ELEMENT_FIELDS), nodes.tobytes(), theory,
           lumped)
    K, M, ke, me = cache.get("elements", key,
                                    lambda: _elements(beam, nodes.tobytes(), theory, lumped))
    K, M = K.copy(), M.copy()
    n = 2 * len(nodes)
    _add_attachments(K, M, beam.attachments, [_place(nodes, a.position)
                                              for a in beam.attachments])
    fixed = []
    for side, i in (("left", 0), ("right", len(nodes) - 1)):
        kind = getattr(beam, side)
        if kind in ("clamped", "pinned"):
            fixed.append(2 * i)
        if kind in ("clamped", "sliding"):
            fixed.append(2 * i + 1)
    keep = np.ones(n, bool)
    keep[fixed] = False
    free = np.flatnonzero(keep)
    # the pieces, for parametrised identification: per element (DOFs among the free ones,
    # stiffness and mass blocks with the element's own factors) and per attachment (the
    # rows giving w and theta at its position)
    elements = _Lazy(lambda: _element_pieces(ke, me, tuple(free)), len(ke))
    attachments = _Lazy(lambda: attachment_rows(nodes, beam.attachments, free),
                        len(beam.attachments))
    return FEModel(beam, nodes, M.take(free, 0).take(free, 1), K.take(free, 0).take(free, 1),
                   free, theory, lumped,
                   {"elements": elements, "attachments": attachments, "cache": cache})


def elements_for(beam, n_modes, *, at_least=1, error=1e-4, cache=None):
    """The fewest uniform elements (at least ``at_least``) whose frequency error at mode
    ``n_modes`` stays within ``error`` (relative).

    The consistent-mass Hermite cubic element overestimates a frequency by
    ``(k h)^4 / 1440`` to leading order (``k`` the mode's wavenumber, ``h`` the element
    length): 3.4e-5 at mode 5 of a cantilever on 30 elements, 1% at mode 20, as
    ``tests/models/test_modal.py`` checks against transfer matrices.  ``k`` is read off a
    first solve, ``(omega^2 m / EI)^(1/4)`` with the beam's own section (FE frequencies lie
    above the exact ones, so the estimate errs on the fine side).  Kept in ``cache``
    (default :data:`models.cache.SHARED`) by its arguments (a Beam is a value).

    >>> b = Beam(1.2, 0.019, 0.0048, 69e9, 2710)
    >>> elements_for(b, 6, at_least=30), elements_for(b, 20, at_least=30)
    (30, 100)
    """
    cache = SHARED if cache is None else cache

    def count():
        n0 = max(int(at_least), int(n_modes) // 2 + 2)
        f, _ = assemble(beam, n0, cache=cache).modes(n_modes)
        omega = 2 * math.pi * float(f[-1])
        k = (omega**2 * beam.mass_per_length / beam.EI) ** 0.25
        return max(int(at_least), math.ceil(k * beam.length / (1440 * error) ** 0.25))

    return cache.get("elements_for", (beam, int(n_modes), int(at_least), float(error)), count)


class _Lazy(Sequence):
    """A list built by ``build()`` when first read (an assembly's per-element pieces and
    attachment rows: a fit's thousand assemblies never read them)."""

    def __init__(self, build, size):
        self._build, self._size, self._list = build, size, None

    def __getitem__(self, i):
        if self._list is None:
            self._list = self._build()
        return self._list[i]

    def __len__(self):
        return self._size


def _element_pieces(ke, me, free):
    """Per element: its DOFs among the ``free`` ones (None where constrained) and its
    stiffness and mass blocks."""
    where = {d: i for i, d in enumerate(free)}
    return [([where.get(d) for d in range(2 * e, 2 * e + 4)], ke[e], me[e])
            for e in range(len(ke))]


def fe_modal_data(fe, n_modes, positions, *, source=None):
    """ModalData of an assembled model: lowest ``n_modes`` elastic modes at ``positions``,
    shapes scaled to a largest magnitude of 1 (positive)."""
    from .modal import ModalData, normalize_shapes

    f, phi = fe.modes(n_modes)
    shapes = normalize_shapes(fe.interpolation(positions) @ phi)
    return ModalData(f, shapes, positions, source=source or repr(fe))
