"""The ``tvsid`` command line.  Results go to stdout; logs and progress to stderr."""

import argparse
import json
import logging
import math
import os
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .errors import UsageError

__all__ = ["main"]

log = logging.getLogger("tvsid")


class _Parser(argparse.ArgumentParser):
    """argparse with its errors in one line (no usage block): exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _number(text, *, low=0.0, strict=False):
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(x) or x < low or (strict and x == low):
        raise argparse.ArgumentTypeError(
            f"expected a finite number {'>' if strict else '>='} {low:g}, got {text!r}")
    return x


def _nonnegative(text):
    return _number(text)


def _positive(text):
    return _number(text, strict=True)


def _probability(text):
    p = _number(text, strict=True)
    if not p < 1:
        raise argparse.ArgumentTypeError(f"expected a significance level between 0 and 1, "
                                         f"got {text!r}")
    return p


def _count(text):
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, got {text!r}")
    return n


@contextmanager
def _pictures(path, flag="--plot"):
    """The folder ``path`` made ready for pictures before the computation that fills it:
    it is a folder (or can be made one) that can be written, else a UsageError now, not
    after the work.  When the command fails or is interrupted, the pictures it began and the
    folders it made are removed; a folder it made and left empty is removed too."""
    if path is None:
        yield
        return
    p = Path(path)
    missing, q = [], p
    while not (q.exists() or q.is_symlink()):
        missing.append(q)
        q = q.parent
    if not q.is_dir():
        raise UsageError(f"{flag} {path}: not a folder (a file of that name exists)" if q == p
                         else f"{flag} {path}: not a folder ({q} is a file)")
    created = []
    try:
        for d in reversed(missing):
            d.mkdir()
            created.append(d)
        tempfile.TemporaryFile(dir=p).close()
    except OSError as exc:
        _remove_made(created)
        raise UsageError(f"{flag} {path}: cannot write pictures there "
                         f"({exc.strerror or exc})") from None
    before = set(p.iterdir())
    done = False
    try:
        yield
        done = True
    finally:
        if not done:
            for new in set(p.iterdir()) - before:
                if new.is_file() or new.is_symlink():
                    new.unlink(missing_ok=True)
        _remove_made(created)


def _remove_made(folders):
    """Remove the ``folders`` this run made (deepest first) where they are empty."""
    for d in reversed(folders):
        try:
            d.rmdir()
        except OSError:  # not empty: pictures of a run that succeeded
            break


def _file_for_output(path, flag, suffixes):
    """``path`` can be written: a known suffix, in a folder that exists."""
    if path is None:
        return
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise UsageError(f"{flag} {path}: expected a file name ending in "
                         f"{' or '.join(suffixes)}")
    if not p.parent.is_dir():
        raise UsageError(f"{flag} {path}: the folder {p.parent} does not exist")
    if p.is_dir():
        raise UsageError(f"{flag} {path}: is a folder, expected a file name")


def _band(args):
    if getattr(args, "band", None) is not None:
        lo, hi = args.band
        if not lo < hi:
            raise UsageError(f"--band {lo:g} {hi:g}: expected LO < HI (Hz)")
    if getattr(args, "noise_prior", None) is not None:
        from search.noise import NoisePrior

        f_lo, f_hi, s_lo, s_hi = args.noise_prior
        try:
            args.noise_prior = NoisePrior(freq=(f_lo, f_hi), shape=(s_lo, s_hi))
        except ValueError as exc:
            raise UsageError(f"--noise-prior {f_lo:g} {f_hi:g} {s_lo:g} {s_hi:g}: {exc}") \
                from None


def _demo(args):
    from .demo import format_demo, run_demo

    with _pictures(args.plot):
        result = run_demo(plots=args.plot)
    print(f"tvsid demo: plots written to {args.plot}", file=sys.stderr)
    return result, format_demo


MEASURED = ("modal data (.uff/.unv datasets 15 + 55, or .json), or a UFF file of FRFs "
            "(dataset 58) or ambient records (UFF time responses, or .csv), whose modes are "
            "extracted first")

PAPER = {"fig8": "first frequencies and cantilever mode of Fig. 8",
         "search": "Fig. 8's identification runs with 10%% noise, per strategy",
         "fig10": "EF with model + parameter ID against parameter ID alone",
         "theory": "separations and the conditions (43), (45) per node of the beam net; "
                   "the parameter-error bounds (46)-(48)"}


def _paper(args):
    from . import paper

    if args.item == "fig8":
        result, text = paper.fig8(), paper.format_fig8
    elif args.item == "fig10":
        with _pictures(args.plot or "tvsid-paper"):
            result, text = paper.fig10(trials=args.trials or 20), paper.format_fig10
            plot = paper.plot_fig10(result, args.plot or "tvsid-paper")
        print(f"tvsid paper fig10: bar chart written to {plot}", file=sys.stderr)
    elif args.item == "theory":
        result, text = paper.theory(trials=args.trials or 20), paper.format_theory
    else:
        result, text = paper.search_runs(trials=args.trials or 100), paper.format_search
    return result, text


def _gap(args):
    from gap import diagnose
    from models.measured.io import read_beam

    from .distributed import executor
    from .gapreport import format_diagnosis, plot_diagnosis

    with _pictures(args.plot):
        beam = read_beam(args.beam)
        reference = None
        if args.reference is not None:  # the replicates are the reference's
            measured = _read_measured(args.measured, args)
            reference, noise = _measured_and_noise(args, args.reference)
        else:
            measured, noise = _measured_and_noise(args)
        with executor(args.scheduler, args.workers) as ex:
            d = diagnose(beam, measured, holdout=args.holdout, noise_freq=args.noise_freq,
                         noise_shape=args.noise_shape, alpha=args.alpha, executor=ex,
                         noise_prior=args.noise_prior, noise=noise, reference=reference)
        if args.plot:
            path = plot_diagnosis(d, args.plot)
            print(f"tvsid gap: plots written to {path}", file=sys.stderr)
    return d, format_diagnosis


def _calibrate(args):
    from gap.reference import calibrate
    from models.measured.io import read_beam, write_beam

    from .gapreport import format_calibration

    _file_for_output(args.out, "--out", (".toml",))
    beam = read_beam(args.beam)
    reference, noise = _measured_and_noise(args)
    cal = calibrate(beam, reference, noise_freq=args.noise_freq, noise_shape=args.noise_shape,
                    noise_prior=args.noise_prior, noise=noise, alpha=args.alpha)
    if args.out:
        write_beam(cal.beam, args.out, calibration=cal.provenance())
        print(f"tvsid calibrate: calibrated beam written to {args.out}", file=sys.stderr)
    return cal, format_calibration


def _gap_bench(args):
    from concurrent.futures import ThreadPoolExecutor

    tqdm = _bars()

    from gap.bench import cases, run_bench

    from .distributed import executor
    from .gapreport import format_bench

    if args.baseline is not None and args.suite != "reference":
        raise UsageError(f"--baseline {args.baseline}: only the reference suite has one "
                         f"(--suite reference)")
    if args.suite in ("independent", "reference", "virtual"):
        if args.suite == "virtual":
            from functools import partial

            from gap.virtual import format_virtual as text
            from gap.virtual import run_virtual

            from .pipeline import identify

            run = partial(run_virtual, identify=identify)
            n = (args.cases or 18) * 2  # two inputs per case: the bar counts chains
        elif args.suite == "independent":
            from gap.independent import format_independent as text
            from gap.independent import run_independent as run

            n = args.cases or 44
        else:
            from functools import partial

            from gap.refbench import format_reference as text
            from gap.refbench import run_reference

            n = args.cases or 42
            run = partial(run_reference, baseline=args.baseline == "updating")
        bar = tqdm(total=n, desc="tvsid gap-bench", unit="case", file=sys.stderr,
                   disable=None)
        count = n // 2 if args.suite == "virtual" else n
        with executor(args.scheduler, args.workers) as ex:
            if ex is None:
                with ThreadPoolExecutor(2) as pool:
                    result = run(count, args.seed, executor=pool,
                                 progress=lambda r: bar.update(1))
            else:
                result = run(count, args.seed, executor=ex, progress=lambda r: bar.update(1))
        bar.close()
        return result, text
    total = min(args.cases or len(cases()), len(cases()))
    bar = tqdm(total=total, desc="tvsid gap-bench", unit="case", file=sys.stderr,
               disable=None)
    with executor(args.scheduler, args.workers) as ex:
        if ex is None:  # in-process: each case's candidates on two threads
            with ThreadPoolExecutor(2) as pool:
                result = run_bench(args.cases, seed=args.seed, executor=pool,
                                   progress=lambda r: bar.update(1))
        else:  # on Dask: whole cases on the workers
            result = run_bench(args.cases, seed=args.seed, executor=ex, parallel="cases",
                               progress=lambda r: bar.update(1))
    bar.close()
    return result, format_bench


def _id_bench(args):
    tqdm = _bars()

    from .idbench import format_outside, format_study, run_outside, run_study

    run, text, n = ((run_study, format_study, args.cases or 200) if args.suite == "space"
                    else (run_outside, format_outside, args.cases or 40))
    bar = tqdm(total=n, desc="tvsid id-bench", unit="case", file=sys.stderr, disable=None)
    result = run(n, args.seed, progress=lambda r: bar.update(1))
    bar.close()
    return result, text


def _id_bench_args(parser):
    parser.add_argument("--suite", choices=("space", "outside"), default="space",
                        help="space: truths of the space's forms and a tip spring, noise "
                             "stated and unstated (default); outside: truths outside the "
                             "space (tip spring, crack, intermediate support, rotary tip "
                             "mass), noise unstated, identified with the gap diagnosis")
    parser.add_argument("--cases", type=_count, default=None,
                        help="how many seeded cases (default 200; outside: 40)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the cases and noise")


def _stream_files(stream):
    from pathlib import Path

    src = Path(stream)
    if src.is_dir():
        files = sorted(p for p in src.iterdir() if p.is_file() and not p.name.startswith("."))
    elif src.is_file():
        files = [src]
    elif src.exists():  # a FIFO or a device: its read would wait for a writer forever
        raise UsageError(f"{src}: not a folder or a regular file (a FIFO or a device)")
    else:
        raise UsageError(f"{src}: no such file or folder")
    if not files:
        raise UsageError(f"{src}: the folder holds no measurement files")
    return files


def _track(args):
    from functools import partial

    tqdm = _bars()

    from models.measured.io import read_modal

    from .distributed import executor
    from .tracker import track_files

    streams = [_stream_files(s) for s in args.stream]
    names = [Path(s).stem if Path(s).is_file() else Path(s).name for s in args.stream]
    if len(set(names)) < len(names):
        raise UsageError(f"two streams share a name: {names}")
    journal = Path(args.journal)
    journals = ([journal] if len(streams) == 1 else
                [journal.with_name(f"{journal.stem}-{n}{journal.suffix}") for n in names])
    options = {"space": args.space, "threshold": args.threshold, "resume": args.resume,
               "noise_freq": args.noise_freq, "noise_shape": args.noise_shape,
               "noise_prior": args.noise_prior,
               "kind": args.objective, "alpha": args.alpha,
               "read": partial(read_modal, band=args.band, n_modes=args.modes)}
    if args.reference is not None and args.reference_epochs:
        raise UsageError("--reference and --reference-epochs: give one reference")
    if args.reference is not None:
        options["reference"] = args.reference
    if args.reference_epochs:
        if args.reference_epochs >= min(len(s) for s in streams):
            raise UsageError(f"--reference-epochs {args.reference_epochs}: a stream has only "
                             f"{min(len(s) for s in streams)} files, and some must follow "
                             f"the reference")
        options["reference_epochs"] = args.reference_epochs
    several = len(streams) > 1
    held = []  # skip messages, held until an epoch succeeds (none may: then one line)

    def show(rec, path, name=None):
        if name is not None:
            rec = {"structure": name, **rec}
        if "error" in rec:
            what = "skipped" if rec.get("status") != "failed" else "epoch failed"
            held.append(f"tvsid track: {what}: {rec['file']}: {rec['error']}")
        else:
            for line in held:
                print(line, file=sys.stderr)
            held.clear()
        if args.json:
            _stdout(json.dumps(rec))
        elif "error" not in rec:
            who = f"{name:<12} " if name is not None else ""
            prob = (rec.get("probabilities") or {}).get(rec["model"])
            p = "" if prob is None else f" P={prob:.2f}"
            with tqdm.external_write_mode(file=sys.stdout):
                _stdout(f"{who}{rec['epoch']:>3} {Path(path).name:<30} {rec['model']:<24} "
                        f"J={rec['J']:.4g}{p} C={rec['evaluations']} "
                        f"{'searched' if rec['searched'] else 'kept'}"
                        + ("  (reference)" if rec.get("reference") else "")
                        + (f"  change: {rec['change']['effect']}" if rec.get("change") else ""))

    def flush():
        for line in held:
            print(line, file=sys.stderr)
        held.clear()

    with executor(args.scheduler, args.workers) as ex:
        if not several:  # one structure: epochs in order, children through the executor
            bar = tqdm(total=len(streams[0]), desc="tvsid track", unit="epoch",
                       file=sys.stderr, disable=None)

            def one(rec, path):
                show(rec, path)
                bar.update(1)

            def resumed(done, total):
                bar.update(done)
                print(f"tvsid track: {journals[0]}: resuming after epoch {done} of {total}",
                      file=sys.stderr)

            try:
                track_files(streams[0], journal=journals[0], executor=ex, on_epoch=one,
                            on_resume=resumed, streams=args.stream, **options)
            finally:
                bar.close()
            flush()
            return None, None  # printed epoch by epoch
        # several structures: each is one task (concurrent on a cluster)
        bar = tqdm(total=len(streams), desc="tvsid track", unit="structure",
                   file=sys.stderr, disable=None)
        if ex is None:
            runs = (track_files(f, journal=j, streams=[s], **options)
                    for f, j, s in zip(streams, journals, args.stream, strict=True))
        else:
            futures = [ex.submit(track_files, f, journal=str(j), streams=[s], **options)
                       for f, j, s in zip(streams, journals, args.stream, strict=True)]
            runs = (f.result() for f in futures)
        for name, records in zip(names, runs, strict=True):
            for rec in records:
                show(rec, rec["file"], name)
            bar.update(1)
        bar.close()
        flush()
    return None, None  # printed structure by structure


def _read_measured(path, args):
    """Modal data from a file; from a UFF of FRFs (dataset 58), the extracted modes."""
    from models.measured.io import read_modal

    return read_modal(path, band=args.band, n_modes=args.modes)


def _measured_and_noise(args, path=None):
    """The measurement (``path``, default ``--measured``) and, with ``--replicates``,
    the noise of their mean (:func:`search.noise.replicate_noise`; used where the file
    and --noise-* give none)."""
    measured = _read_measured(args.measured if path is None else path, args)
    if not getattr(args, "replicates", None):
        return measured, None
    from search.noise import StatsError, replicate_noise

    try:
        return replicate_noise([measured, *(_read_measured(p, args)
                                            for p in args.replicates)])
    except StatsError as exc:
        raise UsageError(f"--replicates: {exc}") from None


def _modes(args):
    from models.measured.ema import extract
    from models.measured.frf import read_frf
    from models.measured.io import write_modal

    from .modesreport import format_extraction, plot_extraction

    _file_for_output(args.out, "--out", (".uff", ".unv", ".json"))
    if (args.frf is None) == (args.time is None):
        raise UsageError("give --frf FILE... (a modal test) or --time FILE... (ambient "
                         "records), one of them")
    if args.time is not None:
        return _ambient(args)
    with _pictures(args.plot):
        e = extract(read_frf(args.frf, direction=args.direction), args.band, args.modes)
        if args.plot:  # the pictures first: a failure there leaves no --out file behind
            plot_extraction(e, args.plot)
            print(f"tvsid modes: plots written to {Path(args.plot)}", file=sys.stderr)
        if args.out:
            write_modal(e.modal, args.out)
        print(f"tvsid modes: {e.modal.n_modes} modes written to {args.out}", file=sys.stderr)
    return e, format_extraction


def _ambient(args):
    """``tvsid modes --time``: the modes of ambient records (SSI-cov)."""
    from models.measured.ambient import modes_from_records, read_records
    from models.measured.io import write_modal

    md = modes_from_records(read_records(args.time), band=args.band)
    if args.out:
        write_modal(md, args.out)
        print(f"tvsid modes: {md.n_modes} modes written to {args.out}", file=sys.stderr)
    return md, _format_ambient


def _format_ambient(md):
    lines = [f"{md.source}: {md.n_modes} modes (SSI-cov; frequency_std from the segments' "
             f"scatter and the spread over the orders)",
             f"{'mode':>4} {'f (Hz)':>10} {'std (Hz)':>9} {'damping':>8}"]
    for i in range(md.n_modes):
        lines.append(f"{i + 1:>4} {md.frequencies_hz[i]:>10.4f} {md.frequency_std[i]:>9.3g} "
                     f"{100 * md.damping_ratios[i]:>7.2f}%")
    return "\n".join(lines)


def _frf_args(parser):
    """How modes are extracted when the measurement is a UFF file of FRFs (dataset 58)."""
    parser.add_argument("--band", type=_nonnegative, nargs=2, metavar=("LO", "HI"),
                        default=None,
                        help="FRFs: frequency band (Hz) the modes are sought in "
                             "(default: all of it)")
    parser.add_argument("--modes", type=_count, default=None,
                        help="FRFs: how many modes to keep (default: every stable one)")


def _identify(args):
    from .distributed import executor
    from .identifyreport import format_identification
    from .pipeline import identify

    measured, noise = _measured_and_noise(args)
    with executor(args.scheduler, args.workers) as ex:
        # frequencies alone: the model, not the matrices (gap and parameters null)
        out = identify(measured, args.space, strategy=args.strategy, threshold=args.threshold,
                       noise_freq=args.noise_freq, noise_shape=args.noise_shape, executor=ex,
                       kind=args.objective, alpha=args.alpha, noise_prior=args.noise_prior,
                       noise=noise)
    return out.to_dict(), format_identification


def _bench(args):
    tqdm = _bars()

    from .perf.report import PARTS, format_report, run_report

    parts = args.only or list(PARTS)
    bar = tqdm(total=len(parts), desc="tvsid bench", unit="part", file=sys.stderr,
               disable=None)
    report = run_report(parts, progress=lambda name: bar.update(1), workers=args.workers)
    bar.close()
    return report, format_report


def _dask_args(parser):
    """Where the work runs: in-process (default) or on Dask."""
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on an existing Dask scheduler (e.g. tcp://host:8786)")
    parser.add_argument("--workers", type=_count, default=None, metavar="N",
                        help="run on a local Dask cluster of N worker processes, started "
                             "and shut down by this command")


def _noise_args(parser):
    """The stated measurement noise, which the gap diagnosis measures gaps against."""
    parser.add_argument("--noise-freq", type=_positive, default=None,
                        help="relative standard deviation of the measured frequencies "
                             "(default: the file's frequency_std, else estimated from the "
                             "data)")
    parser.add_argument("--noise-shape", type=_positive, default=None,
                        help="relative standard deviation of the mode-shape entries, of "
                             "each mode's largest (default: the file's shape_std, else "
                             "estimated)")
    parser.add_argument("--noise-prior", type=float, nargs=4, default=None,
                        metavar=("F_LO", "F_HI", "S_LO", "S_HI"),
                        help="bounds of the log-uniform prior on instrument precision that "
                             "an unstated noise level is estimated under: relative frequency "
                             "noise F_LO..F_HI and shape noise S_LO..S_HI (default 1e-4 0.1 "
                             "1e-3 0.3)")


def _replicate_args(parser):
    parser.add_argument("--replicates", nargs="+", default=None, metavar="FILE",
                        help="further measurements of the same state (same modes, same "
                             "sensors): their mean is judged, against the noise of their "
                             "scatter where the file and --noise-* give none")


def _json(parser, help="print JSON on stdout (and nothing else there)"):
    parser.add_argument("--json", action="store_true", help=help)


def _space(parser):
    parser.add_argument("--space", default="beam",
                        help="'beam' (the paper's Fig. 7 space) or a knowledge-base file")


def _threshold(what):
    def add(parser):
        parser.add_argument("--objective", default="chi2", choices=["chi2", "relative"],
                            help="chi2: each model at its best fit against the noise, with "
                                 "probabilities (default); relative: the paper's J (eq. 29) "
                                 "and --threshold")
        parser.add_argument("--alpha", type=_probability, default=0.01,
                            help=f"significance at which {what}: its fit passes the "
                                 f"chi-square test (default 0.01)")
        parser.add_argument("--threshold", type=_nonnegative, default=None,
                            help=f"--objective relative: J at or below which {what} "
                                 f"(default 0.2)")
    return add


def _plot(help, default=None, *aliases):
    def add(parser):
        parser.add_argument("--plot", *aliases, default=default, help=help)
    return add


def _demo_args(parser):
    _plot("folder the plots are written to (default ./tvsid-demo)", "tvsid-demo",
          "--plots")(parser)


def _paper_args(parser):
    parser.add_argument("item", choices=list(PAPER),
                        help="; ".join(f"{k}: {v}" for k, v in PAPER.items()))
    parser.add_argument("--trials", type=_count, default=None,
                        help="trials per structure (search: 100, fig10: 20, theory: 20)")
    _plot("folder for fig10's bar chart (default ./tvsid-paper)")(parser)


def _gap_args(parser):
    parser.add_argument("--beam", required=True, help="nominal beam spec (TOML, SI units)")
    parser.add_argument("--measured", required=True, help=MEASURED)
    parser.add_argument("--reference", default=None, metavar="REF",
                        help="a measurement of the reference state (as built, intact): the "
                             "nominal is calibrated on it and the change since then is "
                             "diagnosed from the shifts (--replicates are then the "
                             "reference's)")
    parser.add_argument("--holdout", type=_count, default=None,
                        help="held-out modes, the highest (default: a third)")
    parser.add_argument("--alpha", type=_probability, default=0.01,
                        help="significance at which a candidate's fit passes the "
                             "chi-square test (default 0.01)")
    _plot("folder for the pictures")(parser)


def _calibrate_args(parser):
    parser.add_argument("--beam", required=True, help="nominal beam spec (TOML, SI units)")
    parser.add_argument("--measured", required=True, metavar="REF",
                        help="the reference measurement: " + MEASURED)
    parser.add_argument("--out", default=None, metavar="CALIBRATED.toml",
                        help="write the calibrated beam spec (TOML), which gap --beam reads")
    parser.add_argument("--alpha", type=_probability, default=0.01,
                        help="significance at which a calibration's fit passes the "
                             "chi-square test (default 0.01)")


def _gap_bench_args(parser):
    parser.add_argument("--suite", default="independent",
                        choices=["independent", "reference", "virtual", "library"],
                        help="independent: truths of another form than every candidate, "
                             "parameters drawn, noise stated and estimated (default); "
                             "reference: changes diagnosed from a measured reference state, "
                             "beside the nominal alone; virtual: FRFs and ambient records "
                             "of 3-D solids through extraction to the diagnosis (the solids "
                             "cached under $TVSID_CACHE or ~/.cache/tvsid); library: the "
                             "effects at set strengths and places")
    parser.add_argument("--baseline", default=None, choices=["updating"],
                        help="reference suite: run sensitivity-based model updating (element "
                             "stiffness factors, Tikhonov, GCV) side by side")
    parser.add_argument("--cases", type=_count, default=None,
                        help="how many cases (independent: default 44; reference: 42; "
                             "virtual: 18; library: a seeded subset, default all)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise and the subset")


def _track_args(parser):
    _space(parser)
    parser.add_argument("--stream", required=True, nargs="+",
                        help="a measurement file, or a folder of them (sorted by name); "
                             "several: one structure each, tracked concurrently on Dask")
    parser.add_argument("--journal", default="tvsid-track.jsonl",
                        help="JSON Lines journal, one record per epoch (default "
                             "tvsid-track.jsonl; with several streams, NAME-STREAM.jsonl)")
    parser.add_argument("--resume", action="store_true",
                        help="continue after the journal's last complete record")
    parser.add_argument("--reference", default=None, metavar="REF",
                        help="a measurement of the reference state: its model is calibrated "
                             "on it and every epoch is diagnosed as a change from it")
    parser.add_argument("--reference-epochs", type=_count, default=None, metavar="N",
                        help="the first N epochs are the reference state (replicates: their "
                             "scatter gives the noise); every later one is diagnosed as a "
                             "change from them")
    _threshold("the current model is kept")(parser)


def _identify_args(parser):
    _space(parser)
    parser.add_argument("--measured", required=True, help=MEASURED)
    parser.add_argument("--strategy", default="best-first",
                        choices=["best-first", "hill-climb", "exhaustive"])
    _threshold("a model is taken as exact")(parser)


def _modes_args(parser):
    parser.add_argument("--frf", default=None, nargs="+", metavar="FILE",
                        help="UFF files of FRFs (datasets 58 or 58b; nodes from dataset 15)")
    parser.add_argument("--time", default=None, nargs="+", metavar="FILE",
                        help="ambient acceleration records: UFF files of time responses "
                             "(dataset 58, function type 1; nodes from dataset 15) or one CSV "
                             "(a time column in s, one column per sensor headed by its "
                             "position in m)")
    parser.add_argument("--direction", type=int, default=None, choices=[1, 2, 3],
                        help="the beam's transverse direction (default: the FRFs' one)")
    parser.add_argument("--out", default=None,
                        help="write the modes: .uff/.unv (datasets 15 + 55) or .json")
    _plot("folder for the stabilization chart, FRF fit and mode shapes")(parser)


def _bench_args(parser):
    from .perf.report import PARTS

    parser.add_argument("--only", nargs="+", default=None, choices=list(PARTS),
                        help="run only these parts (default: all)")
    parser.add_argument("--workers", type=_count, default=2,
                        help="workers of the local Dask cluster of the distributed part "
                             "(default 2)")


# name: (run, help, argument groups); every command takes --json
COMMANDS = {
    "demo": (_demo, "run the paper's scenario end to end with no input", [_demo_args]),
    "paper": (_paper, "reproduce the paper's tables and figures", [_paper_args]),
    "gap": (_gap, "diagnose the sim-to-real gap of a nominal beam model",
            [_gap_args, _frf_args, _noise_args, _replicate_args, _dask_args]),
    "calibrate": (_calibrate, "fit a nominal beam to a reference measurement (E, supports) "
                              "and write it as a beam spec",
                  [_calibrate_args, _frf_args, _noise_args, _replicate_args]),
    "gap-bench": (_gap_bench, "the blind withheld-effect suite of the diagnosis",
                  [_gap_bench_args, _dask_args]),
    "id-bench": (_id_bench, "the identification study: seeded cases of independent physics, "
                            "identified blind", [_id_bench_args]),
    "track": (_track, "follow a structure through a sequence of measurements",
              [_track_args, _noise_args, _frf_args, _dask_args,
               lambda p: _json(p, "one JSON line per epoch on stdout")]),
    "identify": (_identify, "identify the model of one measurement",
                 [_identify_args, _frf_args, _noise_args, _replicate_args, _dask_args]),
    "modes": (_modes, "extract modal data from measured FRFs (UFF 58/58b) or ambient "
                      "records (SSI-cov)",
              [_modes_args, _frf_args]),
    "bench": (_bench, "the performance report: every benchmark against its baseline in "
                      "the same run, and the scaling", [_bench_args]),
}


def build_parser():
    parser = _Parser(
        prog="tvsid",
        description="Identify time-varying structural dynamic systems: model form by "
                    "best-first search over frames, then parameters by equation error.")
    parser.add_argument("-v", "--verbose", action="store_true", help="log to stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (run, help, groups) in COMMANDS.items():
        command = sub.add_parser(name, help=help)
        for group in groups:
            group(command)
        if not any(a.dest == "json" for a in command._actions):
            _json(command)
        command.set_defaults(run=run)
    return parser


class _StdoutClosed(Exception):
    """Whoever read standard output has gone (``tvsid track --json | head -n 1``)."""


def _stdout(text):
    """``text`` and a line end on standard output, flushed; a reader that has gone ends
    the command quietly, a write that fails (a full disk) in one line."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        raise _StdoutClosed from None
    except OSError as exc:
        raise UsageError(f"cannot write to standard output ({exc.strerror or exc})") from None


def _silence_stdout():
    """Standard output onto /dev/null, so the interpreter's last flush raises nothing."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # not a file descriptor (a test's buffer)
        pass


def emit(result, formatter, fmt):
    """Print a command's result on stdout: JSON (``fmt`` "json"; a result object's
    ``to_dict()``) or the formatter's text.  ``result`` None: printed already."""
    if result is None:
        return
    if fmt == "json":
        data = result.to_dict() if hasattr(result, "to_dict") else result
        _stdout(json.dumps(data, indent=1, default=str))
    else:
        _stdout(formatter(result))


BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _one_blas_thread():
    """BLAS on one thread, unless the user set its thread count: the matrices are small
    (a beam's 62-400 DOFs, an SSI's Toeplitz), and a thread per core made them slower --
    an eigen-solve of 62 DOFs 1.5 times, SSI 1.3-1.6 times on 2 cores, 2.5 times when
    another job shares them (``tvsid bench --only models`` measures it side by side).
    The environment carries the limit to Dask's local workers."""
    if any(name in os.environ for name in BLAS_THREADS):
        return
    from threadpoolctl import threadpool_limits

    for name in BLAS_THREADS:
        os.environ[name] = "1"
    threadpool_limits(1, user_api="blas")


def _bars():
    """tqdm's bar class, without its monitor thread: our bars update once per case, and
    while another thread runs, a diagnosis fits its candidates on one core alone
    (:mod:`search.forked`)."""
    from tqdm import tqdm

    tqdm.monitor_interval = 0
    return tqdm


def main(argv=None):
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:  # --help, or bad arguments (one line already printed)
        return stop.code
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        stream=sys.stderr, format="%(levelname)s %(name)s: %(message)s")
    for handler in logging.getLogger().handlers:  # libraries that set their own loggers'
        handler.setLevel(logging.INFO if args.verbose else logging.WARNING)  # levels (Dask)
    _one_blas_thread()
    try:
        _band(args)
        result, formatter = args.run(args)
        emit(result, formatter, "json" if args.json else "text")
        return 0
    except KeyboardInterrupt:
        print(f"tvsid {args.command}: interrupted", file=sys.stderr)
        return 130
    except _StdoutClosed:
        _silence_stdout()
        return 141  # as a shell reports a command ended by SIGPIPE
    except Exception as exc:
        if not isinstance(exc, _input_errors()):
            raise  # a programming error stays visible
        print(f"tvsid {args.command}: {exc}", file=sys.stderr)  # bad input: one line
        return 2


# the project's own error types of bad input, by module: an error of one was raised by it,
# so it is imported already (importing them here would import numpy inside a handler,
# where a second Ctrl-C lands as a traceback)
_INPUT_ERRORS = (("frames", "FrameError"), ("models.modal", "ModalDataError"),
                 ("paramid", "ParamIdError"), ("gap.diagnose", "DiagnosisError"))


def _input_errors():
    """The project's own error types of bad input (a programming error stays visible)."""
    found = [getattr(sys.modules[m], n) for m, n in _INPUT_ERRORS
             if m in sys.modules and hasattr(sys.modules[m], n)]
    return (UsageError, *found)


if __name__ == "__main__":
    sys.exit(main())
