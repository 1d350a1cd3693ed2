"""Frequency response functions (FRFs): UFF dataset 58 in and out (pyuff), and synthesis.

A modal test hands over FRFs, one per response point, as UFF 58 (ASCII) or 58b (binary)
datasets, with the nodes' coordinates in dataset 15.  :func:`read_frf` reads them into
:class:`FRFs`, checking what acquisition files get wrong: the function type (4: FRF, not a
time record or a spectrum), complex ordinates, one frequency axis and one reference for
all, finite values, a known ordinate (8 displacement, 11 velocity, 12 acceleration, per
force).  Every FRF is converted to **accelerance** (m/s^2 per N): ``A = -omega^2 X =
i omega V``; the original forms are kept in :attr:`FRFs.converted_from`.

:func:`frf_of` computes FRFs of a finite-element model by solving ``(K + i omega C -
omega^2 M) x = f`` line by line (no modal truncation), for proportional or any other
damping; :func:`rayleigh` gives a damping matrix with set ratios at two frequencies.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg

from ..modal import ModalDataError
from .uff import node_coordinates, read_sets

__all__ = ["FORMS", "FRFs", "frf_of", "frf_of_modes", "frfs_of_sets", "rayleigh", "read_frf",
           "write_frf"]

# UFF 58 ordinate specific data type -> FRF form (denominator: 13, excitation force)
FORMS = {8: "receptance", 11: "mobility", 12: "accelerance"}
_CODES = {v: k for k, v in FORMS.items()}
_FUNC_TYPES = {0: "general", 1: "time response", 2: "auto spectrum", 3: "cross spectrum",
               4: "frequency response function", 5: "transmissibility", 6: "coherence",
               7: "auto correlation", 8: "cross correlation", 9: "power spectral density"}


def _to_accelerance(H, freq, form):
    """Convert FRFs of ``form`` to accelerance (m/s^2/N)."""
    iw = 2j * np.pi * np.asarray(freq)
    if form == "accelerance":
        return H
    if form == "mobility":
        return H * iw
    if form == "receptance":
        return H * iw**2
    raise ValueError(f"form must be one of {sorted(_CODES)}, got {form!r}")


def _from_accelerance(A, freq, form):
    """Accelerance to ``form``; at a 0 Hz line, where receptance and mobility are
    undefined from accelerance, 0 is written (files only; nothing reads it back as data)."""
    iw = 2j * np.pi * np.asarray(freq)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = {"accelerance": A, "mobility": A / iw, "receptance": A / iw**2}[form]
    return np.where(np.isfinite(out), out, 0.0)


@dataclass(frozen=True, eq=False)
class FRFs:
    """Single-reference FRFs in accelerance (m/s^2/N), one row per response point.

    ``H`` is (n_responses, n_lines) complex on ``frequencies_hz``; ``nodes`` are the UFF
    response node numbers, ``positions`` their x (m) along the beam, ``direction`` the
    response direction (1..3: x, y, z), ``reference`` the (node, direction) of the force;
    ``offsets`` the responses' y across the width (m from the centreline; None: unknown).
    """

    frequencies_hz: np.ndarray
    H: np.ndarray
    nodes: np.ndarray
    positions: np.ndarray
    reference: tuple
    direction: int = 3
    converted_from: tuple = ("accelerance",)
    source: str = "<frfs>"
    offsets: np.ndarray | None = None

    form = "accelerance"

    def __post_init__(self):
        f, H = np.asarray(self.frequencies_hz, float), np.asarray(self.H, complex)
        if H.ndim != 2 or H.shape[1] != f.size:
            raise ModalDataError(f"{self.source}: H must be (responses, {f.size} lines), got "
                                 f"{H.shape}")
        if np.any(np.diff(f) <= 0):
            raise ModalDataError(f"{self.source}: frequency axis must increase")
        if not (np.all(np.isfinite(H)) and np.all(np.isfinite(f))):
            raise ModalDataError(f"{self.source}: FRFs hold NaN or infinite values")
        if len(self.nodes) != H.shape[0] or len(self.positions) != H.shape[0]:
            raise ModalDataError(f"{self.source}: {H.shape[0]} FRFs, {len(self.nodes)} nodes, "
                                 f"{len(self.positions)} positions")
        object.__setattr__(self, "frequencies_hz", f)
        object.__setattr__(self, "H", H)
        object.__setattr__(self, "nodes", np.asarray(self.nodes, int))
        object.__setattr__(self, "positions", np.asarray(self.positions, float))
        if self.offsets is not None:
            y = np.asarray(self.offsets, float)
            if y.shape != self.positions.shape or not np.all(np.isfinite(y)):
                raise ModalDataError(f"{self.source}: offsets must be one finite y (m) per "
                                     f"response")
            object.__setattr__(self, "offsets", y)

    def __repr__(self):
        f = self.frequencies_hz
        return (f"FRFs({len(self.nodes)} responses x {f.size} lines, {f[0]:.4g}-{f[-1]:.4g} "
                f"Hz, reference node {self.reference[0]} dir {self.reference[1]}, accelerance)")

    @property
    def driving_point(self):
        """Row index of the response at the reference (same node and direction), or None."""
        node, direction = self.reference
        if abs(direction) != self.direction:
            return None
        hits = np.flatnonzero(self.nodes == node)
        return int(hits[0]) if hits.size else None

    def as_form(self, form):
        """The FRFs in ``form`` ('receptance', 'mobility', 'accelerance'), (n, lines)."""
        return _from_accelerance(self.H, self.frequencies_hz, form)


# -- reading ------------------------------------------------------------------------------
def _check_58(s, i, where):
    """One dataset 58: -> (node, signed dir, ref, form, x, data); errors name the dataset."""
    label = (f"{where}: dataset 58 #{i} (response node {s.get('rsp_node')} dir "
             f"{s.get('rsp_dir')})")
    ft = s.get("func_type")
    if ft != 4:
        raise ModalDataError(f"{label} is function type {ft} "
                             f"({_FUNC_TYPES.get(ft, 'unknown')}), not a frequency response "
                             f"function (type 4)")
    code = s.get("ordinate_spec_data_type")
    if code not in FORMS:
        raise ModalDataError(f"{label}: ordinate data type {code} is not displacement (8), "
                             f"velocity (11) or acceleration (12) per force")
    data = np.asarray(s.get("data"))
    if not np.iscomplexobj(data):
        raise ModalDataError(f"{label}: real-valued ordinates; an FRF is complex "
                             f"(ord_data_type 5 or 6)")
    x = np.asarray(s.get("x"), float)
    if x.size != data.size or x.size < 8:
        raise ModalDataError(f"{label}: {x.size} abscissae for {data.size} values")
    if not (np.all(np.isfinite(data)) and np.all(np.isfinite(x))):
        bad = np.flatnonzero(~np.isfinite(data))
        at = f" at {x[bad[0]]:.6g} Hz" if bad.size else ""
        raise ModalDataError(f"{label}: NaN or infinite values{at}")
    ref = (int(s.get("ref_node", 0)), int(s.get("ref_dir", 0)))
    if ref[1] == 0 or ref == (0, 0):
        raise ModalDataError(f"{label}: no reference (ref_node {ref[0]}, ref_dir {ref[1]}); an "
                             f"FRF needs the excitation's node and direction")
    return int(s["rsp_node"]), int(s["rsp_dir"]), ref, FORMS[code], x, data


def read_frf(paths, *, direction=None, positions=None):
    """FRFs from UFF 58/58b files (one file with many FRFs, or a set of files).

    Parameters
    ----------
    paths : path or list of paths
    direction : int, optional
        The beam's transverse direction (1, 2, 3 for x, y, z); FRFs in other directions are
        left out.  Default: the one direction all FRFs share (an error if they differ).
    positions : dict, optional
        ``{node: x in m}`` for files without dataset 15 (or 2411) node coordinates.
    """

    paths = [paths] if isinstance(paths, str | Path) else list(paths)
    if not paths:
        raise ModalDataError("no FRF files given")
    return frfs_of_sets([(Path(p), read_sets(Path(p))) for p in paths], direction=direction,
                        positions=positions)


def frfs_of_sets(files, *, direction=None, positions=None):
    """:func:`read_frf` on files already read: ``[(path, pyuff datasets), ...]``."""

    paths = [path for path, _ in files]
    rows, first = [], None
    for path, sets in files:
        found = 0
        for s in sets:
            if s.get("type") == 58:
                found += 1
                node, d, ref, form, x, data = _check_58(s, found, path)
                if first is None:
                    first = (path, x, ref)
                elif x.size != first[1].size or not np.allclose(x, first[1], rtol=1e-9,
                                                                atol=1e-12):
                    raise ModalDataError(
                        f"{path}: dataset 58 #{found} (node {node}) has another frequency "
                        f"axis ({x.size} lines, {x[0]:.6g}-{x[-1]:.6g} Hz) than {first[0]} "
                        f"({first[1].size} lines, {first[1][0]:.6g}-{first[1][-1]:.6g} Hz)")
                rows.append((node, d, form, data, path, ref))
        if not found:
            raise ModalDataError(f"{path}: no dataset 58 (FRFs) in the file")
    reference = _reference(rows, first)
    rows = [r[:5] for r in rows]
    dirs = sorted({abs(r[1]) for r in rows})
    if direction is None:
        if len(dirs) > 1:
            raise ModalDataError(f"{paths[0]}: FRFs in directions {dirs}; say which is the "
                                 f"beam's transverse one (direction=)")
        direction = dirs[0]
    rows = [r for r in rows if abs(r[1]) == direction]
    if not rows:
        raise ModalDataError(f"{paths[0]}: no FRF in direction {direction} (have {dirs})")
    seen = {}
    for node, _, _, _, path in rows:
        if node in seen:
            raise ModalDataError(f"{path}: two FRFs for node {node} direction {direction} "
                                 f"(also in {seen[node]})")
        seen[node] = path
    x, y = node_coordinates([s for _, sets in files for s in sets], [r[0] for r in rows],
                            positions, paths[0])
    freq = first[1]
    H = np.array([np.sign(d) * _to_accelerance(data, freq, form)
                  for _, d, form, data, _ in rows])
    order = np.argsort(x, kind="stable")
    return FRFs(freq, H[order], np.array([r[0] for r in rows])[order], x[order],
                reference=reference, direction=direction,
                converted_from=tuple(sorted({r[2] for r in rows})),
                source=", ".join(map(str, paths)), offsets=None if y is None else y[order])


def _reference(rows, first):
    """The one reference of the rows (a roving-accelerometer set), or, for a roving-hammer
    set (one response, the force at every point), that response, each row turned into
    the FRF of its force point by reciprocity (H_rs = H_sr, the two directions' signs
    folded into the row's): ``rows`` are changed in place."""
    refs = {r[5] for r in rows}
    if len(refs) == 1:
        return first[2]
    responses = {(r[0], abs(r[1])) for r in rows}
    if len(responses) > 1:
        path = rows[0][4]
        raise ModalDataError(f"{path}: FRFs of {len(refs)} references and {len(responses)} "
                             f"responses (MIMO); one reference (a roving accelerometer) or "
                             f"one response (a roving hammer) is supported")
    node, d = rows[0][0], rows[0][1]
    for i, (_, rd, form, data, path, (ref_node, ref_dir)) in enumerate(rows):
        rows[i] = (ref_node, int(np.sign(rd)) * ref_dir, form, data, path, (node, d))
    return (node, abs(d))


def write_frf(frfs, path, *, form="accelerance", binary=False):
    """Write datasets 15 (the nodes at x along the beam, y their offsets) and one 58 (or
    58b) per FRF, atomically."""
    import pyuff

    from frames.files import atomic_write

    if form not in _CODES:
        raise ValueError(f"form must be one of {sorted(_CODES)}, got {form!r}")
    nodes = frfs.nodes
    zeros = np.zeros(nodes.size)
    sets = [pyuff.prepare_15(node_nums=nodes, def_cs=np.ones(nodes.size, int),
                             disp_cs=np.ones(nodes.size, int), color=np.ones(nodes.size, int),
                             x=frfs.positions, y=zeros if frfs.offsets is None else
                             frfs.offsets, z=zeros, return_full_dict=True)]
    H = frfs.as_form(form)
    f = frfs.frequencies_hz
    even = bool(np.allclose(np.diff(f), f[1] - f[0], rtol=1e-9))
    for k, node in enumerate(nodes):
        sets.append(pyuff.prepare_58(
            binary=int(binary), id1=f"FRF {node}:{frfs.direction} / {frfs.reference[0]}:"
            f"{frfs.reference[1]}", id2=frfs.source[:80], func_type=4, ver_num=0,
            load_case_id=0, rsp_ent_name="beam", rsp_node=int(node), rsp_dir=frfs.direction,
            ref_ent_name="beam", ref_node=int(frfs.reference[0]),
            ref_dir=int(frfs.reference[1]), ord_data_type=6, num_pts=f.size,
            abscissa_spacing=int(even), abscissa_min=float(f[0]),
            abscissa_inc=float(f[1] - f[0]) if even else 0.0, z_axis_value=0.0,
            abscissa_spec_data_type=18, abscissa_axis_units_lab="Hz",
            ordinate_spec_data_type=_CODES[form], orddenom_spec_data_type=13,
            z_axis_spec_data_type=0, data=H[k], x=f))

    def write(tmp):
        pyuff.UFF(tmp).write_sets(sets, mode="overwrite")

    atomic_write(path, write, error=ModalDataError)


# -- synthesis ----------------------------------------------------------------------------
def rayleigh(M, K, zeta, f1, f2):
    """``C = a M + b K`` with damping ratio ``zeta`` at ``f1`` and ``f2`` (Hz)."""
    w1, w2 = 2 * np.pi * f1, 2 * np.pi * f2
    a, b = np.linalg.solve([[1 / (2 * w1), w1 / 2], [1 / (2 * w2), w2 / 2]], [zeta, zeta])
    return a * np.asarray(M) + b * np.asarray(K)


def _banded(A, band):
    """``A`` in the diagonal-ordered form of scipy.linalg.solve_banded."""
    n = A.shape[0]
    ab = np.zeros((2 * band + 1, n), A.dtype)
    for k in range(-band, band + 1):
        d = np.diagonal(A, k)
        if k >= 0:
            ab[band - k, k:] = d
        else:
            ab[band - k, :n + k] = d
    return ab


def frf_of(fe, positions, reference, frequencies_hz, *, C=None, noise=0.0, rng=None,
           nodes=None):
    """Accelerance FRFs of FE model ``fe`` at ``positions`` for a unit force at ``reference``.

    Solves ``(K + i omega C - omega^2 M) x = T_ref^T`` at every line with a banded LU
    (exact for the matrices: no modal truncation).  ``noise`` adds complex Gaussian noise of
    that fraction of each line's magnitude (measurement noise on the spectra).
    """
    f = np.asarray(frequencies_hz, float)
    T = fe.interpolation(positions)
    t_ref = fe.interpolation([reference])[0].astype(complex)
    M, K = np.asarray(fe.M), np.asarray(fe.K)
    C = np.zeros_like(M) if C is None else np.asarray(C, float)
    nz = np.nonzero((M != 0) | (K != 0) | (C != 0))
    band = int(np.max(abs(nz[0] - nz[1])))
    Mb, Kb, Cb = (_banded(A, band) for A in (M, K, C))
    H = np.empty((T.shape[0], f.size), complex)
    for j, w in enumerate(2 * np.pi * f):
        x = scipy.linalg.solve_banded((band, band), Kb - w * w * Mb + 1j * w * Cb, t_ref,
                                      check_finite=False)
        H[:, j] = -(w * w) * (T @ x)
    if noise:
        rng = np.random.default_rng(rng)
        H = H + noise * abs(H) * (rng.standard_normal(H.shape)
                                  + 1j * rng.standard_normal(H.shape)) / np.sqrt(2)
    nodes = np.arange(1, len(positions) + 1) if nodes is None else np.asarray(nodes)
    at = np.flatnonzero(np.isclose(positions, reference, rtol=0, atol=1e-9))
    ref_node = int(nodes[at[0]]) if at.size else int(nodes.max()) + 1  # off the sensors
    return FRFs(f, H, nodes, positions, reference=(ref_node, 3), direction=3,
                source=f"FRFs of {fe!r}")


def frf_of_modes(frequencies_hz, shapes, reference_shape, damping, lines_hz, positions, *,
                 reference_node=None, noise=0.0, rng=None, source="FRFs of modes",
                 offsets=None):
    """Accelerance FRFs by modal superposition: ``shapes`` (sensors, modes) and
    ``reference_shape`` (modes,) mass-normalised (m/sqrt(kg)) at the responses and at the
    force, modal ``damping`` ratios; ``noise`` as :func:`frf_of`.  The force acts at
    ``reference_node`` (a response's node number, 1-based) or off the sensors; ``offsets``:
    the responses' y across the width (m)."""
    f = np.asarray(lines_hz, float)
    w = 2 * np.pi * f[None, :]
    wn = 2 * np.pi * np.asarray(frequencies_hz, float)[:, None]
    z = np.broadcast_to(np.asarray(damping, float), wn.shape[:1])[:, None]
    receptance = 1.0 / (wn**2 - w**2 + 2j * z * wn * w)
    H = -(w**2) * ((np.asarray(shapes) * np.asarray(reference_shape)[None, :]) @ receptance)
    if noise:
        rng = np.random.default_rng(rng)
        H = H + noise * abs(H) * (rng.standard_normal(H.shape)
                                  + 1j * rng.standard_normal(H.shape)) / np.sqrt(2)
    nodes = np.arange(1, len(positions) + 1)
    ref = int(reference_node) if reference_node is not None else len(positions) + 1
    return FRFs(f, H, nodes, np.asarray(positions, float), reference=(ref, 3), direction=3,
                source=source, offsets=offsets)
