"""``tvsid identify``: the identification as text."""

__all__ = ["format_identification"]


def format_identification(out):
    """The model, its boundary and added mass, J and C, the equivalent models and the gap
    (the keys of ``tvsid identify --json``)."""
    added = out["added_mass"]
    mass = ("none" if added is None else f"{added['mass']:.4g} kg at "
            + ("an unknown position" if added["position"] is None
               else f"{added['position']:.4g} m"))
    note = "" if out["exact"] else f"  (best, not exact: J above {out['threshold']:g})"
    lines = [f"model:       {out['model']}{note}",
             f"boundary:    left {out['boundary']['left']}, right {out['boundary']['right']}",
             f"added mass:  {mass}",
             f"J = {out['J']:.4g} after {out['evaluations']} model evaluations "
             f"({out['strategy']}); path: {' > '.join(out['path'])}"]
    if out.get("equivalent"):
        lines.append(f"equivalent:  {', '.join(out['equivalent'])} (the data cannot tell them "
                     f"from {out['model']}: each meets the threshold too)")
    if out.get("gap"):
        g = out["gap"]
        where = "" if g["location"] is None else f" at {g['location']:.4g} m"
        lines.append(f"gap:         {g['effect']}{where}, held-out gap shrinks "
                     f"{100 * g['shrink_heldout']:.0f}%: the model space lacks this effect")
    return "\n".join(lines)
