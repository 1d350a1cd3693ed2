"""``tvsid gap`` and ``tvsid gap-bench``: the diagnosis as text, JSON and pictures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["format_bench", "format_calibration", "format_diagnosis", "plot_diagnosis"]


def format_calibration(c):
    """``tvsid calibrate``'s text: the parameters the reference fixed, and the test."""
    c = c.to_dict() if hasattr(c, "to_dict") else c
    verdict = "passes" if c["passes"] else "fails"
    test = "" if c["testable"] else f" (p is no test: {c['untestable_reason']})"
    out = [f"calibrated on {c['source']}: {c['chosen']}, chi2 = {c['chi2']:.3g} on "
           f"{c['dof']} dof, p = {c['p_value']:.2g}: it {verdict} at the noise{test}"]
    for k, v in c["parameters"].items():
        std = c["uncertainty"].get(k)
        out.append(f"  {k}: {v:.5g}" + ("" if std is None else f" ± {std:.2g}"))
    if c["equivalent"]:
        out.append("  the data cannot tell it from: " + ", ".join(c["equivalent"]))
    if c.get("sha256"):
        out.append(f"  reference file SHA-256 {c['sha256']}")
    from .identifyreport import format_noise

    out.append(format_noise(c["noise"]))
    return "\n".join(out)


def format_diagnosis(d):
    out = []
    if d.calibration is not None:
        pairs = ", ".join(f"{p['mode']}<-{p['reference_mode']}" for p in d.reference["pairs"])
        out += [format_calibration(d.calibration),
                f"the change is read on the shifts from the reference (mode <- reference "
                f"mode: {pairs})", ""]
    if d.set_aside:
        out += ["set aside (not bending modes of the beam):"]
        out += [f"  {a['frequency_hz']:.4f} Hz: {a['reason']}" for a in d.set_aside] + [""]
    out += [f"nominal: {d.nominal}",
           f"modes: train {d.modes_used['train']}, held out {d.modes_used['heldout']}",
           f"gap before (noise units): train {d.gap_before['train']:.2f}, held out "
           + ("-" if d.gap_before["heldout"] is None else f"{d.gap_before['heldout']:.2f}"),
           "",
           f"{'mode':>4} {'freq error':>10} {'MAC':>7} {'after: freq error':>18} {'MAC':>7}"]
    after = {t[0] + 1: t for t in d.per_mode_after}
    for p in d.where["per_mode"]:
        mac = "-" if p["mac"] is None else f"{p['mac']:.4f}"
        a = after.get(p["mode"])
        a_f = "-" if a is None else f"{100 * a[1]:.3f}%"
        a_m = "-" if a is None or a[2] is None else f"{a[2]:.4f}"
        out.append(f"{p['mode']:>4} {100 * p['freq_error']:>9.3f}% {mac:>7} {a_f:>18} {a_m:>7}")
    if d.where.get("aliased"):
        out.append("warning: at these sensors the nominal's modes "
                   + ", ".join(f"{j} and {k}" for j, k in d.where["aliased"])
                   + " look alike (MAC > 0.9): they are paired by frequency")
    pos = d.where.get("position")
    if pos:
        out.append(f"residual forces peak at x = {pos['x']:.3f} m (+-{pos['uncertainty']:.3f})")
    if d.strain_energy is not None:
        xm, change = d.strain_energy
        out.append(f"largest modal strain energy gain in the element at x = "
                   f"{xm[int(np.argmax(change))]:.3f} m")
    out += ["", summary(d)]
    if d.noise:
        from .identifyreport import format_noise

        out.append(format_noise(d.noise))
    for k, v in d.parameters.items():
        std = d.uncertainty.get(k) if isinstance(v, float) else None
        out.append(f"  {k}: {v:.5g}" + ("" if std is None else f" ± {std:.2g}")
                   if isinstance(v, float) else f"  {k}: {v}")
    if d.location_interval:
        lo, hi = d.location_interval
        out.append(f"  location interval (2 standard errors): {lo:.4g}-{hi:.4g} m")
    for x in d.location_alternatives:
        out.append(f"  or at the mirrored {x:.4g} m: the data cannot tell the two apart")
    if d.at_bound:
        out.append("  the fit ends on a bound of the effect's physical range: read it as a "
                   "limit, not a value")
    if d.equivalent:
        out.append("  the data cannot tell it from: " + ", ".join(
            f"{e} (P = {d.probabilities.get(e, 0):.2f})" for e in d.equivalent))
    if d.gap_after["heldout"] is not None and d.shrink_heldout is not None:
        out.append(f"gap after: train {d.gap_after['train']:.2f}, held out "
                   f"{d.gap_after['heldout']:.2f}; held-out shrink "
                   f"{100 * d.shrink_heldout:.1f}%")
    if d.ranking:
        out += ["", f"{'candidate':<44} {'P':>6} {'p-value':>8} {'held-out gap':>12}"]
        for r in d.ranking:
            h = "-" if r["heldout_after"] is None else f"{r['heldout_after']:.2f}"
            out.append(f"  {r['effect']:<42} {r['probability']:>6.3f} {r['p_value']:>8.2g} "
                       f"{h:>12}")
    return "\n".join(out)


def summary(d):
    """What the diagnosis found, in one sentence that never contradicts itself."""
    few = " (fewer than three modes: nothing held out, the evidence alone decides)" \
        if d.evidence_only else ""
    if not d.testable:  # the p-value printed is no test: say why
        few += f" (p is no test: {d.untestable_reason})"
    if d.effect == "none":
        return (f"gap: none -- the nominal model fits the data within their noise "
                f"(p = {d.p_value:.2g}){few}")
    if d.effect == "unexplained":
        return ("gap: unexplained -- no effect of the library, single or paired, fits the "
                f"data within their noise{few}")
    where = "" if d.location is None else f" at {d.location:.4g} m"
    prob = d.probabilities.get(d.effect) or max(
        (v for k, v in d.probabilities.items() if k.split("@")[0] == d.effect), default=0.0)
    shrink = ("" if d.shrink_heldout is None else
              f"; the held-out gap shrinks {100 * d.shrink_heldout:.0f}%")
    return (f"gap: {d.effect}{where} (P = {prob:.2f}, p = {d.p_value:.2g}) -- the nominal "
            f"model lacks it{shrink}{few}")


def plot_diagnosis(d, folder):
    """Per-mode error before/after, the localization along the beam (with few modes, the
    located candidates' location likelihoods), the ranking."""
    from .figures import new_figure, save_figure

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fig = new_figure(figsize=(13, 3.6))
    axes = fig.subplots(1, 3)
    modes = [p["mode"] for p in d.where["per_mode"]]
    before = [100 * abs(p["freq_error"]) for p in d.where["per_mode"]]
    after = [100 * abs(t[1]) for t in d.per_mode_after] or before
    axes[0].bar(np.array(modes) - 0.2, before, 0.4, label="nominal")
    axes[0].bar(np.array(modes[:len(after)]) + 0.2, after, 0.4, label=f"with {d.effect}")
    axes[0].set_xlabel("mode")
    axes[0].set_ylabel("|frequency error| (%)")
    axes[0].set_yscale("log")
    axes[0].legend(fontsize=7)
    pos = d.where.get("position")
    if d.profile is not None:
        axes[1].plot(d.profile[0], d.profile[1], "k-", lw=1, label="residual forces")
    if d.strain_energy is not None:
        xm, change = d.strain_energy
        scale = max(np.abs(change).max(), 1e-300)
        axes[1].plot(xm, change / scale, "b:", lw=1, label="strain energy change (scaled)")
    if pos:
        axes[1].axvspan(pos["x"] - pos["uncertainty"], pos["x"] + pos["uncertainty"],
                        color="orange", alpha=0.3, label="residual-force estimate")
    if d.location is not None:
        axes[1].axvline(d.location, color="crimson", label=f"{d.effect} (fitted)")
    if d.location_likelihood:  # few modes: where each located candidate could be
        twin = axes[1].twinx()
        for name, points in d.location_likelihood.items():
            xl, rel = np.asarray(points).T
            twin.plot(xl, rel, "--", lw=1, label=f"{name}: location likelihood")
        twin.set_ylim(0, 1.05)
        twin.set_ylabel("relative likelihood")
        twin.legend(fontsize=7, loc="lower right")
    axes[1].set_xlim(0, d.length)
    axes[1].set_xlabel("x (m)")
    axes[1].set_yticks([])
    axes[1].legend(fontsize=7)
    axes[1].set_title("where")
    names = [r["effect"] for r in d.ranking][::-1]
    if d.evidence_only:  # nothing held out: the evidence decides, so its probabilities
        axes[2].barh(names, [r["probability"] for r in d.ranking][::-1])
        axes[2].set_xlabel("probability (nothing held out)")
    else:
        axes[2].barh(names, [r["heldout_after"] for r in d.ranking][::-1])
        axes[2].axvline(d.gap_before["heldout"], color="0.4", ls="--", label="nominal")
        axes[2].set_xscale("log")
        axes[2].set_xlabel("held-out gap after (noise units)")
        axes[2].legend(fontsize=7)
    axes[2].tick_params(axis="y", labelsize=7)
    fig.tight_layout()
    path = folder / "gap.png"
    save_figure(fig, path, dpi=120)
    return path


def format_bench(result):
    labels = list(result["confusion"])
    short = {k: k.replace("_", " ")[:11] for k in labels}
    out = [f"gap-bench: {result['cases']} blind cases; correct attributions "
           f"{100 * result['accuracy']:.1f}%", "",
           "confusion (rows: withheld truth, columns: diagnosis)",
           " " * 24 + " ".join(f"{short[k]:>11}" for k in labels)]
    for t in labels:
        row = result["confusion"][t]
        if sum(row.values()) == 0:
            continue
        out.append(f"{t:<24}" + " ".join(f"{row[p]:>11}" for p in labels))
    le = result["localization_error_median"]
    out += ["", "localization error (fraction of L): median "
            + ("-" if le is None else f"{le:.4f}") + ", max "
            + ("-" if le is None else f"{result['localization_error_max']:.4f}"),
            "median held-out shrink: " + ("-" if result["median_shrink_heldout"] is None
                                          else f"{100 * result['median_shrink_heldout']:.1f}%")
            + f" (over the {result['shrink_cases']} cases with a held-out gap above noise)"]
    return "\n".join(out)
