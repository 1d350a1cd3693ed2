"""``tvsid demo``: the paper's time-varying scenario end to end, with no input.

The aluminum beam of Fig. 8 changes configuration over time; each epoch's "measurement"
is generated independently of the models that are searched: the exact transfer-matrix
solution of the true structure at the six sensors, with noise.  The tracker keeps its
model while its best fit passes the chi-square test at the stated noise and no neighbour
in the net is more probable, searches the discrimination net when not, fits added masses
(seeded by the paper's heuristics) and identifies the matrices.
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
    ("tip mass 0.12 kg bolted on", _BEAM.with_mass(L, 0.12), "cantilever_tip_mass"),
    ("supported, 0.1 kg at mid-span", _BEAM.with_ends("pinned", "pinned").with_mass(L / 2, 0.1),
     "supported_added_mass"),
    ("supported, mass moved to 0.3 L", _BEAM.with_ends("pinned", "pinned").with_mass(0.3 * L, 0.1),
     "supported_added_mass"),
    ("mass off, root clamped", _BEAM.with_ends("clamped", "pinned"), "clamped_supported"),
    ("ClSpring: tip on a 100 N/m spring", _BEAM.with_spring(L, translational=100.0), None),
)
EPOCHS_PER_STATE = 2
NOISE_PERCENT = 5.0
NOISE_STD = NOISE_PERCENT / 100 / np.sqrt(3)  # of corrupt's uniform noise on +-5%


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
    # the paper's noise is uniform on +-5%: a standard deviation of 5% / sqrt(3), stated
    tracker = Tracker("beam", journal=journal, noise_freq=NOISE_STD, noise_shape=NOISE_STD)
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
        p = max(r["p_value"], 1e-300)
        ax1.semilogy(r["epoch"], p, "o" if r["searched"] else "s",
                     color="crimson" if r["searched"] else "seagreen")
        ax1.annotate(f"P={r['probabilities'][r['model']]:.2f}", (r["epoch"], p), fontsize=7,
                     textcoords="offset points", xytext=(4, 4))
    ax1.axhline(0.01, color="0.5", ls="--", lw=1)
    ax1.set_ylim(top=3)
    ax1.set_ylabel("p-value of the model's fit")
    ax1.set_title("red: searched the net, green: current model kept; dashed: alpha = 0.01; "
                  "P: the model's probability", fontsize=9)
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
           f"{'ep':>2} {'true configuration':<34} {'identified model':<22} {'P':>5} "
           f"{'p-value':>7} {'C':>2} {'search':>6} {'f err':>6} {'EF':>9} {'s':>5}"]
    for r in result["timeline"]:
        name = r["model"] + ("" if r["exact"] else " *")
        if r.get("gap") and r["gap"]["effect"] not in ("none", "unexplained"):
            name += " +" + r["gap"]["effect"].split("_")[0]
        prob = r["probabilities"][r["model"]]
        out.append(f"{r['epoch']:>2} {r['truth']:<34} {name:<22} {prob:>5.2f} "
                   f"{r['p_value']:>7.2g} "
                   f"{r['evaluations']:>2} {'yes' if r['searched'] else 'kept':>6} "
                   f"{100 * r['frequency_error']:>5.1f}% {r['EF']:>9.3g} {r['seconds']:>5.2f}")
    out += ["", "P: the model's probability over the models weighed (BIC); p-value: its "
            "chi-square fit at the stated noise",
            f"  (standard deviation {100 * NOISE_STD:.2f}%, of the uniform +-"
            f"{result['noise_percent']:g}%); C: models evaluated (a kept model is weighed "
            "against its neighbours in the net)",
            "* best, not exact: the structure lies outside the model space (its fit fails at "
            "alpha = 0.01);", "  '+support': the gap diagnosis grew it by a support spring, "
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
