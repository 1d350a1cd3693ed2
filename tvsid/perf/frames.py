"""Slot reads through 1, 5 and 20 levels of inheritance against Python attribute lookup.

Not a test: prints, for each depth, the time of a frame slot read and of a plain Python
attribute read through the same depth of classes, measured side by side in this run,
and their ratio.  Warm: the read is repeated with nothing changed.  Cold: every read
follows a write at the root (frames: ``put``, which invalidates the memo below; Python:
``setattr`` on the root class, which invalidates the type attribute cache).

Target (issue 16; issue 2 had 3x): a warm inherited read within 2x of Python's attribute
lookup.

    python benchmarks/frames_bench.py [--json]
"""

import timeit

from frames import KnowledgeBase

from ._timing import cli


def chains(depth):
    kb = KnowledgeBase()
    kb.create("L0", slots={"x": 1.0})
    for i in range(1, depth + 1):
        kb.create(f"L{i}", parents=[f"L{i - 1}"])
    cls = type("C0", (), {"x": 1.0})
    root_cls = cls
    for i in range(1, depth + 1):
        cls = type(f"C{i}", (cls,), {})
    return kb["L0"], kb[f"L{depth}"], root_cls, cls()


def best(stmt, env, number):
    return min(timeit.repeat(stmt, globals=env, number=number, repeat=7)) / number


def run(depths=(1, 5, 20), number=200_000):
    # a discarded warm-up: the first timings of a run (CPU clock ramping up, caches cold)
    # came out 1.5x slow for frames and Python alike, and skewed the first depth's ratio
    root, leaf, _, obj = chains(depths[0])
    for stmt in ("leaf.get('x')", "obj.x"):
        best(stmt, {"leaf": leaf, "obj": obj}, number)
    rows = []
    for depth in depths:
        root, leaf, root_cls, obj = chains(depth)
        env = {"leaf": leaf, "root": root, "obj": obj, "R": root_cls, "get": leaf.get}
        warm_f = best("leaf.get('x')", env, number)
        warm_p = best("obj.x", env, number)
        cold_f = best("root.put('x', 2.0); leaf.get('x'); root.put('x', 1.0); leaf.get('x')",
                      env, number // 10) / 2
        cold_p = best("R.x = 2.0; obj.x; R.x = 1.0; obj.x", env, number // 10) / 2
        rows.append({"depth": depth, "warm_frame_ns": warm_f * 1e9,
                     "warm_python_ns": warm_p * 1e9, "warm_ratio": warm_f / warm_p,
                     "cold_frame_ns": cold_f * 1e9, "cold_python_ns": cold_p * 1e9,
                     "cold_ratio": cold_f / cold_p})
    return {"target": "warm inherited read within 2x of Python attribute lookup",
            "rows": rows, "met": all(r["warm_ratio"] <= 2.0 for r in rows)}


def format_result(result):
    out = [f"{'depth':>5} {'warm frame ns':>14} {'warm python ns':>15} {'ratio':>6}"
           f" {'cold frame ns':>14} {'cold python ns':>15} {'ratio':>6}"]
    for r in result["rows"]:
        out.append(f"{r['depth']:>5} {r['warm_frame_ns']:>14.1f} {r['warm_python_ns']:>15.1f} "
                   f"{r['warm_ratio']:>6.2f} {r['cold_frame_ns']:>14.1f} "
                   f"{r['cold_python_ns']:>15.1f} {r['cold_ratio']:>6.2f}")
    out.append(f"target: {result['target']}: {'met' if result['met'] else 'MISSED'}")
    return "\n".join(out)


def main():
    cli(run, format_result)


if __name__ == "__main__":
    main()
