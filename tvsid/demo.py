"""``tvsid demo``: the paper's time-varying scenario end to end, with no input.

The aluminum beam of Fig. 8 changes configuration over time; each epoch's "measurement"
is generated independently of the models that are searched: the exact transfer-matrix
solution of the true structure at the six sensors, with noise.  The tracker keeps its
model while J stays under the threshold, searches the discrimination net when it does
not, estimates added masses by the paper's heuristics and identifies the matrices.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from models.beam import Beam
from models.modal import corrupt
from models.space import PAPER_BEAM, SENSOR_FRACTIONS
from models.transfer import transfer_modal_data

from .tracker import Tracker

__all__ = ["SCENARIO", "format_demo", "run_demo", "scenario_measurements"]

log = logging.getLogger(__name__)

L = PAPER_BEAM["length"]
_BEAM = Beam(**PAPER_BEAM)
# (label, true structure, model of R that matches it or None when outside R)
SCENARIO = (
    ("cantilever", _BEAM, "cantilever"),
    ("tip mass 0.1 kg bolted on", _BEAM.with_mass(L, 0.1), "cantilever_tip_mass"),
    ("supported, 0.1 kg at mid-span", _BEAM.with_ends("pinned", "pinned").with_mass(L / 2, 0.1),
     "supported_added_mass"),
    ("supported, mass moved to 0.3 L", _BEAM.with_ends("pinned", "pinned").with_mass(0.3 * L, 0.1),
     "supported_added_mass"),
    ("mass off, root clamped", _BEAM.with_ends("clamped", "pinned"), "clamped_supported"),
    ("ClSpring: tip on a 100 N/m spring", _BEAM.with_spring(L, translational=100.0), None),
)
EPOCHS_PER_STATE = 2
NOISE_PERCENT = 5.0


def scenario_measurements(seed=0, noise_percent=NOISE_PERCENT, per_state=EPOCHS_PER_STATE):
    """(time s, label, truth beam, expected model, ModalData) per epoch, seeded."""
    x = np.asarray(SENSOR_FRACTIONS) * L
    out, epoch = [], 0
    for label, truth, expected in SCENARIO:
        exact = transfer_modal_data(truth, 5, x, source=f"{label} (transfer matrices)")
        for _ in range(per_state):
            out.append((60.0 * epoch, label, truth, expected,
                        corrupt(exact, noise_percent, seed=seed + epoch)))
            epoch += 1
    return out


def run_demo(*, plots=None, seed=0, journal=None):
    """Run the scenario; returns the timeline (list of epoch records) and the plot files."""
    tracker = Tracker("beam", journal=journal, noise_freq=NOISE_PERCENT / 100,
                      noise_shape=NOISE_PERCENT / 100)
    timeline = []
    for t, label, truth, expected, measured in scenario_measurements(seed):
        rec = tracker.step(measured, time_s=t, truth=truth)
        rec["truth"] = label
        rec["expected_model"] = expected
        timeline.append(rec)
        log.info("epoch %d: %s -> %s", rec["epoch"], label, rec["model"])
    files = plot_timeline(timeline, plots) if plots is not None else []
    return {"timeline": timeline, "plots": [str(f) for f in files],
            "noise_percent": NOISE_PERCENT}


def plot_timeline(timeline, folder):
    """J per epoch (searched or kept) and EF per epoch, as PNG files in ``folder``."""
    from .figures import new_figure, save_figure

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    epochs = [r["epoch"] for r in timeline]
    fig = new_figure(figsize=(9, 6))
    (ax1, ax2) = fig.subplots(2, 1, sharex=True)
    for r in timeline:
        ax1.semilogy(r["epoch"], r["J"], "o" if r["searched"] else "s",
                     color="crimson" if r["searched"] else "seagreen")
    ax1.axhline(0.2, color="0.5", ls="--", lw=1)
    ax1.set_ylabel("J (eq. 29)")
    ax1.set_title("red: searched the net, green: current model kept; dashed: threshold")
    ax2.bar(epochs, [max(r["EF"], 1e-6) for r in timeline], color="steelblue")
    ax2.set_yscale("log")
    ax2.set_ylabel("EF (eq. 62)")
    ax2.set_xlabel("epoch")
    ax2.set_xticks(epochs, [f"{r['epoch']}: {r['model'].replace('_', ' ')}" for r in timeline],
                   fontsize=7, rotation=35, ha="right")
    fig.tight_layout()
    path = folder / "timeline.png"
    save_figure(fig, path, dpi=120)
    return [path]


def format_demo(result):
    out = ["tvsid demo: the paper's beam changing over time (Fig. 7 space, exact transfer-matrix",
           f"responses with {result['noise_percent']:g}% noise, a new measurement every epoch)", "",
           f"{'ep':>2} {'true configuration':<34} {'identified model':<22} {'J':>7} {'C':>2} "
           f"{'search':>6} {'f err':>6} {'EF':>9} {'s':>5}"]
    for r in result["timeline"]:
        name = r["model"] + ("" if r["exact"] else " *")
        if r.get("gap") and r["gap"]["effect"] not in ("none", "unexplained"):
            name += " +" + r["gap"]["effect"].split("_")[0]
        out.append(f"{r['epoch']:>2} {r['truth']:<34} {name:<22} {r['J']:>7.4f} "
                   f"{r['evaluations']:>2} {'yes' if r['searched'] else 'kept':>6} "
                   f"{100 * r['frequency_error']:>5.1f}% {r['EF']:>9.3g} {r['seconds']:>5.2f}")
    out += ["", "* best, not exact: the structure lies outside the model space (J above the "
            "threshold);", "  '+support': the gap diagnosis grew it by a support spring, "
            "used as the a priori model", "f err: the identified matrices' largest frequency "
            "error against the truth (read this); EF: eq. (62), the paper's measure, ruled "
            "by the tiniest matrix entries"]
    for r in result["timeline"]:
        g = r.get("gap")
        if g and g["effect"] not in ("none", "unexplained"):
            vals = ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                             for k, v in g["parameters"].items())
            out.append(f"  epoch {r['epoch']}: {g['effect']} ({vals}); held-out gap shrank "
                       f"{100 * g['shrink_heldout']:.0f}%")
    if result["plots"]:
        out.append("plots: " + ", ".join(result["plots"]))
    return "\n".join(out)
