"""``tvsid identify``: the identification as text."""

__all__ = ["format_discrepancy", "format_identification", "format_noise"]


def _pm(value, std, unit):
    if std is None:
        return f"{value:.4g} {unit}"
    return f"{value:.4g} ± {std:.2g} {unit}"


def format_noise(noise):
    """One line: the noise levels used and where they came from."""
    if noise is None:
        return None
    parts = [f"frequencies {100 * noise['freq']:.3g}%"]
    if noise.get("shape") is not None:
        parts.append(f"shapes {100 * noise['shape']:.3g}%")
    post = noise.get("posterior") or {}
    spans = "; ".join(f"{k} 90% {100 * v['interval_90'][0]:.3g}-"
                      f"{100 * v['interval_90'][1]:.3g}%" for k, v in post.items())
    words = {"file": "from the file", "stated": "as stated",
             "replicates": "from the replicates' scatter",
             "prior": (f"estimated from the residual of {noise.get('model')} "
                       f"({noise.get('dof') or 0:.0f} dof) under the instrument prior"
                       + (f", {spans}" if spans else ""))}
    src = noise.get("sources") or {"freq": noise["source"], "shape": noise["source"]}
    if src["freq"] == src["shape"] or noise.get("shape") is None:
        source = words[src["freq"]]
    else:
        source = f"frequencies {words[src['freq']]}, shapes {words[src['shape']]}"
    line = f"noise:       {', '.join(parts)} (standard deviations, {source})"
    more = format_discrepancy(noise.get("discrepancy"))
    return line if more is None else f"{line}\n{more}"


def format_discrepancy(d):
    """One line for an estimated model discrepancy (``noise["discrepancy"]``): the beam
    theory's own error the residuals are judged beside, read off which candidate, and
    a warning where it reaches its prior's upper bound; None where it was not estimated."""
    if not d or d.get("source") != "prior" or "posterior" not in d:
        return None
    post, prior = d["posterior"], d["prior"]
    parts, high = [], []
    for key, what in (("a", "frequencies"), ("shape", "shapes")):
        if key not in post:
            continue
        median, (lo, hi) = post[key]["median"], post[key]["interval_90"]
        text = f"{what} {100 * median:.3g}% (90% {100 * lo:.3g}-{100 * hi:.3g}%)"
        if key == "a" and d.get("per_mode"):
            text += f" in every mode, {100 * max(d['per_mode']):.3g}% at the highest"
        parts.append(text)
        if key in d.get("at_prior_bound", ()):
            high.append(f"{what} at {100 * prior[key][1]:.3g}%")
    line = (f"discrepancy: {'; '.join(parts)} (the model's own error, estimated from the "
            f"residual of {d.get('model')})")
    if high:
        line += (f"; at its prior's upper bound ({', '.join(high)}): the data ask for more "
                 f"model error than such a beam theory has, so the answer may lie outside "
                 f"the library")
    return line


def format_identification(out):
    """The model, its boundary and added mass, its goodness of fit and probability, C, the
    equivalent models and the gap (the keys of ``tvsid identify --json``)."""
    added = out["added_mass"]
    mass = "none"
    if added is not None:
        mass = _pm(added["mass"], added.get("mass_std"), "kg") + " at " + (
            "an unknown position" if added["position"] is None
            else _pm(added["position"], added.get("position_std"), "m"))
    statistical = out.get("chi2") is not None
    if out.get("outside_space"):
        effect = out["gap"]["effect"]
        note = (f"  (best, not exact: the gap diagnosis finds the space lacks "
                f"{'an effect' if effect == 'unexplained' else effect})")
    elif statistical:
        note = "" if out["exact"] else (f"  (best, not exact: its fit fails the chi-square "
                                        f"test, p = {out['p_value']:.2g} < {out['alpha']:g})")
    else:
        note = "" if out["exact"] else f"  (best, not exact: J above {out['threshold']:g})"
    lines = [f"model:       {out['model']}{note}",
             f"boundary:    left {out['boundary']['left']}, right {out['boundary']['right']}",
             f"added mass:  {mass}"]
    if statistical:
        prob = out["probabilities"].get(out["model"], 0.0)
        lines.append(format_noise(out["noise"]))
        lines.append(f"fit:         chi2 = {out['chi2']:.4g} on {out['dof']} dof, "
                     f"p = {out['p_value']:.3g}"
                     + ("" if out.get("testable", True) else
                        f" (not a test: {out['untestable_reason']})"))
        others = sorted(((p, n) for n, p in out["probabilities"].items()
                         if n != out["model"]), reverse=True)[:3]
        lines.append(f"probability: {prob:.3f} over the {len(out['probabilities'])} models "
                     f"evaluated" + ("; next: " + ", ".join(f"{n} {p:.3f}" for p, n in others)
                                     if others else ""))
        lines.append(f"C = {out['evaluations']} model evaluations ({out['strategy']}), "
                     f"{out['fit_evaluations']} solver calls in the parameter fits; "
                     f"path: {' > '.join(out['path'])}")
    else:
        lines.append(f"J = {out['J']:.4g} after {out['evaluations']} model evaluations "
                     f"({out['strategy']}); path: {' > '.join(out['path'])}")
    if out.get("equivalent"):
        why = ("each passes too, at posterior odds below 10" if statistical
               else "each meets the threshold too")
        lines.append(f"equivalent:  {', '.join(out['equivalent'])} (the data cannot tell them "
                     f"from {out['model']}: {why})")
    if out.get("gap"):
        g = out["gap"]
        where = "" if g["location"] is None else f" at {g['location']:.4g} m"
        if g["effect"] == "none":
            lines.append("gap:         none: the best model fits within the noise")
        elif g["effect"] == "unexplained":
            lines.append("gap:         unexplained: no effect of the library explains the "
                         "misfit")
        else:
            shrink = ("" if g["shrink_heldout"] is None else
                      f", held-out gap shrinks {100 * g['shrink_heldout']:.0f}%")
            lines.append(f"gap:         {g['effect']}{where}{shrink}: the model space lacks "
                         f"this effect")
    for a in out.get("set_aside") or ():
        lines.append(f"set aside:   mode {a['mode']} at {a['frequency_hz']:.4f} Hz: "
                     f"{a['reason']}")
    return "\n".join(lines)
