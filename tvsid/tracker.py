"""Following a structure through time: keep the current model while it fits, search again
when it does not, identify the parameters each epoch, and journal every epoch.

The journal is JSON Lines, one complete record per line, appended and flushed (and
fsync'ed) epoch by epoch, so a killed run loses nothing; ``resume=True`` continues after
the last complete record, and a torn last line (a kill mid-write) is cut off and redone.
"""

from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path

from search.objectives import modal_objective

from .identify import DEFAULT_THRESHOLD, describe, fit_sensors, load_space, root_of
from .pipeline import apriori_beam, identify, parameter_only

__all__ = ["Tracker", "read_journal", "track_files"]

log = logging.getLogger(__name__)


def read_journal(path):
    """(complete records, byte length of the complete part) of a JSON Lines journal."""
    path = Path(path)
    if not path.exists():
        return [], 0
    raw = path.read_bytes()
    records, good = [], 0
    for line in raw.splitlines(keepends=True):
        if not line.endswith(b"\n"):
            break  # torn: written without its newline
        try:
            records.append(json.loads(line))
        except ValueError:
            break  # torn or corrupt: everything from here is redone
        good += len(line)
    return records, good


class Tracker:
    """Holds the current model of a structure and updates it epoch by epoch.

    Parameters
    ----------
    space : str
        The model space ("beam" or a knowledge-base file).
    threshold : float
        J at or below which the current model is kept (and a searched model is exact).
    journal : path or None
        JSON Lines file the epochs are written to.
    resume : bool
        Continue an existing journal instead of starting it anew.
    executor : concurrent.futures.Executor, optional
        Where a search's children and a diagnosis's candidates are evaluated.
    """

    def __init__(self, space="beam", *, threshold=DEFAULT_THRESHOLD, strategy="best-first",
                 journal=None, resume=False, noise_freq=0.005, noise_shape=0.05,
                 executor=None):
        self.space, self.threshold, self.strategy = space, threshold, strategy
        self.executor = executor
        self.noise = {"noise_freq": noise_freq, "noise_shape": noise_shape}
        self.kb = load_space(space)
        self.current = None  # a frame: the identified model with its estimates
        self.records = []
        self.journal = None if journal is None else Path(journal)
        if self.journal is not None:
            if resume:
                self.records, good = read_journal(self.journal)
                if self.journal.exists() and good < self.journal.stat().st_size:
                    log.warning("%s: torn last record cut off; that epoch is redone",
                                self.journal)
                    with open(self.journal, "r+b") as fh:
                        fh.truncate(good)
                if self.records:
                    last = self.records[-1]
                    self._adopt(last["model"], last.get("added_mass"))
            elif self.journal.exists():
                self.journal.unlink()

    @property
    def done(self):
        """How many epochs the journal already holds (to skip when resuming)."""
        return len(self.records)

    def _adopt(self, model, added):
        """Make the identified model, with its estimated added mass, the current model: a
        child frame of the model's frame that overrides the mass and its position."""
        if "current" in self.kb:
            self.kb.delete("current")
        base = self.kb[model]
        slots = {"in_space": False}
        if added:
            slots["added_mass"] = added["mass"]
            if added.get("position") is not None:
                slots["mass_position_fraction"] = added["position"] / base.get("length")
        self.current = self.kb.create("current", [base], slots=slots)

    def step(self, measured, *, time_s=None, file=None, truth=None):
        """One epoch: returns (and journals) its record."""
        t0 = time.perf_counter()
        kept = False
        j_current = None
        if self.current is not None:
            fit_sensors(root_of(self.kb), measured)  # responses where this epoch measured
            j_current = modal_objective(measured)(self.current)
            kept = j_current <= self.threshold
        if kept:
            base = self.current.parents[0]
            boundary, added = describe(base, measured)
            beam = apriori_beam(self.current, added)
            params = parameter_only(measured, beam, truth=truth)
            out = {"model": base.name, "boundary": boundary, "added_mass": added,
                   "J": j_current, "evaluations": 1, "exact": True, "searched": False,
                   "path": [base.name]}
        else:
            if "current" in self.kb:  # expunge the previous model from the root
                self.kb.delete("current")
                self.current = None
            res = identify(measured, self.space, strategy=self.strategy,
                           threshold=self.threshold, truth=truth, kb=self.kb,
                           executor=self.executor, **self.noise)
            params = res["parameters"]
            out = {k: res[k] for k in ("model", "boundary", "added_mass", "J", "evaluations",
                                       "exact", "path")}
            out["searched"] = True
            if res.get("gap"):
                out["gap"] = {k: res["gap"][k] for k in ("effect", "location", "parameters",
                                                           "shrink_heldout")}
            out["evaluations"] += j_current is not None  # the failed check of the old model
            self._adopt(res["model"], res["added_mass"])
        record = {"epoch": len(self.records) + 1, "time": time_s, "file": file, **out,
                  "parameters": {k: float(v) for k, v in params["parameters"].items()},
                  "EF": params.get("EF"), "seconds": time.perf_counter() - t0}
        if truth is not None:
            record["truth"] = getattr(truth, "label", None)
        self._write(record)
        self.records.append(record)
        return record

    def skip(self, file, reason):
        """Record a measurement that could not be read (the run goes on)."""
        record = {"epoch": len(self.records) + 1, "file": file, "error": reason,
                  "model": None, "searched": False}
        self._write(record)
        self.records.append(record)
        return record

    def _write(self, record):
        if self.journal is None:
            return
        line = json.dumps(record, default=_plain) + "\n"
        with open(self.journal, "a", encoding="utf-8") as fh:
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())


def _plain(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return str(x)


def track_files(files, *, read, journal=None, resume=False, executor=None, on_epoch=None,
                **options):
    """Track one structure through its measurement ``files`` (in order); its records.

    ``read(path)`` gives the ModalData of a file (an unreadable one is recorded as skipped
    and the run goes on); ``options`` go to :class:`Tracker`.  A module-level function, so
    a whole structure can be one task on a Dask worker (the journal is then written where
    the worker runs).  ``on_epoch(record, path)`` is called after each epoch.
    """
    from models.modal import ModalDataError

    tracker = Tracker(journal=journal, resume=resume, executor=executor, **options)
    out = []
    for path in list(files)[tracker.done:]:
        try:
            measured = read(path)
        except (ModalDataError, OSError) as exc:
            rec = tracker.skip(str(path), str(exc))
        else:
            rec = tracker.step(measured, file=str(path))
        out.append(rec)
        if on_epoch is not None:
            on_epoch(rec, path)
    return out
