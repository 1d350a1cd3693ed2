"""``tvsid demo``'s work: the paper's scenario tracked epoch by epoch, against the paper's
own method on the same measurements.

The demo (12 epochs, the statistical judgement, the gap diagnosis where the structure
leaves the space, parameter identification each epoch; its plots left out) beside, in the
same process, the same epochs tracked by the paper's J (eq. 29, threshold 0.2) without the
diagnosis: the ratio is what the statistics and the diagnosis cost over the paper's
method.  Best of two runs each, the model caches emptied first.  The target (issue "One
core for a candidate"): 3 s for the demo.

    python -m tvsid.perf.demo [--json]
"""

from models.cache import SHARED
from tvsid.demo import run_demo, scenario_measurements
from tvsid.tracker import Tracker

from ._timing import best_time, cli

TARGET_S = 3.0


def _paper_method():
    tracker = Tracker("beam", kind="relative")
    return [tracker.step(m, time_s=t, truth=truth)
            for t, _, truth, _, m in scenario_measurements(0)]


def _cold(fn):
    def run():
        SHARED.clear()
        return fn()
    return run


def run(repeat=2):
    demo, t_demo = best_time(_cold(run_demo), repeat)
    _, t_paper = best_time(_cold(_paper_method), repeat)
    epochs = len(demo["timeline"])
    return {"demo_s": t_demo, "paper_method_s": t_paper, "epochs": epochs,
            "ratio": t_demo / t_paper, "target_s": TARGET_S, "met": t_demo <= TARGET_S}


def format_result(r):
    return (f"demo: {r['epochs']} epochs in {r['demo_s']:.2f} s (target {r['target_s']:g} s); "
            f"the paper's J on the same epochs {r['paper_method_s']:.2f} s "
            f"(ratio {r['ratio']:.1f})")


def main():
    cli(run, format_result)


if __name__ == "__main__":
    main()
