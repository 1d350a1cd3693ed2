"""Reproductions of the paper's tables and figures (``tvsid paper ...``)."""

from models.space import FIG8, SENSOR_FRACTIONS, beam_space

__all__ = ["fig8", "format_fig8"]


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
