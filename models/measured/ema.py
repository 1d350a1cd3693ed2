"""Experimental modal analysis: measured FRFs -> modal data, on sdypy-EMA.

Poles come from sdypy-EMA's LSCF estimator at model orders 2, 4, ..., 2 ``max_order``.
The stable poles are then chosen automatically from that stabilization diagram, here
rather than with sdypy's interactive chart or its ``select_closest_poles`` (which returns
0 Hz for a window without a stable pole, silently):

1. a pole is *physical* if it lies in the band with 0 < zeta < ``max_damping``, and
   *stable* if the next lower order has a pole within ``tol_freq`` (relative) in frequency
   and ``tol_damping`` (relative) in damping;
2. stable poles are clustered by frequency across orders (a new cluster where the sorted
   frequencies jump by more than 2 ``tol_freq``);
3. a cluster is a mode if it is stable at ``min_orders`` or more orders; its frequency is the
   median, its **uncertainty** the spread (standard deviation) across orders;
4. with ``n_modes`` the most persistent clusters are kept (LSFD fits all of them), and
   too few is an error naming the band; with ``near`` the cluster nearest each given
   frequency (within 10%) is taken, and a frequency with none is an error naming its window.

sdypy-EMA's own padding of the lines below the first one (``np.arange(0, f0, df)``) can
add one line too many in floating point and shift every pole by one line (1% at 5 Hz with
0.05 Hz lines, seen here); the lines are padded here instead.

With every mode of the band asked for (no ``n_modes``, no ``near``), each peak of an FRF
that stands more than ``PEAK_RATIO`` (3) times above that FRF's RMS over the band must
become a mode or be set aside with its reason: a peak no cluster lies within 2% of (a low
mode beside strong higher ones, which LSCF over a wide band misses at its orders) is sought
again by LSCF on its own window (a factor ``PEAK_WINDOW`` either side).

Modal constants come from sdypy-EMA's LSFD (with lower and upper residuals) on the chosen
poles; real normal modes from its Gladwell-Ahmadian-Ismail rotation.  Every mode is
checked before it is returned: frequency finite, positive and in the band, damping in
(0, ``max_damping``), shape finite and not zero, and the FRFs rebuilt from the modes match
the measured ones near each mode (correlation, per mode, reported).  A mode that fails is
an error when modes were asked for, else set aside with its reason
(:attr:`Extraction.set_aside`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..modal import ModalData, ModalDataError, normalize_shapes

__all__ = ["ExtractionError", "Extraction", "extract", "extract_modes"]


class ExtractionError(ModalDataError):
    """Modes that cannot be extracted from the FRFs; the message names the band."""


@dataclass(frozen=True, eq=False)
class Extraction:
    """The outcome of :func:`extract`: modal data and how it was obtained."""

    modal: ModalData
    uncertainty_hz: np.ndarray  # spread of each mode's frequency across model orders
    stable_orders: np.ndarray  # at how many model orders each mode was stable
    correlation: np.ndarray  # measured vs rebuilt FRFs around each mode
    diagram: dict  # stabilization diagram: order, frequency, damping, stable per pole
    reconstructed: np.ndarray  # FRFs rebuilt from the modes (accelerance)
    frfs: object
    band: tuple
    axis: dict | None = None  # how the frequency axis was snapped to its grid, or None
    # peaks that stand out of the FRFs and became no mode, each with its reason
    set_aside: tuple = ()

    def to_dict(self):
        m = self.modal
        return {"band_hz": list(self.band), "axis_snapped": self.axis,
                "set_aside": list(self.set_aside),
                "frequencies_hz": m.frequencies_hz.tolist(),
                "uncertainty_hz": self.uncertainty_hz.tolist(),
                "damping_ratios": m.damping_ratios.tolist(),
                "stable_orders": self.stable_orders.tolist(),
                "frf_correlation": self.correlation.tolist(),
                "positions": m.positions.tolist(),
                "converted_from": list(self.frfs.converted_from)}


# an FRF's line more than this many times its RMS over the band is a peak that must
# become a mode or be set aside with its reason; the window (a factor either side) in
# which a peak no pole of the whole band explains is sought again
PEAK_RATIO = 3.0
PEAK_WINDOW = 1.25

# the relative precision a file can hold a frequency to: pyuff writes abscissae as E13.5
# (6 significant digits, half a unit of the last: 5e-6), with room to spare
FILE_PRECISION = 1e-5


def _grid(freq, source):
    """The axis as lines k df (k whole), and how far it was moved there (None if not).

    LSCF needs lines at whole multiples of the spacing.  An axis written as values
    carries each to the file's precision only (0.143254 Hz for 1/6.98 Hz): it is snapped
    to the least-squares grid when every line lies within that precision of it and
    within 1% of a spacing; anything further is an uneven axis, refused."""
    i = np.arange(freq.size)
    nominal = (freq[-1] - freq[0]) / (freq.size - 1)
    k0 = round(freq[0] / nominal)
    k = k0 + i
    df = float(k @ freq / (k @ k))  # the grid k df closest to the axis, k0 as found
    grid = k * df
    shift = abs(freq - grid)
    if np.all(shift <= 1e-12 * freq[-1]):
        return freq, None
    if np.all(shift <= FILE_PRECISION * abs(freq) + 1e-12) and np.all(shift <= 0.01 * df):
        return grid, {"spacing_hz": df, "first_line": int(k0),
                      "max_shift_hz": float(shift.max())}
    raise ExtractionError(f"{source}: LSCF needs evenly spaced lines at multiples of the "
                          f"spacing ({nominal:.6g} Hz); the axis starts at {freq[0]:.6g} Hz and "
                          f"lies up to {shift.max():.3g} Hz off that grid (more than the "
                          f"file's precision)")


def _diagram(model, band, max_damping, tol_freq, tol_damping):
    rows = []  # (order index, pole index, f, zeta)
    for j, poles in enumerate(model.all_poles):
        poles = np.asarray(poles)
        with np.errstate(divide="ignore", invalid="ignore"):
            f = abs(poles) / (2 * np.pi)
            z = -poles.real / abs(poles)
        ok = ((poles.imag > 0) & np.isfinite(f) & (f >= band[0]) & (f <= band[1])
              & (z > 0) & (z < max_damping))
        rows += [(j, i, f[i], z[i]) for i in np.flatnonzero(ok)]
    d = np.array(rows, dtype=float).reshape(-1, 4)
    stable = np.zeros(len(d), bool)
    for k, (j, _, f, z) in enumerate(d):
        prev = d[d[:, 0] == j - 1]
        stable[k] = bool(np.any((abs(prev[:, 2] - f) < tol_freq * f)
                                & (abs(prev[:, 3] - z) < tol_damping * z)))
    return {"order": 2 * (d[:, 0].astype(int) + 1), "index": d[:, :2].astype(int),
            "frequency_hz": d[:, 2], "damping": d[:, 3], "stable": stable}


def _clusters(diagram, tol_freq, min_orders):
    st = np.flatnonzero(diagram["stable"])
    st = st[np.argsort(diagram["frequency_hz"][st])]
    f = diagram["frequency_hz"][st]
    cuts = np.flatnonzero(np.diff(f) > 2 * tol_freq * f[:-1]) + 1
    out = []
    for members in np.split(st, cuts):
        if members.size == 0:
            continue
        orders = np.unique(diagram["order"][members])
        if orders.size < min_orders:
            continue
        fm = diagram["frequency_hz"][members]
        med = float(np.median(fm))
        # representative: the highest-order member nearest the median
        top = members[diagram["order"][members] == orders.max()]
        rep = top[np.argmin(abs(diagram["frequency_hz"][top] - med))]
        out.append({"frequency_hz": med, "spread_hz": float(np.std(fm)),
                    "orders": int(orders.size), "rep": int(rep)})
    return out


def _choose(clusters, band, n_modes, near):
    where = f"band {band[0]:g}-{band[1]:g} Hz"
    if near is not None:
        chosen = []
        for fn in near:
            c = [c for c in clusters if abs(c["frequency_hz"] - fn) <= 0.1 * fn]
            if not c:
                raise ExtractionError(f"no stable pole within 10% of {fn:g} Hz "
                                      f"({0.9 * fn:.4g}-{1.1 * fn:.4g} Hz) in the {where}")
            chosen.append(min(c, key=lambda c: abs(c["frequency_hz"] - fn)))
        if len({id(c) for c in chosen}) < len(chosen):
            raise ExtractionError(f"two of the frequencies {list(near)} pick the same pole "
                                  f"in the {where}")
    elif n_modes is not None:
        if len(clusters) < n_modes:
            found = ", ".join(f"{c['frequency_hz']:.4g}" for c in clusters) or "none"
            raise ExtractionError(f"{n_modes} modes asked for, {len(clusters)} stable in the "
                                  f"{where} (found: {found} Hz); widen the band, raise "
                                  f"max_order or ask for fewer")
        chosen = sorted(clusters, key=lambda c: -c["orders"])[:n_modes]
    else:
        chosen = clusters
    if not chosen:
        raise ExtractionError(f"no stable pole in the {where}")
    return sorted(chosen, key=lambda c: c["frequency_hz"])


def _peaks(H, freq, band):
    """``[(f, ratio, row)]``: the lines where an FRF stands more than PEAK_RATIO times
    above its RMS over the band (a prominent local maximum), one per peak within 2%."""
    from scipy.signal import find_peaks

    k = np.flatnonzero((freq >= band[0]) & (freq <= band[1]))
    found = []
    for row, h in enumerate(abs(H[:, k])):
        rms = float(np.sqrt(np.mean(h**2)))
        at, _ = find_peaks(h, height=PEAK_RATIO * rms, prominence=rms)
        found += [(float(freq[k[i]]), float(h[i] / rms), row) for i in at]
    found.sort()
    peaks = []
    for p in found:
        if peaks and p[0] <= peaks[-1][0] * 1.02:
            if p[1] > peaks[-1][1]:
                peaks[-1] = p
            continue
        peaks.append(p)
    return peaks


def _shape_std(H, R, freq, fn, zeta):
    """A mode's shape noise from the FRFs, relative to its largest entry: their misfit per
    line near the mode (measured against rebuilt, within 3 half-power bandwidths) over
    the largest rebuilt response there, averaged over the lines of the half-power band
    (at least one).  The noise of the lines only: an error of the extraction's own (a
    pole a little off) is the model discrepancy's to take."""
    df = freq[1] - freq[0]
    k = (abs(freq - fn) <= max(3 * 2 * zeta * fn, 3 * df)) & np.isfinite(R[0])
    sigma = np.sqrt(np.mean(abs(H[:, k] - R[:, k]) ** 2))
    lines = max(1, int(np.sum(abs(freq - fn) <= zeta * fn)))
    return float(sigma / np.max(abs(R[:, k])) / np.sqrt(lines))


def _correlation(H, R, freq, fn, zeta):
    """Correlation of measured and rebuilt FRFs within 3 half-power bandwidths of a mode."""
    half = max(3 * 2 * zeta * fn, 3 * (freq[1] - freq[0]))
    k = (abs(freq - fn) <= half) & np.isfinite(R[0])
    a, b = H[:, k].ravel(), R[:, k].ravel()
    return float(abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real))


def extract(frfs, band=None, n_modes=None, *, near=None, max_order=40, tol_freq=0.01,
            tol_damping=0.3, max_damping=0.2, min_orders=4, min_correlation=0.9):
    """Modal data from FRFs by LSCF + automatic stabilization + LSFD; see the module text.

    Parameters
    ----------
    frfs : models.measured.frf.FRFs
    band : (f_lo, f_hi), Hz
        Where poles are sought and constants fitted.  Default: the whole axis.
    n_modes : int, optional
        Keep this many modes (the most persistent stable ones); default: every mode found.
    near : list of float, optional
        Approximate frequencies (Hz) of the wanted modes instead of ``n_modes``.
    max_order : int
        Highest LSCF model order / 2.
    min_correlation : float
        Measured vs rebuilt FRFs near each mode must correlate at least this well.
    """
    import sdypy.EMA as sdypy_ema

    freq, snapped = _grid(frfs.frequencies_hz, frfs.source)
    band = (float(freq[0]), float(freq[-1])) if band is None else tuple(map(float, band))
    where = f"band {band[0]:g}-{band[1]:g} Hz"
    if not (freq[0] <= band[0] < band[1] <= freq[-1]):
        raise ExtractionError(f"{frfs.source}: {where} must lie inside the FRFs' axis "
                              f"{freq[0]:g}-{freq[-1]:g} Hz")
    if band[0] <= 0.0 and freq.size > 1:
        # no mode has 0 Hz, and the accelerance's conversion divides by omega^2 there (the
        # 0 Hz line made every pole of the band non-finite): the band starts one line up
        band = (float(freq[freq > 0][0]), band[1])
    if n_modes is not None and (not isinstance(n_modes, int) or n_modes < 1):
        raise ExtractionError(f"n_modes must be a positive integer, got {n_modes!r}")
    # LSCF needs lines k df from 0 Hz.  sdypy pads the missing ones with
    # np.arange(0, f[0], df), which can make one line too many (2.0 / 0.05 in floating
    # point) and shifts every pole by df, silently: pad here, exactly.
    df = (freq[-1] - freq[0]) / (freq.size - 1)
    k0 = round(freq[0] / df)
    axis = np.concatenate([df * np.arange(k0), freq])
    H = np.hstack([np.zeros((frfs.H.shape[0], k0), complex), frfs.H])
    # sdypy cuts the data at `upper` by nearest line; pass the axis itself past the band
    upper = min(band[1] + 2 * df, freq[-1])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = sdypy_ema.Model(frf=H, freq=axis, lower=band[0], upper=upper,
                            pol_order_high=int(max_order), frf_form="accelerance")
        m.get_poles("lscf", show_progress=False)
    diagram = _diagram(m, band, max_damping, tol_freq, tol_damping)
    if not diagram["stable"].any():
        raise ExtractionError(f"{frfs.source}: no stable pole in the {where}")
    clusters = _clusters(diagram, tol_freq, min_orders)
    for c in clusters:
        c["pole"] = m.all_poles[diagram["index"][c["rep"], 0]][diagram["index"][c["rep"], 1]]
    aside = []
    if n_modes is None and near is None:
        # a peak of the FRFs that no pole of the whole band explains (a low mode beside
        # strong higher ones needs a higher order there) is sought on its own window
        for fp, ratio, row in _peaks(H[:, k0:], freq, band):
            if any(abs(c["frequency_hz"] / fp - 1) <= max(0.02, 3 * df / fp)
                   for c in clusters):
                continue
            window = (max(band[0], fp / PEAK_WINDOW), min(band[1], fp * PEAK_WINDOW))
            found = _window_clusters(H, axis, window, max_order, max_damping, tol_freq,
                                     tol_damping, min_orders, fp, df)
            if found is not None:
                clusters.append(found)
                continue
            aside.append({"frequency_hz": fp, "kind": "peak",
                          "reason": f"the FRF at node {int(frfs.nodes[row])} stands "
                                    f"{ratio:.3g} times above its RMS at {fp:.4g} Hz, but "
                                    f"no stable pole lies within 3% of it (LSCF on "
                                    f"{window[0]:.4g}-{window[1]:.4g} Hz too)"})
    chosen = _choose(clusters, band, n_modes, near)
    # LSFD on every mode of the band, so the modes kept are fitted beside their neighbours
    fit = sorted(clusters, key=lambda c: c["frequency_hz"])
    keep = [next(i for i, c in enumerate(fit) if c is k) for k in chosen]
    m.all_poles = [np.array([c["pole"] for c in fit])]
    m.pole_ind = np.array([(0, i) for i in range(len(fit))], dtype=int)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        R, A = m.get_constants(method="lsfd", f_lower=band[0], f_upper=band[1])
        R, A = _window_constants(m, fit, np.array(R), np.array(A))
        A = A[:, keep]
        normal = sdypy_ema.normal_modes.complex_to_normal_mode(A)
    poles = np.array([fit[i]["pole"] for i in keep])
    fn = abs(poles) / (2 * np.pi)
    zeta = -poles.real / abs(poles)
    # sdypy pads its axis with zero lines from 0 Hz and cuts it at `upper`: back to ours
    R = np.asarray(R)[:, np.asarray(m.freq) >= freq[0] - 1e-9 * freq[-1]]
    R = np.hstack([R, np.full((R.shape[0], freq.size - R.shape[1]), np.nan)])
    normal = np.asarray(normal, float).reshape(len(frfs.nodes), len(chosen))
    corr = np.array([_correlation(frfs.H, R, freq, f, z) for f, z in zip(fn, zeta,
                                                                          strict=True)])
    every = n_modes is None and near is None
    good = []
    for j, (f, z) in enumerate(zip(fn, zeta, strict=True)):
        why = _unfit(f, z, A[:, j], corr[j], band, max_damping, min_correlation)
        if why is None:
            good.append(j)
        elif every:  # every mode found was asked for: one that fails is set aside
            aside.append({"frequency_hz": float(f), "kind": "fit", "reason": why})
        else:
            raise ExtractionError(f"{frfs.source}: mode {j + 1} of the {where} "
                                  f"({f:.4g} Hz): {why}")
    if not good:
        raise ExtractionError(f"{frfs.source}: no mode of the {where} passes its checks ("
                              + "; ".join(f"{a['frequency_hz']:.4g} Hz: {a['reason']}"
                                          for a in aside) + ")")
    chosen = [chosen[j] for j in good]
    fn, zeta, normal, corr = fn[good], zeta[good], normal[:, good], corr[good]
    order = np.argsort(fn)
    spread = np.array([c["spread_hz"] for c in chosen])[order]
    # each frequency's standard deviation (DESIGN.md's frequency_std): its spread across
    # model orders, at least the rounding of a value read off lines df apart (df / sqrt 12)
    floor = df / np.sqrt(12.0)
    shape_std = np.array([_shape_std(frfs.H, R, freq, f, z) for f, z in
                          zip(fn[order], zeta[order], strict=True)])
    modal = ModalData(fn[order], normalize_shapes(normal[:, order]), frfs.positions,
                      zeta[order], source=f"modes of {frfs.source}",
                      frequency_std=np.maximum(spread, floor), shape_std=shape_std,
                      offsets=frfs.offsets)
    return Extraction(modal, spread,
                      np.array([c["orders"] for c in chosen])[order], corr[order], diagram,
                      R, frfs, band, snapped, tuple(aside))


def _window_constants(m, fit, R, A):
    """The constants of each mode found on its own window fitted again there (LSFD over
    the whole band weights the lines by their magnitude: a weak low mode is lost among
    strong higher ones), with the FRFs rebuilt over the window from that fit."""
    from sdypy.EMA.EMA import LSFD

    freq = np.asarray(m.freq)
    for idx, c in enumerate(fit):
        if "window" not in c:
            continue
        lo, hi = c["window"]
        near = [i for i, d in enumerate(fit) if lo <= d["frequency_hz"] <= hi]
        a, b = int(np.searchsorted(freq, lo)), int(np.searchsorted(freq, hi, "right"))
        Aw, Rw, _, _ = LSFD(np.array([fit[i]["pole"] for i in near]), np.asarray(m.frf),
                            freq, True, True, a, b, "accelerance")
        A[:, idx] = Aw[:, near.index(idx)]
        R[:, a:b] = Rw[:, a:b]
    return R, A


def _unfit(f, z, a, corr, band, max_damping, min_correlation):
    """Why an extracted mode cannot be one (a sentence), or None."""
    if not (np.isfinite(f) and band[0] <= f <= band[1] and f > 0):
        return f"frequency {f!r} Hz outside the band"
    if not 0 < z < max_damping:
        return f"damping ratio {z:.3g} not in (0, {max_damping})"
    if not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
        return "LSFD gave no modal constants"
    if corr < min_correlation:
        return (f"the rebuilt FRFs match the measured ones only to {corr:.2f} there (need "
                f"{min_correlation}); noise or a spurious pole")
    return None


def _window_clusters(H, axis, window, max_order, max_damping, tol_freq, tol_damping,
                     min_orders, fp, df):
    """The stable cluster nearest ``fp`` (within 3%) of LSCF on ``window`` alone, with its
    pole, or None."""
    import sdypy.EMA as sdypy_ema

    if window[1] - window[0] < 8 * df:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        w = sdypy_ema.Model(frf=H, freq=axis, lower=window[0],
                            upper=min(window[1] + 2 * df, axis[-1]),
                            pol_order_high=int(max_order), frf_form="accelerance")
        w.get_poles("lscf", show_progress=False)
    diagram = _diagram(w, window, max_damping, tol_freq, tol_damping)
    if not diagram["stable"].any():
        return None
    near = [c for c in _clusters(diagram, tol_freq, min_orders)
            if abs(c["frequency_hz"] / fp - 1) <= 0.03]
    if not near:
        return None
    c = min(near, key=lambda c: abs(c["frequency_hz"] - fp))
    j, i = diagram["index"][c["rep"]]
    c["pole"], c["window"] = w.all_poles[j][i], window
    return c


def extract_modes(frfs, band=None, n_modes=None, **options):
    """:class:`ModalData` (frequencies, real normal mode shapes, damping) from FRFs.

    The frequency uncertainties and the stabilization diagram are in :func:`extract`.
    """
    return extract(frfs, band, n_modes, **options).modal
