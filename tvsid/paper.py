"""Reproductions of the paper's tables and figures (``tvsid paper ...``)."""

import numpy as np

from models.modal import corrupt
from models.space import FIG8, SENSOR_FRACTIONS, beam_space

__all__ = ["fig8", "format_fig8", "format_search", "search_runs"]


def fig8():
    """Fig. 8: first frequencies of the three families and the first cantilever mode, as
    computed here beside the paper's printed numbers."""
    kb = beam_space()
    rows = []
    for name in ("cantilever", "supported", "clamped_supported"):
        f1 = float(kb[name].get("response").frequencies_hz[0])
        rows.append({"model": name, "paper_hz": FIG8[name], "computed_hz": f1,
                     "relative_difference": f1 / FIG8[name] - 1})
    shape = kb["cantilever"].get("response").shapes[:, 0]
    return {
        "frequencies": rows,
        "cantilever_mode_1": [{"x_over_L": x, "paper": p, "computed": float(c)}
                              for x, p, c in zip(SENSOR_FRACTIONS, FIG8["cantilever_shape"],
                                                 shape, strict=True)],
        "beam": "aluminum, L = 47.25 in, b = 0.75 in, h = 0.1875 in; E = 69 GPa, "
                "rho = 2710 kg/m^3 (handbook values; the paper gives none)",
    }


def format_fig8(result):
    out = ["Fig. 8: the paper's beam (" + result["beam"] + ")", "",
           f"{'model':<20} {'paper Hz':>9} {'tvsid Hz':>9} {'diff':>7}"]
    for r in result["frequencies"]:
        out.append(f"{r['model']:<20} {r['paper_hz']:>9.4f} {r['computed_hz']:>9.4f} "
                   f"{100 * r['relative_difference']:>6.2f}%")
    out += ["", "first cantilever mode", f"{'x/L':>7} {'paper':>7} {'tvsid':>7}"]
    for r in result["cantilever_mode_1"]:
        out.append(f"{r['x_over_L']:>7.4f} {r['paper']:>7.4f} {r['computed']:>7.4f}")
    return "\n".join(out)


PAPER_MODELS = ("cantilever", "cantilever_tip_mass", "supported", "supported_added_mass",
                "clamped_supported")
OUTSIDE = "clamped_spring_supported"


def search_runs(trials=100, noise_percent=10.0, seed=0, strategies=None):
    """Fig. 8's runs: each model's measured response (exact transfer-matrix solution, not
    the models' own closed forms or FE) corrupted with ``noise_percent`` noise, ``trials``
    seeded trials each, identified by each strategy; ClSpring (outside R) too.

    Returns rows per (true structure, strategy): correct fraction, evaluations C (min,
    mean, max), J (median, max), the models returned and how often ``exact`` was met.
    """
    from models.transfer import transfer_modal_data
    from search.net import discrimination_net
    from search.objectives import modal_objective

    from .identify import DEFAULT_THRESHOLD, STRATEGIES

    strategies = strategies or list(STRATEGIES)
    kb = beam_space()
    root = kb["structure"]
    net = discrimination_net(kb, [tuple(p) for p in root.get("net_parameters")],
                             root="structure")
    x = np.asarray(SENSOR_FRACTIONS) * root.get("length")
    rows = []
    for truth in (*PAPER_MODELS, OUTSIDE):
        exact = transfer_modal_data(kb[truth].get("beam"), root.get("n_modes"), x,
                                    source=f"{truth} (transfer matrices)")
        measured = [corrupt(exact, noise_percent, seed=seed + t) for t in range(trials)]
        for name in strategies:
            runs = [STRATEGIES[name](net, modal_objective(m), threshold=DEFAULT_THRESHOLD)
                    for m in measured]
            got = {}
            for r in runs:
                got[r.name] = got.get(r.name, 0) + 1
            C = [r.evaluations for r in runs]
            J = [r.J for r in runs]
            rows.append({"structure": truth, "in_space": truth != OUTSIDE, "strategy": name,
                         "trials": trials, "correct": sum(r.name == truth for r in runs) / trials,
                         "returned": got, "exact_met": sum(r.exact for r in runs) / trials,
                         "C_min": min(C), "C_mean": float(np.mean(C)), "C_max": max(C),
                         "J_median": float(np.median(J)), "J_max": float(np.max(J))})
    return {"noise_percent": noise_percent, "trials": trials, "seed": seed,
            "threshold": DEFAULT_THRESHOLD, "models_in_space": len(PAPER_MODELS), "rows": rows}


def format_search(result):
    out = [f"Fig. 8 runs: {result['trials']} trials per structure, {result['noise_percent']:g}% "
           f"noise on exact (transfer-matrix) responses; threshold J <= {result['threshold']}",
           f"N = {result['models_in_space']} models in R; ClSpring lies outside it", "",
           f"{'structure':<26} {'strategy':<11} {'correct':>7} {'exact':>6} {'C':>11} "
           f"{'J med':>7}  returned"]
    for r in result["rows"]:
        c = f"{r['C_min']}-{r['C_max']} ({r['C_mean']:.1f})"
        ret = ", ".join(f"{k} {v}" for k, v in sorted(r["returned"].items(),
                                                     key=lambda kv: -kv[1]))
        out.append(f"{r['structure']:<26} {r['strategy']:<11} {100 * r['correct']:>6.0f}% "
                   f"{100 * r['exact_met']:>5.0f}% {c:>11} {r['J_median']:>7.3f}  {ret}")
    return "\n".join(out)


FIG10_STRUCTURES = ("cantilever_tip_mass", "supported", "clamped_supported", OUTSIDE)


def fig10(trials=10, noise_percent=10.0, seed=0):
    """Fig. 10: EF (eq. 62, M and K) with model ID + parameter ID against parameter ID
    alone from the a priori plain cantilever, on identical inputs: each true structure's
    exact (transfer-matrix) response with ``noise_percent`` noise, ``trials`` seeds.
    Returns the mean and median EF of both per structure."""
    from models.transfer import transfer_modal_data

    from .pipeline import identify, parameter_only

    kb = beam_space()
    x = np.asarray(SENSOR_FRACTIONS) * kb["structure"].get("length")
    initial = kb["cantilever"].get("beam")
    rows = []
    for name in FIG10_STRUCTURES:
        truth = kb[name].get("beam")
        exact = transfer_modal_data(truth, 5, x, source=f"{name} (transfer matrices)")
        both, alone, models = [], [], {}
        for t in range(trials):
            measured = corrupt(exact, noise_percent, seed=seed + t)
            res = identify(measured, truth=truth, noise_freq=noise_percent / 100,
                           noise_shape=noise_percent / 100)
            models[res["model"]] = models.get(res["model"], 0) + 1
            both.append(res["parameters"]["EF"])
            alone.append(parameter_only(measured, initial, truth=truth)["EF"])
        rows.append({"structure": name, "ef_model_and_parameter_id": float(np.mean(both)),
                     "ef_parameter_id_only": float(np.mean(alone)),
                     "median_model_and_parameter_id": float(np.median(both)),
                     "median_parameter_id_only": float(np.median(alone)),
                     "identified_models": models})
    return {"rows": rows, "trials": trials, "noise_percent": noise_percent,
            "initial_model": "cantilever"}


def format_fig10(result):
    out = [f"Fig. 10: EF (eq. 62) over M and K, mean of {result['trials']} trials with "
           f"{result['noise_percent']:g}% noise; initial model: the plain cantilever", "",
           f"{'structure':<26} {'model + parameter ID':>21} {'parameter ID only':>18} "
           f"{'ratio':>8}  models identified"]
    for r in result["rows"]:
        ratio = r["ef_parameter_id_only"] / max(r["ef_model_and_parameter_id"], 1e-300)
        ids = ", ".join(f"{k} {v}" for k, v in r["identified_models"].items())
        out.append(f"{r['structure']:<26} {r['ef_model_and_parameter_id']:>21.4g} "
                   f"{r['ef_parameter_id_only']:>18.4g} {ratio:>8.3g}  {ids}")
    return "\n".join(out)


def plot_fig10(result, folder):
    """The bar chart of Fig. 10 (log scale) as ``fig10.png`` in ``folder``."""
    import matplotlib

    matplotlib.use("Agg")
    from pathlib import Path

    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rows = result["rows"]
    idx = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.bar(idx - 0.2, [r["ef_model_and_parameter_id"] for r in rows], 0.4,
           label="model ID + parameter ID")
    ax.bar(idx + 0.2, [r["ef_parameter_id_only"] for r in rows], 0.4,
           label="parameter ID only")
    ax.set_yscale("log")
    ax.set_xticks(idx, [r["structure"].replace("_", "\n") for r in rows], fontsize=8)
    ax.set_ylabel("EF (eq. 62)")
    ax.set_title("Fig. 10: initial model the plain cantilever")
    ax.legend()
    fig.tight_layout()
    path = folder / "fig10.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
