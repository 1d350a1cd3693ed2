"""Only a beam's in-plane bending modes reach a bending model: the others are set aside.

Extracted modes include what the bending model cannot hold -- torsion, lateral bending,
the rig, a spurious pole beside a mode.  :func:`set_aside` keeps the modes a bending mode
of the nominal can be, and gives every other one with its reason, by three tests:

1. **Off the centreline** (when the sensors' offsets ``y`` across the width are known): a
   mode whose off-centreline sensors move ``OFF_CENTRE_RATIO`` times more than the largest
   motion on the centreline twists the section (torsion: u_z = theta y), which no bending
   mode does (a bending mode moves a section's points alike).
2. **No bending shape**: a mode whose shape no bending mode of the nominal in the band
   explains -- its MAC below ``MIN_MAC`` with the nominal mode it matches best on shape and
   frequency together (the pairing's cost, :func:`models.modal.pair_modes`).  A bending
   mode of the changed beams the diagnosis considers keeps a MAC above 0.8 with its
   nominal mode; a torsional mode seen at the centreline is noise and coupling there.
3. **Outside the bending sequence**: two modes within ``TWIN_RATIO`` in frequency whose
   best-matching nominal mode (on shape and frequency, the pairing's cost) is the same --
   a beam's bending modes are far apart, so one of them is not a bending mode (a noise
   pole that borrows a mode's shape, a rig mode): the one that matches worse is set aside.
"""

from __future__ import annotations

import numpy as np

from ..modal import PAIRING_FREQUENCY_WEIGHT, ModalDataError, mac

__all__ = ["MIN_MAC", "OFF_CENTRE_RATIO", "TWIN_RATIO", "set_aside"]

OFF_CENTRE_RATIO = 3.0
MIN_MAC = 0.5
TWIN_RATIO = 1.25


def set_aside(measured, nominal=None, *, offsets=None):
    """``(kept, aside)``: the ModalData of the modes a bending model can hold, and a list of
    ``{"mode", "frequency_hz", "kind", "reason"}`` for each one set aside (``mode``: its
    1-based number in ``measured``; see the module text).

    ``nominal``: the nominal's ModalData at the measured sensors, its bending modes over
    (at least) the measured band, or None for the first test alone; ``offsets``: each
    sensor's y across the width (m), 0 on the centreline (default ``measured.offsets``,
    from the file).  Without shapes nothing can be told and every mode is kept.  A
    ModalDataError, naming the reasons, when every mode is set aside.
    """
    if measured.shapes is None:
        return measured, []
    f, phi = measured.frequencies_hz, measured.shapes
    aside = {}
    if offsets is None:
        offsets = measured.offsets
    if offsets is not None:
        y = np.asarray(offsets, dtype=float)
        off, on = abs(y) > 1e-6, abs(y) <= 1e-6
        if off.any() and on.sum() >= 2:
            for j in range(f.size):
                ratio = np.max(abs(phi[off, j])) / max(np.max(abs(phi[on, j])), 1e-12)
                if ratio > OFF_CENTRE_RATIO:
                    where = ", ".join(f"{1e3 * v:+.3g} mm" for v in y[off])
                    aside[j] = ("torsion", f"the sensors off the centreline (y = {where}) "
                                f"move {ratio:.3g} times more than those on it: the section "
                                f"twists (torsion), which no bending mode does")
    if nominal is not None and nominal.shapes is not None:
        m = mac(phi, nominal.shapes)
        cost = 1.0 - m + PAIRING_FREQUENCY_WEIGHT * np.log(
            f[:, None] / nominal.frequencies_hz[None, :]) ** 2
        best = np.argmin(cost, axis=1)
        for j in range(f.size):
            k = int(best[j])
            if j not in aside and m[j, k] < MIN_MAC:
                aside[j] = ("shape", f"no bending mode of the nominal explains its shape "
                            f"(MAC {m[j, k]:.2f} with its mode {k + 1} at "
                            f"{nominal.frequencies_hz[k]:.4g} Hz, the nearest on shape and "
                            f"frequency; at least {MIN_MAC} is needed)")
        kept = [j for j in range(f.size) if j not in aside]
        for a, b in zip(kept[:-1], kept[1:], strict=True):
            if best[a] == best[b] and f[b] / f[a] < TWIN_RATIO and a not in aside:
                worse, other = (a, b) if cost[a, best[a]] > cost[b, best[b]] else (b, a)
                k = int(best[a])
                aside[worse] = ("sequence", f"a second mode beside {f[other]:.4g} Hz with "
                                f"the shape of the nominal's mode {k + 1} (MAC "
                                f"{m[worse, k]:.2f} against {m[other, k]:.2f}): outside the "
                                f"bending sequence, which holds one mode there")
    keep = [j for j in range(f.size) if j not in aside]
    out = [{"mode": j + 1, "frequency_hz": float(f[j]), "kind": kind, "reason": reason}
           for j, (kind, reason) in sorted(aside.items())]
    if not keep:
        raise ModalDataError(f"{measured.source}: no mode is left: every one is set aside ("
                             + "; ".join(a["reason"] for a in out) + ")")
    return (measured if len(keep) == f.size else measured.select(keep)), out
