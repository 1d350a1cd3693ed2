"""The ``tvsid`` command line.  Results go to stdout; logs and progress to stderr."""

import argparse
import json
import logging
import sys

from frames import FrameError

__all__ = ["main"]

log = logging.getLogger("tvsid")

# subcommands that later issues fill: name -> (help, issue that builds it)
PLANNED = {
    "identify": ("identify the model and parameters of one measurement", 4),
    "track": ("follow a structure through a sequence of measurements", 5),
    "gap": ("diagnose the sim-to-real gap of a nominal beam model", 6),
    "gap-bench": ("the blind withheld-effect suite of the gap diagnosis", 6),
    "modes": ("extract modal data from measured FRFs (UFF 58)", 7),
    "bench": ("the performance report", 8),
}


class UsageError(Exception):
    """Bad input: one line on stderr, exit status 2."""


def _demo(args):
    from .demo import format_demo, run_demo

    result = run_demo()
    print(json.dumps(result, indent=1) if args.json else format_demo(result))
    return 0


PAPER = {"fig8": "first frequencies and cantilever mode of Fig. 8"}
PAPER_PLANNED = {"search": 4, "fig10": 5}


def _paper(args):
    from .paper import fig8, format_fig8

    if args.item in PAPER_PLANNED:
        raise UsageError(f"'tvsid paper {args.item}' is not available in this version yet "
                         f"(planned: issue {PAPER_PLANNED[args.item]})")
    result = fig8()
    print(json.dumps(result, indent=1) if args.json else format_fig8(result))
    return 0


def _planned(name, issue):
    def run(args):
        raise UsageError(f"'tvsid {name}' is not available in this version yet "
                         f"(planned: issue {issue})")
    return run


def build_parser():
    parser = argparse.ArgumentParser(
        prog="tvsid",
        description="Identify time-varying structural dynamic systems: model form by "
                    "best-first search over frames, then parameters by equation error.")
    parser.add_argument("-v", "--verbose", action="store_true", help="log to stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    demo = sub.add_parser("demo", help="run the paper's scenario end to end with no input")
    demo.add_argument("--json", action="store_true", help="print JSON on stdout")
    demo.set_defaults(run=_demo)
    paper = sub.add_parser("paper", help="reproduce the paper's tables and figures")
    paper.add_argument("item", choices=[*PAPER, *PAPER_PLANNED],
                       help="fig8: " + PAPER["fig8"])
    paper.add_argument("--json", action="store_true", help="print JSON on stdout")
    paper.set_defaults(run=_paper)
    for name, (text, issue) in PLANNED.items():
        p = sub.add_parser(name, help=f"{text} (not yet available)")
        p.add_argument("--json", action="store_true", help="print JSON on stdout")
        p.set_defaults(run=_planned(name, issue))
    return parser


def main(argv=None):
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra and args.command in ("demo", "paper"):
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        stream=sys.stderr, format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.run(args)
    except (UsageError, FrameError, OSError) as exc:
        print(f"tvsid {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
