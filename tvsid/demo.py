"""``tvsid demo``: what the project can do today, end to end, with no input."""

from frames import send_all
from frames.spaces import regular_space
from models.spring_mass import spring_mass_space

__all__ = ["run_demo"]


def run_demo():
    """The paper's spring-mass model space (Figs. 2, 3, 5b) as frames, queried by message.

    Returns plain data: one row per model (its response and where its mass came from),
    the storage counts of this space against a flattened copy, and eqs. (24)-(28)
    counted on a regular space.
    """
    kb = spring_mass_space()
    frames = list(kb)
    responses = send_all(frames, "response")
    rows = []
    for frame, resp in zip(frames, responses, strict=True):
        how = frame.explain("mass")
        rows.append({**resp, "springs": frame.get("springs"), "mass_kg": frame.get("mass"),
                     "mass_from": how.frame, "parents": [p.name for p in frame.parents]})
    n, depth, k = 2, 3, 4
    counts = {f"inherit_{x}": regular_space(n, depth, k, inherit=x).count_values()
              for x in ("none", "common", "all")}
    return {
        "models": rows,
        "storage": {"stored_values": kb.count_values(),
                    "flattened_values": kb.flattened().count_values()},
        "regular_space": {"n": n, "L": depth, "k": k, "N": n**depth, **counts,
                          "eq24_N_k_plus_L": n**depth * (k + depth),
                          "eq25_NL_plus_k": n**depth * depth + k,
                          "eq27_N_plus_k": n**depth + k},
    }


def format_demo(result):
    """The demo's result as the text the command line prints."""
    out = ["tvsid demo: the paper's spring-mass model space (Figs. 2, 3, 5b) as frames",
           "",
           f"{'model':<15} {'ISA':<13} {'springs':>7} {'mass kg':>8} {'from':<12} "
           f"{'omega rad/s':>11} {'f Hz':>7}"]
    for r in result["models"]:
        out.append(f"{r['model']:<15} {','.join(r['parents']) or '-':<13} {r['springs']:>7} "
                   f"{r['mass_kg']:>8.2f} {r['mass_from']:<12} {r['omega_rad_s']:>11.3f} "
                   f"{r['frequency_hz']:>7.3f}")
    s, g = result["storage"], result["regular_space"]
    out += ["",
            "Each row is the answer to the message 'response' sent to that model; omega is an",
            "if-needed demon of the root frame, run with each model as receiver and memoized",
            "there.",
            "",
            f"Storage of this space: {s['stored_values']} stored values with inheritance, "
            f"{s['flattened_values']} in a flattened copy.",
            f"Regular space n={g['n']}, L={g['L']}, k={g['k']} (N={g['N']} models), stored values "
            "counted against the paper:",
            f"  replicated            {g['inherit_none']:>4}   eq. (24) N(k+L) = "
            f"{g['eq24_N_k_plus_L']}",
            f"  common inherited      {g['inherit_common']:>4}   eq. (25) NL+k   = "
            f"{g['eq25_NL_plus_k']}",
            f"  everything inherited  {g['inherit_all']:>4}   eq. (27) N+k    = "
            f"{g['eq27_N_plus_k']}"]
    return "\n".join(out)
