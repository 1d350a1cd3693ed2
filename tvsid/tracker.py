"""Following a structure through time: keep the current model while it fits, search again
when it does not, identify the parameters each epoch, and journal every epoch.

The journal is the user's record of a structure's history and is treated like a database
file.  It is JSON Lines: a header record that identifies the run (stream folders, the
measurement files with size and SHA-256, the model space, strategy and options), then one
complete record per epoch, appended, flushed and fsync'ed, so a killed run loses nothing.
A tracker holds an exclusive lock (fcntl) on its journal while it runs; a second one is
refused.  ``resume=True`` continues after the last complete record, and only a journal
whose header is this run's: a file that is not a tvsid journal, or one of another stream
or other options, is refused and never modified.  A torn last line (a kill mid-write) is
cut off and redone, unless it is the header: a complete header whose line end is missing is
completed (a header cut inside is no journal, and refused); a corrupt, duplicated or
out-of-order record anywhere else is an error that names its line.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import logging
import math
import os
import time
from dataclasses import replace
from pathlib import Path

from models.measured.bending import set_aside
from paramid import ParamIdError
from search.stats import ALPHA, Noise

from .errors import JournalError
from .modelid import (
    DEFAULT_THRESHOLD,
    Estimate,
    check_sensors,
    load_space,
    objective_for,
    root_of,
    space_net,
)
from .pipeline import identify, parameter_only

# what an epoch's record holds of its model identification (with "searched")
RECORD_KEYS = ("model", "boundary", "added_mass", "J", "evaluations", "exact", "path",
               "equivalent", "searched", "noise", "chi2", "dof", "p_value", "probabilities",
               "fit_evaluations", "testable", "untestable_reason")

__all__ = ["Journal", "Tracker", "file_identity", "read_journal", "track_files"]

log = logging.getLogger(__name__)

FORMAT = 1  # the journal format: the header's "tvsid_journal"


def file_identity(path):
    """{"name", "size", "sha256"} of a measurement file, as the journal records it."""
    path = Path(path)
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return {"name": path.name, "size": path.stat().st_size, "sha256": digest.hexdigest()}


def _identity(header):
    """What must be equal for a journal to be continued by this run (files aside)."""
    return {k: v for k, v in header.items() if k not in ("created", "files")}


def _lines(path):
    """(line number, bytes) of the file's lines, and the byte length of its complete ones."""
    lines = list(enumerate(Path(path).read_bytes().splitlines(keepends=True), 1))
    return lines, sum(len(line) for _, line in lines if line.endswith(b"\n"))


def _parse_journal(path):
    """(header, epoch records, byte length of the complete part) of a tvsid journal;
    JournalError naming the line for anything else.  A last line without its newline
    (torn by a kill mid-write) is left out of the complete part."""
    lines, good = _lines(path)
    if not lines:
        raise JournalError(f"{path}: empty file, not a tvsid journal (it is left as it is)")
    records = []
    for n, line in lines:
        torn = not line.endswith(b"\n")
        try:
            rec = json.loads(line)
        except (ValueError, RecursionError):
            if torn and n > 1:
                break  # a kill mid-write: this epoch is redone
            rec = None
        if n == 1:
            if not (isinstance(rec, dict) and rec.get("tvsid_journal") == FORMAT):
                raise JournalError(f"{path}: line 1 is not the header of a tvsid journal, so "
                                   f"this is not a tvsid journal (it is left as it is)")
            header = rec
            continue
        if torn:  # complete JSON but no newline: still torn, redone
            break
        if not isinstance(rec, dict):
            raise JournalError(f"{path}: line {n}: not a journal record (a JSON object), got "
                               f"{line[:60]!r}")
        epoch = rec.get("epoch")
        want = len(records) + 1
        if isinstance(epoch, bool) or not isinstance(epoch, int) or epoch != want:
            what = ("a record of epoch " + str(epoch) + " again (duplicated)"
                    if isinstance(epoch, int) and not isinstance(epoch, bool) and epoch < want
                    else f"epoch {epoch!r} where epoch {want} belongs")
            raise JournalError(f"{path}: line {n}: {what}; the journal is not in order")
        _check_record(rec, path, n)
        records.append(rec)
    return header, records, good


def _check_record(rec, path, n):
    """The fields a resumed tracker reads back: model (or an error) and added mass."""
    if "error" in rec:
        return
    if not isinstance(rec.get("model"), str):
        raise JournalError(f"{path}: line {n}: epoch {rec.get('epoch')} has no model (a name) "
                           f"and no error")
    added = rec.get("added_mass")
    if added is None:
        return
    def number(x):
        return isinstance(x, int | float) and not isinstance(x, bool)

    if not (isinstance(added, dict) and number(added.get("mass"))
            and (added.get("position") is None or number(added["position"]))):
        raise JournalError(f"{path}: line {n}: epoch {rec['epoch']}: added_mass must be "
                           f'{{"mass": kg, "position": m or null}}, got {json.dumps(added)}')


def read_journal(path):
    """(epoch records, byte length of the complete part) of a tvsid journal; ([], 0) when
    there is no file.  Raises JournalError for a file that is not one, naming the line."""
    path = Path(path)
    if not path.exists():
        return [], 0
    _, records, good = _parse_journal(path)
    return records, good


class Journal:
    """An open, locked journal of one run (see the module docstring).

    ``header`` identifies the run; with ``resume`` an existing journal must carry the same
    identity, and the files it journaled must still be the first of ``header["files"]``
    (more may have arrived since).  Without ``resume`` an existing file is refused.
    """

    def __init__(self, path, header, *, resume=False):
        self.path = Path(path)
        self.records = []
        if self.path.exists() and not self.path.is_file():  # a FIFO: never opened
            raise JournalError(f"{self.path}: not a regular file (a folder, a FIFO or a "
                               f"device); a journal is a file")
        if self.path.exists() and not resume:
            raise JournalError(f"{self.path}: exists; --resume continues it (if it is this "
                               f"run's journal), or give another --journal to start anew")
        if not self.path.parent.is_dir():
            raise JournalError(f"{self.path}: the folder {self.path.parent} does not exist")
        existed = self.path.exists()
        if existed:
            self._validate(header)  # before anything is opened for writing
        try:
            self._fh = open(self.path, "ab")
        except OSError as exc:
            raise JournalError(f"{self.path}: cannot write ({exc.strerror})") from None
        try:
            fcntl.flock(self._fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._fh.close()
            raise JournalError(f"{self.path}: locked by another tracker running now; one "
                               f"journal takes one tracker at a time") from None
        try:
            if existed:  # again under the lock: the file is what was checked
                self.records, good = self._validate(header)
                size = self.path.stat().st_size
                if good == 0 and size:  # the header alone, its newline torn off: this
                    self._fh.write(b"\n")  # run's (validated), so completed, never cut
                    self._fh.flush()
                    os.fsync(self._fh.fileno())
                    log.warning("%s: the header's line end was torn off; completed",
                                self.path)
                elif good < size:
                    log.warning("%s: torn last record cut off; that epoch is redone",
                                self.path)
                    os.truncate(self.path, good)
            elif os.fstat(self._fh.fileno()).st_size:  # made by another run meanwhile
                existed = True  # theirs: never removed, never written
                raise JournalError(f"{self.path}: another tracker created this journal "
                                   f"while this one started; it is left as it is")
            else:
                self._append(header | {"created": time.strftime("%Y-%m-%dT%H:%M:%S%z")})
        except BaseException:
            self.close()
            if not existed:
                self.path.unlink(missing_ok=True)
            raise
        self.created = not existed

    def _validate(self, header):
        theirs, records, good = _parse_journal(self.path)
        if _identity(theirs) != _identity(header):
            diff = sorted(k for k in set(_identity(theirs)) | set(_identity(header))
                          if theirs.get(k) != header.get(k))
            raise JournalError(f"{self.path}: the journal of another run (its {', '.join(diff)} "
                               f"differ from this run's); it is left as it is")
        files = header.get("files")
        if files is not None:
            for n, rec in enumerate(records, 1):
                if n > len(files):
                    raise JournalError(f"{self.path}: resuming after epoch {len(records)} of "
                                       f"{len(files)}: the journal holds more epochs than "
                                       f"the stream has files")
                if rec.get("source") != files[n - 1]:
                    raise JournalError(f"{self.path}: epoch {n} was {rec.get('file')!r} with "
                                       f"other contents than the stream's file "
                                       f"{files[n - 1]['name']!r} now; the stream changed")
        return records, good

    @property
    def done(self):
        return len(self.records)

    def append(self, record):
        self._append(record)
        self.records.append(record)

    def _append(self, record):
        line = (json.dumps(record, default=_plain) + "\n").encode("utf-8")
        size = os.fstat(self._fh.fileno()).st_size
        try:
            self._fh.write(line)
            self._fh.flush()
            os.fsync(self._fh.fileno())
        except OSError as exc:  # a full disk, say: the journal stays as it was, resumable
            try:
                self._fh = _reopened(self._fh, self.path)
                os.truncate(self.path, size)
            except OSError:
                pass  # a torn last line, which --resume redoes
            raise JournalError(f"{self.path}: cannot write the journal ({exc.strerror or exc});"
                               f" tracking stopped after epoch {len(self.records)}, and "
                               f"--resume continues it") from None

    def close(self):
        if not self._fh.closed:
            self._fh.close()  # releases the lock

    def discard(self):
        """Close and remove a journal this run created (nothing was tracked)."""
        self.close()
        if self.created:
            self.path.unlink(missing_ok=True)


class Tracker:
    """Holds the current model of a structure and updates it epoch by epoch.

    Parameters
    ----------
    space : str
        The model space ("beam" or a knowledge-base file).
    threshold : float
        J at or below which the current model is kept (and a searched model is exact).
    journal : path, Journal or None
        Where the epochs are written: a :class:`Journal`, or a path (opened as one with
        this tracker's options as the run's identity).
    resume : bool
        Continue an existing journal (of this run) instead of starting one.
    run : dict, optional
        What else identifies the run in the journal's header (``streams``, ``files``).
    executor : concurrent.futures.Executor, optional
        Where a search's children and a diagnosis's candidates are evaluated.

    A tracker with a journal holds its lock until :meth:`close` (or the end of a
    ``with`` block).
    """

    def __init__(self, space="beam", *, threshold=DEFAULT_THRESHOLD, strategy="best-first",
                 journal=None, resume=False, noise_freq=None, noise_shape=None,
                 run=None, executor=None, kind="chi2", alpha=ALPHA, noise_prior=None,
                 reference=None, reference_epochs=None):
        threshold = DEFAULT_THRESHOLD if threshold is None else threshold
        if reference is not None and reference_epochs:
            raise ValueError("a reference measurement or reference epochs, not both")
        self.reference, self.reference_epochs = reference, reference_epochs or 0
        self.noise_prior = noise_prior
        self.change = None  # (nominal beam, reference ModalData, its Noise, Calibration)
        self._reference_seen = []  # the reference epochs' measurements, in order
        self._kept = []  # the epochs the current model was identified at and kept over
        self.space, self.threshold, self.strategy = space, threshold, strategy
        self.kind, self.alpha = kind, alpha
        self.executor = executor
        self.noise = {"noise_freq": noise_freq, "noise_shape": noise_shape}
        if noise_prior is not None:  # in the journal's header only when stated
            self.noise["noise_prior"] = noise_prior.to_dict()
        # unstated noise is estimated at the first searched epoch and carried on
        # (Evidence.carry)
        self.objective = objective_for(kind, threshold=threshold, alpha=alpha,
                                       noise_freq=noise_freq, noise_shape=noise_shape,
                                       noise_prior=noise_prior)
        self.kb = load_space(space)
        self.net = space_net(self.kb)
        self.current = None  # an Estimate: the identified model at its estimated values
        self.records = []
        if journal is not None and not isinstance(journal, Journal):
            journal = Journal(journal, self.header(**(run or {})), resume=resume)
        self.journal = journal
        if journal is not None:
            self.records = list(journal.records)
            good = [r for r in self.records if "error" not in r]
            if good:  # the last epoch that identified a model (skips and failures aside)
                last = good[-1]
                if last["model"] not in self.kb:
                    journal.close()
                    raise JournalError(f"{journal.path}: epoch {last['epoch']}'s model "
                                       f"{last['model']!r} is not in the model space "
                                       f"{space!r}")
                self._adopt(last["model"], last.get("added_mass"))
                self._resume_noise(good)
        if reference is not None:  # the reference state: identified, then calibrated on
            self._calibrate([reference])

    def _resume_noise(self, good):
        """The estimated noise a journal's earlier epochs carried."""
        for r in good:
            n = r.get("noise")
            src = n.get("sources") if isinstance(n, dict) else None
            # "estimated": a journal written before the instrument prior, the same meaning
            src = {k: "prior" if v == "estimated" else v for k, v in src.items()} \
                if isinstance(src, dict) else src
            if (isinstance(src, dict) and "prior" in src.values()
                    and isinstance(n.get("freq"), int | float)
                    and isinstance(n.get("shape"), int | float)):
                self.objective.carried = Noise(float(n["freq"]), float(n["shape"]),
                                               src.get("freq", "prior"),
                                               dof=n.get("dof"), model=n.get("model"),
                                               shape_source=src.get("shape"))
                return

    def header(self, **run):
        """The journal header of this tracker's run (``run``: streams, files, the
        reference file, ...)."""
        extra = {"reference_epochs": self.reference_epochs} if self.reference_epochs else {}
        return {"tvsid_journal": FORMAT, **run, "space": str(self.space),
                "strategy": self.strategy, "objective": self.kind, "alpha": self.alpha,
                "threshold": self.threshold, **self.noise, **extra}

    def _calibrate(self, measurements):
        """The reference state fixed: its measurements (replicates when several: their
        mean, with the noise of their scatter) identified in the space, the model's beam
        calibrated on them (:func:`gap.reference.calibrate`); the Calibration."""
        from gap.reference import calibrate
        from search.noise import replicate_noise

        ref, noise = (measurements[0], None) if len(measurements) == 1 else \
            replicate_noise(measurements)
        if self.current is None or len(measurements) > 1 or self.reference is not None:
            res = identify(ref, self.space, strategy=self.strategy, kb=self.kb,
                           executor=self.executor, objective=self.objective, alpha=self.alpha,
                           diagnose_gap=False, **self.noise)
            nominal = res.apriori_beam
            if self.current is None:
                self._adopt(res.model, res.added_mass)
        else:
            nominal = self.current.beam(self.kb)
        cal = calibrate(nominal, ref, noise=noise, alpha=self.alpha,
                        noise_prior=self.noise_prior, noise_freq=self.noise["noise_freq"],
                        noise_shape=self.noise["noise_shape"])
        self.change = (nominal, ref, noise, cal)
        return cal

    def prime(self, measurements):
        """The reference epochs of a resumed run, read again (the journal holds what they
        gave, not the measurements): the calibration made again from them."""
        if self.reference_epochs and len(measurements) >= self.reference_epochs:
            self._calibrate(list(measurements)[:self.reference_epochs])

    def _changed(self, measured):
        """The change of ``measured`` since the reference, as an epoch records it."""
        from gap.reference import diagnose_calibrated

        _, ref, noise, cal = self.change  # calibrated once, at the reference
        d = diagnose_calibrated(cal, measured, ref, noise=noise, alpha=self.alpha,
                                noise_prior=self.noise_prior,
                                noise_freq=self.noise["noise_freq"],
                                noise_shape=self.noise["noise_shape"],
                                executor=self.executor).to_dict()
        return {k: d[k] for k in ("effect", "location", "location_interval", "parameters",
                                  "uncertainty", "probabilities", "equivalent", "p_value",
                                  "testable", "untestable_reason", "location_likelihood",
                                  "noise")}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        if self.journal is not None:
            self.journal.close()

    @property
    def done(self):
        """How many epochs the journal already holds (to skip when resuming)."""
        return len(self.records)

    def _adopt(self, model, added):
        """Make the identified model, at its estimated added mass, the current model (a
        value: nothing is written into the knowledge base)."""
        self.current = Estimate(model, added)

    def step(self, measured, *, time_s=None, file=None, truth=None, source=None):
        """One epoch: returns (and journals) its record.

        The current model is judged at its best fit to this measurement (``kind="chi2"``;
        with the paper's threshold objectives, at the heuristics' estimate of its added
        mass), and a kept epoch's J, model and parameter identification all come from
        that one fit."""
        if measured.shapes is None or measured.positions is None:  # before any change
            raise ParamIdError(f"{measured.source}: tracking identifies the parameters "
                               f"each epoch and needs mode shapes at known positions")
        t0 = time.perf_counter()
        measured, aside = set_aside(measured)  # only bending modes: torsion by the offsets
        kept, checked, checks = False, None, 0
        if self.current is not None:
            check_sensors(root_of(self.kb), measured)
            kept, checked = self.objective.check(self.kb, self.net, self.current, measured,
                                                 self.strategy)
            checks = checked.evaluations
        if kept:
            res = checked
            self.current = Estimate(res.model, res.added_mass)
            estimate = parameter_only(measured, self.current.beam(self.kb), truth=truth)
            gap = None
        else:
            res = identify(measured, self.space, strategy=self.strategy, truth=truth,
                           kb=self.kb, executor=self.executor, objective=self.objective,
                           alpha=self.alpha, **self.noise)
            estimate, gap = res.estimate, res.gap
            self.objective.carry(res)
            self._adopt(res.model, res.added_mass)
        self._kept = [*self._kept, measured] if kept else [measured]
        self._replicates()
        out = {k: getattr(res, k) for k in RECORD_KEYS}
        out["outside_space"] = bool(getattr(res, "outside_space", False))
        out["set_aside"] = aside
        out["evaluations"] = res.evaluations + (checks if not kept else 0)
        if gap is not None:
            g = gap.to_dict()
            out["gap"] = {k: g[k] for k in ("effect", "location", "parameters",
                                            "shrink_heldout")}
        record = {"epoch": len(self.records) + 1, "time": time_s, "file": file, **out,
                  "parameters": {k: float(v) for k, v in estimate.parameters.items()},
                  "EF": estimate.EF, "seconds": time.perf_counter() - t0}
        for key in ("M_error", "K_error", "frequency_error", "mac_min"):  # against a truth
            if key in estimate.errors:
                record[key] = estimate.errors[key]
        if source is not None:
            record["source"] = source
        if truth is not None:
            record["truth"] = getattr(truth, "label", None)
        epoch = record["epoch"]
        if self.reference_epochs and epoch <= self.reference_epochs:
            self._reference_seen.append(measured)
            record["reference"] = True
            if epoch == self.reference_epochs:
                record["calibration"] = self._calibrate(self._reference_seen).to_dict()
        elif self.change is not None:
            if self.reference is not None and epoch == 1:
                record["calibration"] = self.change[3].to_dict()
            record["change"] = self._changed(measured)
        return self._record(record)

    def _replicates(self):
        """The epochs a model is kept over are replicates of one state (a model found
        again by a search may be at other parameters: it starts a new run): with two or
        more
        and no noise in the files or stated, their scatter (free of every model) is the
        instrument's noise for the epochs after (:func:`search.noise.replicate_noise`;
        one measurement's: sqrt(R) times their mean's).  Epochs that are not of one state
        (other modes or sensors) give none."""
        from search.noise import StatsError, replicate_noise

        if self.kind != "chi2" or len(self._kept) < 2 or any(
                v is not None for v in (self.noise["noise_freq"], self.noise["noise_shape"])):
            return
        try:
            _, mean = replicate_noise(self._kept)
        except StatsError:
            return
        root = math.sqrt(mean.count)
        self.objective.carried = replace(
            mean, freq=mean.freq * root, shape=None if mean.shape is None else
            mean.shape * root, count=None, prior=self.objective.prior or mean.prior)

    def skip(self, file, reason, *, status="unreadable", source=None):
        """Record a measurement that could not be read, or whose epoch failed (``status``
        "failed"); the run goes on, and the current model stays."""
        record = {"epoch": len(self.records) + 1, "file": file, "error": reason,
                  "status": status, "model": None, "searched": False}
        if source is not None:
            record["source"] = source
        return self._record(record)

    def _record(self, record):
        if self.journal is not None:
            self.journal.append(record)
        self.records.append(record)
        return record


def _reopened(fh, path):
    """``fh`` (whose buffer holds a write that failed) closed without flushing it, and
    ``path`` opened again for appending, under the lock again."""
    try:
        os.close(fh.fileno())  # the descriptor, not the buffered object: nothing flushed
    except OSError:
        pass
    try:
        fh.close()
    except OSError:
        pass
    new = open(path, "ab")
    fcntl.flock(new.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    return new


def _plain(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return str(x)


def track_files(files, *, read, journal=None, resume=False, executor=None, on_epoch=None,
                on_resume=None, streams=None, reference=None, **options):
    """Track one structure through its measurement ``files`` (in order); its records.

    ``read(path)`` gives the ModalData of a file.  An unreadable file is recorded as
    skipped, and a measurement whose epoch fails (an error in identification) as a failed
    epoch with its reason; the run goes on.  When no file could be read at all, a
    ``UsageError`` says so (and a journal this run created is removed).  ``options`` go
    to :class:`Tracker`; ``streams`` (the folders given) go into
    the journal's header with every file's size and hash; so does ``reference`` (a file
    of the reference state: every epoch is then diagnosed as a change from it,
    ``reference_epochs=N`` in ``options``: from the first N epochs).  A module-level
    function, so a
    whole structure can be one task on a Dask worker (the journal is then written where
    the worker runs).  ``on_epoch(record, path)`` is called after each epoch, and
    ``on_resume(done, total)`` once when a journal is continued after ``done`` epochs.
    """
    from models.modal import ModalDataError

    from .errors import UsageError

    files = [Path(f) for f in files]
    identities = [file_identity(f) for f in files]
    run = {"streams": [str(Path(s).resolve()) for s in streams or []], "files": identities}
    if reference is not None:
        run["reference"] = file_identity(reference)
        options["reference"] = read(Path(reference))
    tracker = Tracker(executor=executor, journal=journal, resume=resume, run=run, **options)
    out, reasons = [], []
    if tracker.done and on_resume is not None:
        on_resume(tracker.done, len(files))
    if tracker.done and tracker.reference_epochs:  # the calibration made again
        tracker.prime([read(f) for f in files[:min(tracker.done, tracker.reference_epochs)]])
    with tracker:
        for path, source in list(zip(files, identities, strict=True))[tracker.done:]:
            try:
                measured = read(path)
            except (ModalDataError, OSError) as exc:
                rec = tracker.skip(str(path), str(exc), source=source)
                reasons.append(str(exc))
            else:
                try:
                    rec = tracker.step(measured, file=str(path), source=source)
                except JournalError:  # the journal cannot be written: the run stops
                    raise
                except Exception as exc:  # noqa: BLE001 - one epoch's failure, journaled
                    log.error("%s: epoch failed: %s: %s", path, type(exc).__name__, exc)
                    rec = tracker.skip(str(path), f"{type(exc).__name__}: {exc}",
                                       status="failed", source=source)
            out.append(rec)
            if on_epoch is not None:
                on_epoch(rec, path)
        if out and all("error" in r for r in tracker.records):
            if tracker.journal is not None:
                tracker.journal.discard()
            where = ", ".join(map(str, streams)) if streams else files[0].parent
            first = reasons[0] if reasons else out[0]["error"]
            raise UsageError(f"{where}: no file of the stream could be read ({len(out)} "
                             f"tried; {files[0].name}: {first})")
    return out
