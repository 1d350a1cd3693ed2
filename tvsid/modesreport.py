"""``tvsid modes``: extracted modes as text and pictures (stabilization chart, FRF fit,
mode shapes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["format_extraction", "plot_extraction"]


def format_extraction(e):
    m = e.modal
    out = [f"FRFs: {e.frfs!r}",
           f"converted to accelerance from: {', '.join(e.frfs.converted_from)}",
           f"band {e.band[0]:g}-{e.band[1]:g} Hz; {m.n_modes} modes"]
    if e.axis is not None:
        out.append(f"frequency axis snapped to lines k x {e.axis['spacing_hz']:.9g} Hz "
                   f"(held to the file's precision; moved up to "
                   f"{e.axis['max_shift_hz']:.2g} Hz)")
    out += ["",
           f"{'mode':>4} {'f (Hz)':>11} {'+- (Hz)':>9} {'zeta (%)':>9} {'stable at':>10} "
           f"{'FRF fit':>8}"]
    for j in range(m.n_modes):
        out.append(f"{j + 1:>4} {m.frequencies_hz[j]:>11.4f} {e.uncertainty_hz[j]:>9.4f} "
                   f"{100 * m.damping_ratios[j]:>9.3f} {e.stable_orders[j]:>4} orders "
                   f"{e.correlation[j]:>8.4f}")
    if e.set_aside:
        out += ["", "set aside (not passed on as modes):"]
        out += [f"  {a['frequency_hz']:.4f} Hz: {a['reason']}" for a in e.set_aside]
    return "\n".join(out)


def plot_extraction(e, folder):
    """Write stabilization.png, frf_fit.png and mode_shapes.png into ``folder``."""
    from .figures import new_figure, save_figure

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    f, H, R = e.frfs.frequencies_hz, e.frfs.H, e.reconstructed
    band = (f >= e.band[0]) & (f <= e.band[1])
    m, d = e.modal, e.diagram

    fig = new_figure(figsize=(8, 4.5))
    ax = fig.subplots()
    ax2 = ax.twinx()
    ax2.semilogy(f[band], np.sqrt(np.mean(abs(H[:, band]) ** 2, axis=0)), color="0.7", lw=0.8)
    ax2.set_ylabel("rms accelerance (m/s$^2$/N)")
    ax.plot(d["frequency_hz"][~d["stable"]], d["order"][~d["stable"]], "x", color="0.6",
            ms=3, label="physical pole")
    ax.plot(d["frequency_hz"][d["stable"]], d["order"][d["stable"]], "o", mfc="none",
            color="tab:blue", ms=4, label="stable pole")
    for j, fn in enumerate(m.frequencies_hz):
        ax.axvline(fn, color="crimson", lw=0.8, ls="--", label="chosen" if j == 0 else None)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("LSCF model order")
    ax.set_xlim(*e.band)
    ax.set_zorder(ax2.get_zorder() + 1)
    ax.patch.set_visible(False)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("stabilization chart")
    fig.tight_layout()
    save_figure(fig, folder / "stabilization.png", dpi=110)

    rows = e.frfs.driving_point
    rows = [rows if rows is not None else int(np.argmax(abs(H).sum(axis=1))),
            len(e.frfs.nodes) // 2]
    fig = new_figure(figsize=(8, 5.5))
    axes = fig.subplots(2, 1, sharex=True)
    for r in dict.fromkeys(rows):
        lab = f"node {e.frfs.nodes[r]} (x = {e.frfs.positions[r]:.3g} m)"
        axes[0].semilogy(f[band], abs(H[r, band]), lw=0.8, label=f"measured, {lab}")
        axes[0].semilogy(f[band], abs(R[r, band]), "--", lw=0.8, label=f"synthesised, {lab}")
        axes[1].plot(f[band], np.degrees(np.unwrap(np.angle(H[r, band]))), lw=0.8)
        axes[1].plot(f[band], np.degrees(np.unwrap(np.angle(R[r, band]))), "--", lw=0.8)
    axes[0].set_ylabel("|A| (m/s$^2$/N)")
    axes[0].legend(fontsize=7)
    axes[1].set_ylabel("phase, unwrapped (deg)")
    axes[1].set_xlabel("frequency (Hz)")
    fig.tight_layout()
    save_figure(fig, folder / "frf_fit.png", dpi=110)

    fig = new_figure(figsize=(8, 4))
    ax = fig.subplots()
    for j in range(m.n_modes):
        ax.plot(m.positions, m.shapes[:, j], "o-", ms=3,
                label=f"{m.frequencies_hz[j]:.4g} Hz, zeta {100 * m.damping_ratios[j]:.2f}%")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("x along the beam (m)")
    ax.set_ylabel("normal mode (largest = 1)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, folder / "mode_shapes.png", dpi=110)
    return folder
