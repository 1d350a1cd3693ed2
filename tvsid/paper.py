"""Reproductions of the paper's tables and figures (``tvsid paper ...``)."""

import math

import numpy as np

from models.modal import corrupt
from models.space import FIG8, INCH, POUND, SENSOR_FRACTIONS, beam_space

__all__ = ["fig8", "format_fig8", "format_search", "search_runs"]


LB_S2_PER_IN = POUND * 9.80665 / INCH  # kg in one lbf s^2/in (the paper's mass unit)


def _tip_mass_for(beam, frequency_hz):
    """The tip mass (kg) that puts the cantilever's first frequency at ``frequency_hz``."""
    from scipy.optimize import brentq

    from models.exact import frequencies

    def gap(log_ratio):
        return frequencies(beam.with_mass(beam.length, beam.mass * math.exp(log_ratio)),
                           1)[0] - frequency_hz

    return beam.mass * math.exp(brentq(gap, math.log(1e-3), math.log(1e4), xtol=1e-12))


def _configuration(name, beam, paper_hz, paper_shape):
    from models.exact import frequencies, mode_shape

    x = np.asarray(SENSOR_FRACTIONS) * beam.length
    f1 = float(frequencies(beam, 1)[0])
    shape = mode_shape(beam, f1, x)
    shape = shape / shape[np.argmax(abs(shape))] + 0.0  # + 0.0: no "-0.0" at a support
    return {"model": name, "paper_hz": paper_hz, "computed_hz": f1,
            "relative_difference": f1 / paper_hz - 1,
            "shape": [{"x_over_L": xl, "paper": p, "computed": float(c),
                       "difference": None if p is None else float(c) - p}
                      for xl, p, c in zip(SENSOR_FRACTIONS, paper_shape, shape, strict=True)]}


def _mass_matrix(beam):
    """Fig. 8's 5-DOF mass matrix: five elements with nodes at the sensors, consistent
    mass, Guyan-condensed onto the deflections at the sensors past the left end (the free
    ones), in lb s^2/in.  It reproduces the printed entries to their four digits, which
    tells what the paper printed: no stiffness matrix is printed in Fig. 8."""
    from models.beam import assemble
    from paramid import guyan

    x = np.asarray(SENSOR_FRACTIONS) * beam.length
    fe = assemble(beam, nodes=x)
    master = []
    for xi in x:
        try:
            master.append(fe.dof(xi, "w"))
        except ValueError:  # a support: that deflection is constrained
            continue
    M, _ = guyan(fe.M, fe.K, master)
    return M / LB_S2_PER_IN


def fig8():
    """Fig. 8: the first frequency and mode shape of every configuration, the tip-mass
    run, and the 5-DOF mass matrices, computed here beside the paper's printed numbers.

    The beam is the paper's aluminum one with US customary constants (see
    :data:`models.space.PAPER_BEAM`); frequencies and shapes from the closed form.
    """
    kb = beam_space()
    plain = kb["cantilever"].get("beam")
    configurations = [
        _configuration(name, kb[name].get("beam").bare(), FIG8[name], FIG8[f"{name}_shape"])
        for name in ("cantilever", "supported", "clamped_supported")]
    # the tip-mass run: the response printed (0.3248 Hz and its shape) is the reading
    # taken; the tip mass is the one that reproduces the frequency, 16.6 beam masses.  The
    # mass printed beside the model (.3937 lb s^2/in, 234 beam masses) is the model's
    # estimate in the paper and cannot be the truth: it gives 0.087 Hz
    tip = _tip_mass_for(plain, FIG8["cantilever_tip_mass"])
    run = _configuration("cantilever_tip_mass", plain.with_mass(plain.length, tip),
                         FIG8["cantilever_tip_mass"], FIG8["cantilever_tip_mass_shape"])
    printed = FIG8["tip_mass_printed_lb_s2_per_in"] * LB_S2_PER_IN
    other = _configuration("cantilever_tip_mass", plain.with_mass(plain.length, printed),
                           FIG8["cantilever_tip_mass"], FIG8["cantilever_tip_mass_shape"])
    run |= {"reading": "the printed response (frequency and shape): the tip mass that "
                       "gives 0.3248 Hz",
            "tip_mass_kg": tip, "tip_mass_beam_masses": tip / plain.mass,
            "other_reading": other | {
                "reading": "the printed mass estimate, .3936654 lb s^2/in at the tip",
                "tip_mass_kg": printed, "tip_mass_beam_masses": printed / plain.mass}}
    configurations.append(run)
    matrices = []
    for name, beam in (("cantilever", plain), ("supported", kb["supported"].get("beam"))):
        paper, computed = np.array(FIG8[f"mass_matrix_{name}"]), _mass_matrix(beam)
        matrices.append({"model": name, "unit": "lb s^2/in", "paper": paper.tolist(),
                         "computed": computed.tolist(),
                         "relative_difference": (computed / paper - 1).tolist(),
                         "max_relative_difference": float(np.max(abs(computed / paper - 1)))})
    cantilever = configurations[0]
    return {
        "configurations": configurations,
        "mass_matrices": matrices,
        # the keys of earlier versions: first frequencies and the cantilever's mode
        "frequencies": [{k: c[k] for k in ("model", "paper_hz", "computed_hz",
                                           "relative_difference")}
                        for c in configurations[:3]],
        "cantilever_mode_1": [{k: r[k] for k in ("x_over_L", "paper", "computed")}
                              for r in cantilever["shape"]],
        "beam": "aluminum, L = 47.25 in, b = 0.75 in, h = 0.1875 in; E = 10.0e6 psi, weight "
                "density 0.0975 lb/in^3 (US customary handbook values; the paper gives none)",
    }


def format_fig8(result):
    out = ["Fig. 8: the paper's beam (" + result["beam"] + ")", "",
           f"{'model':<20} {'paper Hz':>9} {'tvsid Hz':>9} {'diff':>8}   mode 1 at x/L = "
           + " ".join(f"{r['x_over_L']:>6.4f}" for r in result["configurations"][0]["shape"])]
    for c in result["configurations"]:
        rows = [c] + ([c["other_reading"]] if "other_reading" in c else [])
        for k, r in enumerate(rows):
            label = r["model"] if k == 0 else "  (printed mass)"
            paper = " ".join("     -" if p["paper"] is None else f"{p['paper']:>6.4f}"
                             for p in r["shape"])
            ours = " ".join(f"{p['computed']:>6.4f}" for p in r["shape"])
            out.append(f"{label:<20} {r['paper_hz']:>9.4f} {r['computed_hz']:>9.4f} "
                       f"{100 * r['relative_difference']:>7.3f}%   paper {paper}")
            out.append(f"{'':<50} tvsid {ours}")
            if "tip_mass_kg" in r:
                out.append(f"{'':<22}reading: {r['reading']} ({r['tip_mass_kg']:.4g} kg, "
                           f"{r['tip_mass_beam_masses']:.1f} beam masses)")
    for m in result["mass_matrices"]:
        out += ["", f"5-DOF mass matrix of the {m['model']} ({m['unit']}), paper / tvsid, "
                    f"largest relative difference {100 * m['max_relative_difference']:.2f}%"]
        for p, c in zip(m["paper"], m["computed"], strict=True):
            out.append("  " + " ".join(f"{v:>11.4g}" for v in p) + "   |"
                       + " ".join(f"{v:>11.4g}" for v in c))
    return "\n".join(out)


PAPER_MODELS = ("cantilever", "cantilever_tip_mass", "supported", "supported_added_mass",
                "clamped_supported")
OUTSIDE = "clamped_spring_supported"


def search_runs(trials=100, noise_percent=10.0, seed=0, strategies=None, independent=True):
    """Fig. 8's runs: each model's measured response (exact transfer-matrix solution, not
    the models' own closed forms or FE) corrupted with ``noise_percent`` noise, ``trials``
    seeded trials each, identified by each strategy; ClSpring (outside R) too.

    With ``independent``, :func:`independent_runs` too (truths off the prototypes' values).

    Returns rows per (true structure, strategy): correct fraction, evaluations C (min,
    mean, max), J (median, max), the models returned and how often ``exact`` was met.
    """
    from models.transfer import transfer_modal_data
    from search.net import discrimination_net
    from search.objectives import modal_objective

    from .modelid import DEFAULT_THRESHOLD, STRATEGIES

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
            "threshold": DEFAULT_THRESHOLD, "models_in_space": len(PAPER_MODELS), "rows": rows,
            "independent": independent_runs(min(trials, INDEPENDENT_TRIALS), noise_percent,
                                            seed, strategies) if independent else None}


INDEPENDENT_TRIALS = 20


def _drawn_truth(kb, truth, rng):
    """A truth of ``truth``'s form off its prototype's values: E and density within 0.3%,
    an added mass of 0.05-0.5 beam masses (anywhere along a supported beam), ClSpring's
    spring log-uniform over 0.1-100 tip stiffnesses."""
    from dataclasses import replace

    frame = kb[truth]
    b = frame.get("beam").bare()
    b = replace(b, youngs_modulus=b.youngs_modulus * (1 + rng.uniform(-3e-3, 3e-3)),
                density=b.density * (1 + rng.uniform(-3e-3, 3e-3)))
    if truth == "cantilever_tip_mass":
        b = b.with_mass(b.length, rng.uniform(0.05, 0.5) * b.mass)
    elif truth == "supported_added_mass":
        b = b.with_mass(rng.uniform(0.05, 0.95) * b.length, rng.uniform(0.05, 0.5) * b.mass)
    elif truth == OUTSIDE:
        b = b.with_spring(b.length, translational=3 * b.EI / b.length**3
                          * 10 ** rng.uniform(-1, 2))
    return b


def independent_runs(trials=INDEPENDENT_TRIALS, noise_percent=10.0, seed=0, strategies=None):
    """Fig. 8's runs again without the inverse crime: each trial's truth is drawn off the
    prototype's values (:func:`_drawn_truth`), measured by transfer matrices at Fig. 8's
    sensors with the paper's uniform noise, and identified by the statistical judgement
    (each model at its best fit, the noise's standard deviation stated).  ClSpring is
    right when it is not called exact."""
    from models.transfer import transfer_modal_data

    from .modelid import identify_model

    strategies = [s for s in (strategies or ["best-first", "hill-climb"]) if s != "exhaustive"]
    kb = beam_space()
    x = np.asarray(SENSOR_FRACTIONS) * kb["structure"].get("length")
    std = noise_percent / 100 / np.sqrt(3)  # of the uniform noise on +-p
    rng = np.random.default_rng(seed)
    rows = []
    for truth in (*PAPER_MODELS, OUTSIDE):
        measured = []
        for t in range(trials):
            exact = transfer_modal_data(_drawn_truth(kb, truth, rng), 5, x,
                                        source=f"{truth} drawn (transfer matrices)")
            measured.append(corrupt(exact, noise_percent, seed=seed + t))
        for name in strategies:
            runs = [identify_model(m, kb=kb, strategy=name, noise_freq=std, noise_shape=std)
                    for m in measured]
            right = [(not r.exact) if truth == OUTSIDE else truth in (r.model, *r.equivalent)
                     for r in runs]
            rows.append({"structure": truth, "strategy": name, "trials": trials,
                         "correct": sum(right) / trials,
                         "C_mean": float(np.mean([r.evaluations for r in runs])),
                         "P_median": float(np.median([r.probabilities[r.model] for r in runs]))})
    return {"trials": trials, "noise_percent": noise_percent, "rows": rows}


def format_search(result):
    out = ["Fig. 8 runs as the paper ran them -- each truth the model itself at its "
           "prototype's values (the inverse crime,", "kept for the paper's comparison): "
           f"{result['trials']} trials per structure, {result['noise_percent']:g}% "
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
    ind = result.get("independent")
    if ind:
        out += ["", f"the same runs on independent truths ({ind['trials']} per structure, "
                    f"drawn off the prototypes' values; each model at its best fit, the "
                    f"noise's standard deviation stated, chi-square at alpha = 0.01):",
                f"{'structure':<26} {'strategy':<11} {'correct':>7} {'C':>5} {'P med':>6}"]
        for r in ind["rows"]:
            out.append(f"{r['structure']:<26} {r['strategy']:<11} {100 * r['correct']:>6.0f}% "
                       f"{r['C_mean']:>5.1f} {r['P_median']:>6.2f}")
    return "\n".join(out)


def _beam_net(kb):
    from search.net import discrimination_net

    root = kb["structure"]
    return discrimination_net(kb, [tuple(p) for p in root.get("net_parameters")],
                              root="structure")


def _set(kb, frame, slot, value):
    """J of ``frame`` with one slot changed: a transient child."""
    child = kb.create(f"{frame.name}~theta~{slot}", [frame], slots={slot: value,
                                                                    "in_space": False})
    return child


def _parameter_bounds(kb, truth, measured, dh_by_level):
    """Eqs. (46)-(48) for the true model's continuous parameters: the largest error
    delta_b for which |J(theta + d) - J(theta)| < Delta-h*/2 at the model's level, and
    eq. (47) just inside it (every error raises J)."""
    from search.objectives import modal_objective
    from search.theory import condition_47, parameter_error_bound

    J = modal_objective(measured)
    frame = kb[truth]
    level = 2 if frame.parents[0].name != "structure" else 1
    dh = dh_by_level[level]
    out = []
    for slot, unit in (("added_mass", "kg"), ("mass_position_fraction", "x/L")):
        if truth == "cantilever_tip_mass" and slot == "mass_position_fraction":
            continue  # the tip mass sits at the tip: no position to get wrong
        theta = float(frame.get(slot))

        def j_of(value, slot=slot):
            child = _set(kb, frame, slot, value)
            try:
                return float(J(child))
            finally:
                kb.delete(child.name)

        delta = parameter_error_bound(j_of, theta, dh, step=1e-3 * theta, tol=1e-6,
                                      lower=0.0, upper=1.0 if unit == "x/L" else math.inf)
        probes = [-0.99 * delta, -0.5 * delta, 0.5 * delta, 0.99 * delta]
        probes = [d for d in probes if 0 <= theta + d <= (1.0 if unit == "x/L" else 1e9)]
        out.append({"model": truth, "parameter": slot, "unit": unit, "value": theta,
                    "level": level, "dh_star": dh, "delta_b": delta,
                    "delta_b_relative": delta / theta,
                    "eq47_holds": condition_47(j_of, theta, probes)})
    return out


def theory(trials=20, noise_percent=10.0, seed=0):
    """The convergence theory on the beam net of Fig. 7 at the paper's noise.

    For each true structure (its exact, transfer-matrix response with ``noise_percent``
    noise, ``trials`` seeds) and eq. (29)'s J: Delta-h*(k) per level, Delta-h-bar of each
    expanded node's family, and the verdicts of eq. (43) (well ordered: best-first with
    self-children finds the optimum without backtracking) and eq. (45) (2 Delta-h-bar(k+1)
    < Delta-h*(k): the conventional tree, and hill-climbing, do too), per node and how
    often over the trials.  Then eqs. (46)-(48) with eq. (47) for the continuous
    parameters of the two mass models, on noise-free data: how far a parameter may be off
    before the search can be misled.
    """
    from models.transfer import transfer_modal_data
    from search.objectives import modal_objective
    from search.strategies import best_first, hill_climb
    from search.theory import family_spreads, separations

    from .modelid import DEFAULT_THRESHOLD

    kb = beam_space()
    net = _beam_net(kb)
    x = np.asarray(SENSOR_FRACTIONS) * kb["structure"].get("length")
    rows, bounds = [], []
    for truth in PAPER_MODELS:
        exact = transfer_modal_data(kb[truth].get("beam"), 5, x)
        per_trial, found = [], {"best-first": 0, "hill-climb": 0}
        for t in range(trials):
            J = modal_objective(corrupt(exact, noise_percent, seed=seed + t))
            for name, strategy in (("best-first", best_first), ("hill-climb", hill_climb)):
                found[name] += strategy(net, J, threshold=DEFAULT_THRESHOLD).name == truth
            sep = {s.level: s for s in separations(net, J)}
            nodes = []
            for level, name, spread in family_spreads(net, J):
                if level - 1 not in sep:  # the root's family: no level above to compare
                    continue
                above = sep[level - 1].dh_star
                nodes.append({"node": name, "level": level - 1, "dh_star": above,
                              "dh_bar": spread, "eq43": above > spread,
                              "eq45": 2 * spread < above})
            per_trial.append((sep, nodes))
        first_sep, first_nodes = per_trial[0]
        rows.append({
            "structure": truth, "trials": trials,
            "levels": [{"level": s.level, "dh_star": s.dh_star, "dh_bar": s.dh_bar}
                       for s in first_sep.values()],
            "nodes": [n | {
                "eq43_fraction": float(np.mean([m["eq43"] for _, ns in per_trial
                                                for m in ns if m["node"] == n["node"]])),
                "eq45_fraction": float(np.mean([m["eq45"] for _, ns in per_trial
                                                for m in ns if m["node"] == n["node"]]))}
                      for n in first_nodes],
            "eq43_fraction": float(np.mean([all(n["eq43"] for n in ns)
                                            for _, ns in per_trial])),
            "eq45_fraction": float(np.mean([all(n["eq45"] for n in ns)
                                            for _, ns in per_trial])),
            "best_first_correct": found["best-first"] / trials,
            "hill_climb_correct": found["hill-climb"] / trials})
        if truth in ("cantilever_tip_mass", "supported_added_mass"):
            clean = modal_objective(exact)
            dh = {s.level: s.dh_star for s in separations(net, clean)}
            bounds += _parameter_bounds(kb, truth, exact, dh)
    return {"noise_percent": noise_percent, "trials": trials, "seed": seed, "rows": rows,
            "parameter_bounds": bounds, "discussion": _discussion(rows, noise_percent)}


def _discussion(rows, noise_percent):
    """What the verdicts mean for best-first and hill-climbing, from these numbers."""
    failing = [(r["structure"], n) for r in rows for n in r["nodes"]
               if n["eq43_fraction"] < 0.5]
    text = ("Where eq. (43) fails at a node, the models one level up are closer to each "
            "other (Delta-h*) than that node's family is wide (Delta-h-bar): the data can "
            "make that family's parent look better than the sibling above the truth. "
            "Best-first then backtracks (its frontier keeps every evaluated node), costing "
            "more than eq. (22) counts but still reaching the truth; hill-climbing, which "
            "never goes back, can stay in the wrong family.  Eq. (45) is the stronger "
            "condition under which hill-climbing and the conventional tree are safe too.")
    if failing:
        cases = "; ".join(f"truth {t}: node {n['node']}, Delta-h*({n['level']}) "
                          f"{n['dh_star']:.3g} < Delta-h-bar({n['level'] + 1}) "
                          f"{n['dh_bar']:.3g}" for t, n in failing)
        text += (f"  On the beam net at {noise_percent:g}% noise (43) fails mostly at: "
                 f"{cases}.  So the paper's claim of a well-ordered net does not hold there.")
        kb = beam_space()
        off = all(n["node"] not in (t, kb[t].parents[0].name) for t, n in failing)
        by = {r["structure"]: r for r in rows}
        worst = min(min(by[t]["best_first_correct"], by[t]["hill_climb_correct"])
                    for t, _ in failing)
        if off:
            text += ("  But (43) is sufficient, not necessary: every failing node lies off "
                     "the truth's path (a wide family beside it, not above it), so neither "
                     "strategy is misled: both found the truth in "
                     + ("every trial." if worst == 1 else
                        f"at least {100 * worst:.0f}% of those trials."))
    return text


def format_theory(result):
    out = [f"The convergence theory on the beam net, {result['noise_percent']:g}% noise, "
           f"{result['trials']} trials per structure (eq. 29's J; first trial's numbers)", ""]
    for r in result["rows"]:
        levels = "; ".join(f"level {v['level']}: dh* {v['dh_star']:.4g}, dh_bar "
                           f"{v['dh_bar']:.4g}" for v in r["levels"])
        out.append(f"truth {r['structure']}: {levels}")
        out.append(f"  (43) at every node in {100 * r['eq43_fraction']:.0f}% of the trials, "
                   f"(45) in {100 * r['eq45_fraction']:.0f}%; the truth found by best-first "
                   f"in {100 * r['best_first_correct']:.0f}%, by hill-climbing in "
                   f"{100 * r['hill_climb_correct']:.0f}%")
        for n in r["nodes"]:
            out.append(f"    node {n['node']:<22} dh*({n['level']}) {n['dh_star']:>8.4g}  "
                       f"dh_bar({n['level'] + 1}) {n['dh_bar']:>8.4g}  (43) "
                       f"{'holds' if n['eq43'] else 'fails'} ({100 * n['eq43_fraction']:.0f}%)"
                       f"  (45) {'holds' if n['eq45'] else 'fails'} "
                       f"({100 * n['eq45_fraction']:.0f}%)")
    out += ["", "parameter-error bounds, eqs. (46)-(48), noise-free data:"]
    for b in result["parameter_bounds"]:
        out.append(f"  {b['model']:<22} {b['parameter']:<22} {b['value']:.4g} {b['unit']}: "
                   f"|error| < {b['delta_b']:.4g} ({100 * b['delta_b_relative']:.1f}%) keeps "
                   f"|dJ| < dh*({b['level']})/2 = {b['dh_star'] / 2:.4g}; eq. (47) "
                   f"{'holds' if b['eq47_holds'] else 'fails'}")
    out += ["", result["discussion"]]
    return "\n".join(out)


FIG10_STRUCTURES = (*PAPER_MODELS, OUTSIDE)
MEASURES = ("EF", "M_error", "K_error", "frequency_error", "mac_min")


def _spread(values):
    v = np.asarray(values, dtype=float)
    return {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else 0.0,
            "median": float(np.median(v)), "min": float(v.min()), "max": float(v.max())}


def fig10(trials=20, noise_percent=10.0, seed=0):
    """Fig. 10: EF (eq. 62, M and K) with model ID + parameter ID against parameter ID
    alone from the a priori plain cantilever, on identical inputs.

    Each of the five structures of Fig. 7 and ClSpring (outside the space) at its
    prototype values (the paper's setup), its exact transfer-matrix response with
    ``noise_percent`` noise, ``trials`` seeds.  Per structure the mean, spread, median and
    range of both EFs and of the other error measures of :func:`tvsid.pipeline.errors`
    (relative Frobenius errors of M and K, the identified model's frequency and MAC
    errors: the ones to read; EF is kept for the paper's comparison).  For ClSpring,
    model + parameter ID also without the gap diagnosis: the paper's method alone, so the
    gain of the project's diagnosis is shown apart.
    """
    from models.transfer import transfer_modal_data

    from .pipeline import identify, parameter_only

    kb = beam_space()
    x = np.asarray(SENSOR_FRACTIONS) * kb["structure"].get("length")
    initial = kb["cantilever"].get("beam")
    rows = []
    for name in FIG10_STRUCTURES:
        truth = kb[name].get("beam")
        exact = transfer_modal_data(truth, 5, x, source=f"{name} (transfer matrices)")
        runs = {"model_and_parameter_id": [], "parameter_id_only": []}
        if name == OUTSIDE:
            runs["model_and_parameter_id_without_gap"] = []
        models, effects = {}, {}
        for t in range(trials):
            measured = corrupt(exact, noise_percent, seed=seed + t)
            # the paper's J (eq. 29) and threshold: the reproduction as the paper ran it
            std = noise_percent / 100 / np.sqrt(3)  # the gap step's: of the uniform noise
            noise = {"noise_freq": std, "noise_shape": std, "kind": "relative"}
            res = identify(measured, truth=truth, **noise)
            models[res.model] = models.get(res.model, 0) + 1
            effect = res.gap.effect if res.gap else "not diagnosed (exact)"
            effects[effect] = effects.get(effect, 0) + 1
            runs["model_and_parameter_id"].append(res.estimate.errors)
            runs["parameter_id_only"].append(
                parameter_only(measured, initial, truth=truth).errors)
            if name == OUTSIDE:
                runs["model_and_parameter_id_without_gap"].append(
                    identify(measured, truth=truth, diagnose_gap=False, **noise).estimate.errors)
        row = {"structure": name, "identified_models": models, "gap_effects": effects}
        for key, outs in runs.items():
            row[key] = {m: _spread([o[m] for o in outs]) for m in MEASURES}
        # the keys of earlier versions: the mean and median EF of both
        row["ef_model_and_parameter_id"] = row["model_and_parameter_id"]["EF"]["mean"]
        row["ef_parameter_id_only"] = row["parameter_id_only"]["EF"]["mean"]
        row["median_model_and_parameter_id"] = row["model_and_parameter_id"]["EF"]["median"]
        row["median_parameter_id_only"] = row["parameter_id_only"]["EF"]["median"]
        rows.append(row)
    return {"rows": rows, "trials": trials, "noise_percent": noise_percent,
            "initial_model": "cantilever",
            "truth": "each model at its prototype values (the paper's setup), exact "
                     "transfer-matrix response",
            "read": "frequency_error and mac_min first: the response the identified matrices "
                    "give.  M_error, K_error (relative Frobenius, condensed matrices) weigh "
                    "entries by size but, like EF, miss a soft spring beside stiff entries "
                    "(ClSpring: K off 0.4%, frequencies 56%); EF (eq. 62), the paper's "
                    "measure, is ruled by the tiniest entries"}


def format_fig10(result):
    out = [f"Fig. 10: {result['trials']} trials per structure with "
           f"{result['noise_percent']:g}% noise; initial model: the plain cantilever; "
           f"truth: {result['truth']}", f"read: {result['read']}", "",
           f"{'structure':<26} {'run':<22} {'EF mean +- std':>22} {'median':>10} "
           f"{'M err':>7} {'K err':>7} {'f err':>7} {'MAC min':>8}"]
    labels = {"model_and_parameter_id": "model + parameter ID",
              "model_and_parameter_id_without_gap": "  ... without gap step",
              "parameter_id_only": "parameter ID only"}
    for r in result["rows"]:
        for key, label in labels.items():
            if key not in r:
                continue
            m = r[key]
            ef_ = m["EF"]
            out.append(f"{r['structure']:<26} {label:<22} {ef_['mean']:>11.4g} +- "
                       f"{ef_['std']:<8.3g} {ef_['median']:>10.4g} "
                       f"{m['M_error']['mean']:>7.3f} {m['K_error']['mean']:>7.3f} "
                       f"{m['frequency_error']['mean']:>7.3f} {m['mac_min']['mean']:>8.4f}")
        ids = ", ".join(f"{k} {v}" for k, v in r["identified_models"].items())
        gaps = ", ".join(f"{k} {v}" for k, v in r["gap_effects"].items())
        out.append(f"{'':<26} identified: {ids}; gap diagnosis: {gaps}")
    return "\n".join(out)


def plot_fig10(result, folder):
    """The bar chart of Fig. 10 (log scale) as ``fig10.png`` in ``folder``."""
    from pathlib import Path

    from .figures import new_figure, save_figure

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rows = result["rows"]
    idx = np.arange(len(rows))
    fig = new_figure(figsize=(7, 4))
    ax = fig.subplots()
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
    save_figure(fig, path, dpi=120)
    return path
