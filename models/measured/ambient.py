"""Modes from ambient (operational) acceleration records: covariance-driven stochastic
subspace identification with a stabilization diagram, and each mode's uncertainty from a
segment-wise bootstrap.

Input: UFF 58 time responses (function type 1; the abscissa in s, one dataset per
sensor, node coordinates from dataset 15) or CSV (a ``time`` column in s, then one
column per sensor headed by its position in m).  The records must sample the band at
least twice its upper end (Nyquist) and last at least ``MIN_PERIODS`` periods of its
lower end; a constant channel, a missing or non-numeric value, unequal time steps are
each refused, naming the file.

SSI-cov (Peeters & De Roeck 1999, Mech. Syst. Signal Process. 13(6)): the output
covariances ``R_i`` at lags 1..2p build a block Toeplitz matrix whose SVD gives the
observability matrix at each model order n; its shift structure gives ``A`` and ``C``,
whose eigenvalues are the poles and ``C psi`` the shapes.  A pole is stable when one of
the next lower order lies within 1% in frequency, 5% in damping and MAC 0.98 in shape;
the stable poles in the band are grouped by frequency (1%), a group present at half the
orders is a mode (its median frequency; its shape from the highest order), and two
groups within 5% whose shapes are alike (MAC > 0.9) are one mode (the more persistent).
The uncertainty: the record cut into segments (as many as hold ``MIN_PERIODS`` periods
of the lowest mode, 4 to ``SEGMENTS``), each identified at the median stable order; the
scatter of a mode's segment frequencies, divided by sqrt(segments), is its
``frequency_std`` (a bootstrap over segments: Reynders et al. 2008, Mech. Syst. Signal
Process. 22(4)), with the spread of the mode's frequency over the higher model orders
added in quadrature (the identification's own bias); likewise its shape's ``shape_std``.
A pole the segments do not find again (within 3%, in half of them) is the noise's and
left out, as is one whose shape's phases scatter (modal phase collinearity below 0.8).

Written by hand on numpy rather than through pyOMA2 (tried, 1.4.3): its SSI-cov with
uncertainty took 73 s on a 200 s, 8-channel record, its automated clustering returned
dozens of clusters for four modes, and its progress bars write to stderr.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg

from ..modal import ModalData, ModalDataError, mac
from .uff import node_coordinates, read_sets, regular_file

__all__ = ["MIN_PERIODS", "Records", "ambient_records", "modes_from_records", "read_records",
           "ssi_cov", "write_records"]

MIN_PERIODS = 20  # the fewest periods of the band's lowest frequency a record must hold
SEGMENTS = 8
# a segment's pole within this of a mode is that mode found again: a low mode's frequency
# from a segment of 20-odd periods scatters by about sqrt(zeta / (pi f T)), 1-2%
SEGMENT_MATCH = 0.03
MERGE = {"freq": 0.05, "mac": 0.9}  # groups this close with shapes this alike: one mode
MPC_MIN = 0.8  # the least phase collinearity of a structural mode's shape
MAX_TOEPLITZ = 1200  # rows of the block Toeplitz matrix (its SVD is the cost)
STABLE = {"freq": 0.01, "damping": 0.05, "mac": 0.98}


@dataclass(frozen=True)
class Records:
    """Time records: ``data`` (samples x sensors, m/s^2), sampling rate ``fs`` (Hz), the
    sensors' ``positions`` (m), the ``source`` file(s), and the sensors' ``offsets``
    across the width (m from the centreline; None when not known)."""

    data: np.ndarray
    fs: float
    positions: np.ndarray
    source: str
    offsets: np.ndarray | None = None

    @property
    def duration(self):
        return self.data.shape[0] / self.fs


def read_records(paths):
    """:class:`Records` from one CSV file, or from UFF files of type-1 datasets 58."""
    paths = [Path(p) for p in ([paths] if isinstance(paths, str | Path) else paths)]
    for p in paths:
        regular_file(p)
    if len(paths) == 1 and paths[0].suffix.lower() == ".csv":
        return _read_csv(paths[0])
    if any(p.suffix.lower() == ".csv" for p in paths):
        raise ModalDataError(f"{paths[0]}: give one CSV file, or UFF files")
    return _read_uff(paths)


def _read_csv(path):
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if len(rows) < 3:
        raise ModalDataError(f"{path}: expected a header and records, got {len(rows)} lines")
    head = [h.strip() for h in rows[0]]
    if not head or head[0].lower() not in ("time", "t", "time (s)"):
        raise ModalDataError(f"{path}: the first column must be 'time' (s), got {head[:1]}")
    try:
        positions = np.array([float(h.split("(")[0]) for h in head[1:]])
    except ValueError:
        raise ModalDataError(f"{path}: each sensor column's header must be its position in "
                             f"m, got {head[1:]}") from None
    if positions.size == 0:
        raise ModalDataError(f"{path}: no sensor columns beside the time")
    values = np.full((len(rows) - 1, len(head)), np.nan)
    for i, row in enumerate(rows[1:], 2):
        if len(row) != len(head):
            raise ModalDataError(f"{path}: line {i} has {len(row)} values, the header "
                                 f"{len(head)} columns")
        for j, v in enumerate(row):
            try:
                values[i - 2, j] = float(v)
            except ValueError:
                raise ModalDataError(f"{path}: line {i}, column {head[j]!r}: {v!r} is not a "
                                     f"number") from None
    if not np.all(np.isfinite(values)):
        i, j = np.argwhere(~np.isfinite(values))[0]
        raise ModalDataError(f"{path}: line {i + 2}, column {head[j]!r} is not finite")
    t = values[:, 0]
    return _records(values[:, 1:], t, positions, str(path))


def _read_uff(paths):
    channels, times, nodes, sets_all = [], [], [], []
    for p in paths:
        sets = read_sets(p)
        sets_all += sets
        for s in sets:
            if s.get("type") != 58:
                continue
            if int(s.get("func_type", -1)) != 1:
                raise ModalDataError(f"{p}: dataset 58 of function type {s.get('func_type')} "
                                     f"(expected 1, a time response)")
            y = np.asarray(s["data"])
            if np.iscomplexobj(y):
                raise ModalDataError(f"{p}: a time response holds complex values")
            channels.append(y.astype(float))
            times.append(np.asarray(s["x"], dtype=float))
            nodes.append(int(s["rsp_node"]))
    if not channels:
        raise ModalDataError(f"{paths[0]}: no time response (dataset 58, function type 1)")
    n = min(len(c) for c in channels)
    if any(len(c) != n for c in channels):
        raise ModalDataError(f"{paths[0]}: the time responses have different lengths")
    if any(not np.allclose(t, times[0]) for t in times):
        raise ModalDataError(f"{paths[0]}: the time responses have different time axes")
    x, y = node_coordinates(sets_all, nodes, None, paths[0])
    return _records(np.column_stack(channels), times[0], np.asarray(x, dtype=float),
                    ", ".join(map(str, paths)), y)


def _records(data, t, positions, source, offsets=None):
    dt = np.diff(t)
    if dt.size < 2 or np.any(dt <= 0) or not np.allclose(dt, dt[0], rtol=1e-6):
        raise ModalDataError(f"{source}: the time steps must be positive and equal")
    const = np.flatnonzero(np.ptp(data, axis=0) == 0)
    if const.size:
        raise ModalDataError(f"{source}: the channel of the sensor at {positions[const[0]]:g} "
                             f"m is constant (a dead sensor?)")
    order = np.argsort(positions, kind="stable")
    return Records(data[:, order], 1.0 / float(dt[0]), positions[order], source,
                   None if offsets is None else np.asarray(offsets, dtype=float)[order])


def _covariances(y, lags):
    """R_k = E[y_{t+k} y_t^T], k = 1..lags, by FFT (unbiased: each lag over its count)."""
    y = y - y.mean(axis=0)
    n, m = y.shape
    size = 1 << int(np.ceil(np.log2(2 * n)))
    Y = np.fft.rfft(y, size, axis=0)
    full = np.fft.irfft(Y[:, :, None] * np.conj(Y[:, None, :]), size, axis=0)
    return [full[k] / (n - k) for k in range(1, lags + 1)]


def ssi_cov(y, fs, orders, block_rows):
    """Poles of SSI-cov at each model order in ``orders``: {order: (frequencies Hz,
    damping ratios, shapes (sensors x poles, real))}, the conjugate pairs and the
    unstable or overdamped poles left out."""
    R = np.asarray(_covariances(y, 2 * block_rows))
    m = y.shape[1]
    i = np.arange(block_rows)
    # the block Toeplitz matrix: block (i, j) is R_{p + i - j} (R[k] holds lag k + 1)
    T = R[block_rows + i[:, None] - i[None, :] - 1].transpose(0, 2, 1, 3).reshape(
        block_rows * m, block_rows * m)
    # only the leading singular vectors make the observability matrix: the eigenvectors
    # of T T^T for its largest eigenvalues (the squared singular values)
    k = min(max(orders), T.shape[0])
    w, U = scipy.linalg.eigh(T @ T.T, subset_by_index=[T.shape[0] - k, T.shape[0] - 1],
                             driver="evr")
    s, U = np.sqrt(np.clip(w[::-1], 0.0, None)), U[:, ::-1]
    out = {}
    for n in orders:
        obs = U[:, :n] * np.sqrt(s[:n])
        A = np.linalg.lstsq(obs[:-m], obs[m:], rcond=None)[0]
        lam, psi = np.linalg.eig(A)
        mu = np.log(lam.astype(complex)) * fs
        f = np.abs(mu) / (2 * np.pi)
        z = -mu.real / np.maximum(np.abs(mu), 1e-300)
        phi = obs[:m] @ psi
        keep = (mu.imag > 0) & (z > 0) & (z < 0.2) & (_mpc(phi) >= MPC_MIN)
        out[n] = (f[keep], z[keep], _real(phi[:, keep]))
    return out


def _mpc(phi):
    """Each complex shape's modal phase collinearity (Pappa et al. 1993): 1 for a shape
    whose entries share one phase (a lightly, proportionally damped mode), near 0 for
    the scattered phases of a noise pole."""
    re, im = phi.real, phi.imag
    sxx, syy, sxy = np.sum(re * re, 0), np.sum(im * im, 0), np.sum(re * im, 0)
    tr, det = sxx + syy, sxx * syy - sxy**2
    disc = np.sqrt(np.maximum(tr**2 / 4 - det, 0))
    l1, l2 = tr / 2 + disc, tr / 2 - disc
    return ((l1 - l2) / np.maximum(l1 + l2, 1e-300)) ** 2


def _real(phi):
    """Complex shapes rotated to be real (the phase of the largest entry), signed by it."""
    if phi.size == 0:
        return np.zeros((phi.shape[0], 0))
    k = np.argmax(np.abs(phi), axis=0)
    rot = np.exp(-1j * np.angle(phi[k, np.arange(phi.shape[1])]))
    return (phi * rot).real


def modes_from_records(rec, *, band=None, max_order=60, block_rows=None):
    """The :class:`ModalData` of :class:`Records` (see the module text): frequencies in
    ``band`` (Hz; default 0..0.4 fs), with ``frequency_std``, ``shape_std`` and damping."""
    lo, hi = band if band is not None else (0.0, 0.4 * rec.fs)
    where = rec.source
    if hi > rec.fs / 2:
        raise ModalDataError(f"{where}: sampled at {rec.fs:g} Hz, below twice the band's "
                             f"upper end {hi:g} Hz (Nyquist)")
    m = rec.data.shape[1]
    # the covariances' lags span a period of the band's lowest end, within a Toeplitz
    # matrix of at most MAX_TOEPLITZ rows (and enough rows for the highest order)
    p = block_rows or int(max(max_order // m + 2, min(
        math.ceil(rec.fs / max(lo, rec.fs / 1000)), MAX_TOEPLITZ // m)))
    orders = list(range(2, max_order + 1, 2))
    poles = ssi_cov(rec.data, rec.fs, orders, p)
    stable = []
    for a, b in zip(orders[:-1], orders[1:], strict=True):
        f0, z0, s0 = poles[a]
        f1, z1, s1 = poles[b]
        for j in range(f1.size):
            if not lo <= f1[j] <= hi or f0.size == 0:
                continue
            i = int(np.argmin(abs(f0 - f1[j])))
            if abs(f0[i] / f1[j] - 1) < STABLE["freq"] and abs(z0[i] - z1[j]) < \
                    STABLE["damping"] * max(z1[j], 1e-3) + 1e-3 and \
                    mac(s0[:, [i]], s1[:, [j]])[0, 0] > STABLE["mac"]:
                stable.append((f1[j], z1[j], b, s1[:, j]))
    stable.sort(key=lambda t: t[0])
    groups, cur = [], []
    for pole in stable:
        if cur and pole[0] > cur[-1][0] * (1 + STABLE["freq"]):
            groups.append(cur)
            cur = []
        cur.append(pole)
    if cur:
        groups.append(cur)
    modes = [g for g in groups if len({q[2] for q in g}) >= len(orders) / 2]
    # one mode split into two groups a few percent apart (a noise pole borrowing its
    # shape): the two shapes alike (MAC > 0.9) are one mode, the more persistent group
    merged = []
    for g in modes:
        h = merged[-1] if merged else None
        if h is not None and g[0][0] < h[-1][0] * (1 + MERGE["freq"]) and mac(
                _shape(g)[:, None], _shape(h)[:, None])[0, 0] > MERGE["mac"]:
            if len({q[2] for q in g}) > len({q[2] for q in h}):
                merged[-1] = g
            continue
        merged.append(g)
    modes = merged
    if not modes:
        raise ModalDataError(f"{where}: no stable mode in the band {lo:g}-{hi:g} Hz")
    f = np.array([float(np.median([q[0] for q in g])) for g in modes])
    # the spread over the model orders: the identification's own bias, beside the noise
    # (of the higher half of the orders that found it: the lower ones converge on it)
    spread = np.array([float(np.std([q[0] for q in g if q[2] >= np.median(
        [r[2] for r in g])])) for g in modes])
    if rec.duration * f[0] < MIN_PERIODS:
        raise ModalDataError(f"{where}: {rec.duration:g} s holds {rec.duration * f[0]:.3g} "
                             f"periods of the lowest mode ({f[0]:.4g} Hz); at least "
                             f"{MIN_PERIODS} are needed to identify it")
    z = np.array([float(np.median([q[1] for q in g])) for g in modes])
    shapes = np.column_stack([_shape(g) for g in modes])
    # the segments are identified at the orders' median where the modes were stable (the
    # highest splits a mode of a short segment into two)
    order = int(2 * round(np.median([q[2] for g in modes for q in g]) / 2))
    f_std, s_std, found = _bootstrap(rec, f, shapes, order, p)
    # a structural mode is found again in independent segments of the record; a pole
    # the segments do not reproduce (in half of them, within SEGMENT_MATCH) is the noise's
    f_std = np.sqrt(f_std**2 + spread**2)
    keep = found >= 0.5
    if not np.any(keep):
        raise ModalDataError(f"{where}: no mode in the band {lo:g}-{hi:g} Hz is found "
                             f"again in the record's segments")
    shapes = shapes[:, keep] / np.max(np.abs(shapes[:, keep]), axis=0)
    return ModalData(f[keep], shapes, rec.positions, z[keep], source=where,
                     frequency_std=f_std[keep], shape_std=s_std[keep], offsets=rec.offsets)


def _shape(group):
    """A group's shape: its pole's at the highest order."""
    return max(group, key=lambda q: q[2])[3]


def _bootstrap(rec, f, shapes, order, p):
    """Per mode, the standard deviation of the whole record's frequency and shape (the
    scatter over the segments at ``order``, divided by sqrt(segments)) and the fraction
    of the segments it was found in (within ``SEGMENT_MATCH``).  The segments: as many as hold
    ``MIN_PERIODS`` periods of the lowest mode each, from 4 to ``SEGMENTS``."""
    # as many segments as hold MIN_PERIODS periods of the lowest mode each (4 to 8)
    segments = int(np.clip(rec.duration * f.min() // MIN_PERIODS, 4, SEGMENTS))
    n = rec.data.shape[0] // segments
    seg_f, seg_s = [], []
    for k in range(segments):
        fk, _, sk = ssi_cov(rec.data[k * n:(k + 1) * n], rec.fs, [order], p)[order]
        row_f, row_s = np.full(f.size, np.nan), np.full(shapes.shape, np.nan)
        for i in range(f.size):
            if fk.size == 0:
                continue
            j = int(np.argmin(abs(fk - f[i])))
            if abs(fk[j] / f[i] - 1) < SEGMENT_MATCH:
                row_f[i] = fk[j]
                s = sk[:, j] * np.sign(sk[:, j] @ shapes[:, i])
                row_s[:, i] = s / np.max(np.abs(s))
        seg_f.append(row_f)
        seg_s.append(row_s)
    seg_f, seg_s = np.array(seg_f), np.array(seg_s)
    ok = np.isfinite(seg_f)
    count = ok.sum(axis=0)
    many = np.maximum(count, 1)
    mean = np.where(ok, seg_f, 0.0).sum(axis=0) / many
    var = np.where(ok, (seg_f - mean) ** 2, 0.0).sum(axis=0) / np.maximum(count - 1, 1)
    f_std = np.sqrt(var) / np.sqrt(many)  # the scatter over segments, of the whole record
    ref = shapes / np.max(np.abs(shapes), axis=0)
    dev = np.where(np.isfinite(seg_s), seg_s - ref[None], 0.0)
    entries = np.isfinite(seg_s).sum(axis=(0, 1))
    s_std = np.sqrt(np.sum(dev**2, axis=(0, 1)) / np.maximum(entries, 1)) / np.sqrt(many)
    s_std = np.where((entries > 0) & (s_std > 0), s_std, 0.05)
    return np.maximum(f_std, 1e-6 * f), np.maximum(s_std, 1e-6), count / segments


def write_records(rec, path, *, binary=False):
    """Write :class:`Records` as UFF (dataset 15 of the sensors' nodes at x along the beam,
    y their offsets; one dataset 58 of function type 1 per sensor) or CSV (positions only),
    by the suffix, atomically."""
    from frames.files import atomic_write

    path = Path(path)
    n, m = rec.data.shape
    t = np.arange(n) / rec.fs
    if path.suffix.lower() == ".csv":
        def write_csv(tmp):
            with open(tmp, "w", newline="", encoding="utf-8") as fh:
                w = csv.writer(fh)
                w.writerow(["time", *(f"{x:.6g}" for x in rec.positions)])
                for k in range(n):
                    w.writerow([repr(float(t[k])), *(repr(float(v)) for v in rec.data[k])])

        atomic_write(path, write_csv, error=ModalDataError)
        return
    import pyuff

    nodes = np.arange(1, m + 1)
    zeros = np.zeros(m)
    sets = [pyuff.prepare_15(node_nums=nodes, def_cs=np.ones(m, int), disp_cs=np.ones(m, int),
                             color=np.ones(m, int), x=rec.positions,
                             y=zeros if rec.offsets is None else rec.offsets, z=zeros,
                             return_full_dict=True)]
    for k, node in enumerate(nodes):
        sets.append(pyuff.prepare_58(
            binary=int(binary), id1=f"acceleration {node}:3", id2=rec.source[:80],
            func_type=1, ver_num=0, load_case_id=0, rsp_ent_name="beam", rsp_node=int(node),
            rsp_dir=3, ref_ent_name="NONE", ref_node=0, ref_dir=0, ord_data_type=4,
            num_pts=n, abscissa_spacing=1, abscissa_min=0.0, abscissa_inc=1.0 / rec.fs,
            z_axis_value=0.0, abscissa_spec_data_type=17, abscissa_axis_units_lab="s",
            ordinate_spec_data_type=12, orddenom_spec_data_type=0, z_axis_spec_data_type=0,
            data=rec.data[:, k], x=t))

    def write_uff(tmp):
        pyuff.UFF(tmp).write_sets(sets, mode="overwrite")

    atomic_write(path, write_uff, error=ModalDataError)


def ambient_records(modal, fs, duration, *, damping=0.01, noise=0.05, seed=0):
    """Acceleration records of the modes of ``modal`` (ModalData with shapes) driven by
    white noise, each mode a second-order system discretised exactly (zero-order hold),
    their responses of equal variance, with sensor noise of ``noise`` times the records'
    RMS: the synthetic ambient test of the tests and benches."""
    from scipy import signal

    rng = np.random.default_rng(seed)
    n = int(round(duration * fs))
    y = np.zeros((n, modal.shapes.shape[0]))
    zeta = np.broadcast_to(np.asarray(damping, dtype=float), modal.frequencies_hz.shape)
    for k, f in enumerate(modal.frequencies_hz):
        w, z = 2 * np.pi * f, float(zeta[k])
        A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
        B, C, D = np.array([[0.0], [1.0]]), np.array([[-w * w, -2 * z * w]]), np.array([[1.0]])
        Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, D), 1.0 / fs)
        num, den = signal.ss2tf(Ad, Bd, Cd, Dd)
        q = signal.lfilter(num[0], den, rng.standard_normal(n))
        y += np.outer(q / np.std(q), modal.shapes[:, k])
    y += noise * float(np.std(y)) * rng.standard_normal(y.shape)
    return Records(y, float(fs), np.asarray(modal.positions, dtype=float),
                   f"ambient records of {modal.source}", modal.offsets)
