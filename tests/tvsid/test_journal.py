"""The tracker journal treated as the user's database: identified, locked, never modified
unless it is this run's, errors that name the line, failed epochs journaled."""

import json
import os
import stat
from functools import partial

import numpy as np
import pytest

from models.beam import Beam
from models.measured.io import read_modal, write_modal
from models.modal import corrupt
from models.space import PAPER_BEAM, SENSOR_FRACTIONS
from models.transfer import transfer_modal_data
from search.stats import MODEL_PRECISION, residuals
from tvsid.errors import JournalError, UsageError
from tvsid.tracker import Journal, Tracker, read_journal, track_files

READ = partial(read_modal)


def _measured(beam, seed):
    x = np.asarray(SENSOR_FRACTIONS) * beam.length
    return corrupt(transfer_modal_data(beam, 5, x), 2, seed=seed)


def _off(spec):
    """The paper's beam off the prototype's values: E 0.4% up."""
    return Beam(**(spec | {"youngs_modulus": spec["youngs_modulus"] * 1.004}))


@pytest.fixture
def stream(tmp_path):
    # off the prototype's values: E 0.4% up, a 0.12 kg tip mass (the prototype's is 0.1)
    base = _off(PAPER_BEAM)
    d = tmp_path / "bridge"
    d.mkdir()
    for i, b in enumerate([base, base, base.with_mass(base.length, 0.12)]):
        write_modal(_measured(b, seed=i), d / f"e{i}.json")
    return d


def _files(d):
    return sorted(p for p in d.iterdir())


def _track(d, journal, **options):
    return track_files(_files(d), read=READ, journal=journal, streams=[d], **options)


def _lines(path):
    return path.read_text().splitlines(keepends=True)


def test_header_identifies_the_run(stream, tmp_path):
    j = tmp_path / "j.jsonl"
    _track(stream, j)
    header = json.loads(_lines(j)[0])
    assert header["tvsid_journal"] == 1 and header["streams"] == [str(stream.resolve())]
    assert [f["name"] for f in header["files"]] == ["e0.json", "e1.json", "e2.json"]
    assert all(len(f["sha256"]) == 64 and f["size"] > 0 for f in header["files"])
    assert header["space"] == "beam" and header["strategy"] == "best-first"
    assert {"threshold", "noise_freq", "noise_shape", "created"} <= set(header)


@pytest.mark.parametrize("change", ["stream", "threshold"])
def test_resume_of_another_runs_journal_is_refused_and_leaves_it(stream, tmp_path, change):
    j = tmp_path / "j.jsonl"
    _track(stream, j)
    before = j.read_bytes()
    if change == "stream":
        other = tmp_path / "mast"
        other.mkdir()
        for p in _files(stream):
            (other / p.name).write_bytes(p.read_bytes())
        with pytest.raises(JournalError, match="another run .*streams"):
            _track(other, j, resume=True)
    else:
        with pytest.raises(JournalError, match="another run .*threshold"):
            _track(stream, j, resume=True, threshold=0.1)
    assert j.read_bytes() == before


def test_a_file_that_is_not_a_journal_is_never_modified(stream, tmp_path):
    m = tmp_path / "measurement.json"  # was truncated to 0 bytes by --resume
    m.write_text(json.dumps({"frequencies_hz": [1.0, 2.0]}))
    before = m.read_bytes()
    with pytest.raises(JournalError, match="not a tvsid journal"):
        _track(stream, m, resume=True)
    with pytest.raises(JournalError, match="exists"):
        _track(stream, m)
    assert m.read_bytes() == before


def test_two_trackers_cannot_write_one_journal(stream, tmp_path):
    j = tmp_path / "j.jsonl"
    with Tracker(journal=j) as first:
        with pytest.raises(JournalError, match="locked by another tracker"):
            Tracker(journal=j, resume=True)
        assert first.journal is not None
    Tracker(journal=j, resume=True).close()  # free again once the first is closed


def test_resume_after_a_skipped_last_record(stream, tmp_path):
    """A run whose last file was unreadable resumes (it failed forever with "no frame
    named None"), adopting the last model that was identified."""
    j = tmp_path / "j.jsonl"
    (stream / "e3.json").write_text("not json")
    records = _track(stream, j)
    assert records[-1]["status"] == "unreadable"
    base = _off(PAPER_BEAM).with_mass(PAPER_BEAM["length"], 0.12)
    write_modal(_measured(base, seed=9), stream / "e4.json")  # a new epoch arrives
    more = _track(stream, j, resume=True)
    assert [r["epoch"] for r in more] == [5] and more[0]["model"] == "cantilever_tip_mass"
    assert not more[0]["searched"]  # the adopted model (epoch 3's) is kept


@pytest.mark.parametrize("damage,message", [
    ("duplicate", r"line 3: a record of epoch 1 again \(duplicated\)"),
    ("corrupt", r"line 3: not a journal record"),
    ("order", r"line 3: epoch 3 where epoch 2 belongs"),
    ("no model", r"line 3: epoch 2 has no model"),
    ("mass", r"line 4: epoch 3: added_mass must be"),
])
def test_damaged_middle_records_are_errors_naming_the_line(stream, tmp_path, damage, message):
    j = tmp_path / "j.jsonl"
    _track(stream, j)
    lines = _lines(j)
    recs = [json.loads(x) for x in lines]
    if damage == "duplicate":
        lines[2] = lines[1]
    elif damage == "corrupt":
        lines[2] = '[1, 2]\n'
    elif damage == "order":
        lines[2] = json.dumps(recs[2] | {"epoch": 3}) + "\n"
    elif damage == "no model":
        lines[2] = json.dumps({k: v for k, v in recs[2].items() if k != "model"}) + "\n"
    else:
        lines[3] = json.dumps(recs[3] | {"added_mass": {"mass": "heavy",
                                                        "position": 1.2}}) + "\n"
    j.write_text("".join(lines))
    before = j.read_bytes()
    with pytest.raises(JournalError, match=message):
        _track(stream, j, resume=True)
    with pytest.raises(JournalError, match=message):
        read_journal(j)
    assert j.read_bytes() == before  # reported, not cut or re-run


def test_more_epochs_than_files_and_a_changed_stream_are_errors(stream, tmp_path):
    j = tmp_path / "j.jsonl"
    _track(stream, j)
    with pytest.raises(JournalError, match="resuming after epoch 3 of 2"):
        track_files(_files(stream)[:2], read=READ, journal=j, streams=[stream], resume=True)
    first = _files(stream)[0]
    first.write_text(first.read_text().replace("]", ", 0.0]", 1))
    with pytest.raises(JournalError, match="epoch 1 .* the stream changed"):
        _track(stream, j, resume=True)


def test_a_crashing_epoch_is_journaled_as_failed_and_tracking_goes_on(stream, tmp_path):
    """Sensors beyond the beam's end make identification raise: that epoch is failed,
    with its reason, and the next one is tracked."""
    bad = json.loads((stream / "e1.json").read_text())
    bad["positions"] = [x * 3 for x in bad["positions"]]
    (stream / "e1.json").write_text(json.dumps(bad))
    j = tmp_path / "j.jsonl"
    records = _track(stream, j)
    assert records[1]["status"] == "failed" and "outside the beam" in records[1]["error"]
    assert [r["model"] for r in records] == ["cantilever", None, "cantilever_tip_mass"]
    on_disk, _ = read_journal(j)
    assert on_disk[1]["status"] == "failed" and len(on_disk) == 3


def test_nothing_readable_is_an_error_and_leaves_no_journal(tmp_path):
    d = tmp_path / "s"
    d.mkdir()
    (d / "a.json").write_text("{")
    j = tmp_path / "j.jsonl"
    with pytest.raises(UsageError, match="no file of the stream could be read"):
        _track(d, j)
    assert not j.exists()


def test_a_kept_epoch_is_judged_on_its_own_estimate(stream, tmp_path):
    """J, model and parameters of a kept epoch come from one estimate: J recomputed on
    the model with the recorded added mass is the recorded J (it was the previous
    epoch's estimate's J beside this epoch's identification)."""
    base = _off(PAPER_BEAM)  # and masses off the prototype's 0.1 kg
    ms = [_measured(base.with_mass(base.length, m), seed=s) for s, m in
          [(1, 0.11), (2, 0.16)]]
    with Tracker() as t:
        t.step(ms[0])
        rec = t.step(ms[1])
        assert rec["model"] == "cantilever_tip_mass" and not rec["searched"]
        probe = t.kb.create("probe", ["cantilever_tip_mass"],
                            slots={"added_mass": rec["added_mass"]["mass"], "in_space": False})
        # J is the chi-square of the model at the recorded mass, in the recorded noise
        e_f, e_s = residuals(ms[1], probe.send("respond_at", ms[1].positions, ms[1].n_modes))
        noise = rec["noise"]
        sf = np.hypot(noise["freq"], MODEL_PRECISION)  # the models' own precision beside it
        chi2 = np.sum((e_f / sf) ** 2) + np.sum((e_s / noise["shape"]) ** 2)
        assert chi2 == pytest.approx(rec["J"], rel=1e-9) and rec["J"] == rec["chi2"]
        assert rec["added_mass"]["mass"] == pytest.approx(0.16, rel=0.25)


def test_files_written_keep_the_users_umask(stream, tmp_path):
    old = os.umask(0o027)
    try:
        write_modal(_measured(Beam(**PAPER_BEAM), 1), tmp_path / "m.json")
        Journal(tmp_path / "j.jsonl", {"tvsid_journal": 1}).close()
    finally:
        os.umask(old)
    for name in ("m.json", "j.jsonl"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o640  # mkstemp gave 0600


def test_a_journal_another_tracker_creates_meanwhile_is_left_alone(tmp_path, monkeypatch):
    """The file did not exist when checked, but another run wrote its journal before this
    one opened and locked it: refused, and that journal is left byte for byte (this run's
    header would have been appended to it)."""
    import builtins

    import tvsid.tracker as tracker

    j = tmp_path / "j.jsonl"
    theirs = json.dumps({"tvsid_journal": 1, "space": "elsewhere"}) + "\n"

    def racing_open(path, mode="r", *args, **kwargs):
        if str(path) == str(j) and mode == "ab" and not j.exists():
            j.write_text(theirs)  # the other run, between the check and the open
        return builtins.open(path, mode, *args, **kwargs)

    monkeypatch.setattr(tracker, "open", racing_open, raising=False)
    with pytest.raises(JournalError, match="another tracker created this journal"):
        Journal(j, {"tvsid_journal": 1, "space": "beam"})
    assert j.read_text() == theirs


def test_a_header_whose_line_end_was_torn_off_is_completed_not_cut(stream, tmp_path):
    # --resume cut the newline-less header as a torn record, wrote epochs without it,
    # and every later --resume refused the file as no journal
    j = tmp_path / "j.jsonl"
    full = _track(stream, j)
    header = _lines(j)[0]
    j.write_text(header.rstrip("\n"))  # killed right after the header, before its "\n"
    more = _track(stream, j, resume=True)
    assert [r["epoch"] for r in more] == [1, 2, 3]
    assert _lines(j)[0] == header and len(_lines(j)) == 4
    assert [r["model"] for r in more] == [r["model"] for r in full]
    assert _track(stream, j, resume=True) == []  # and it goes on resuming
    j.write_text(header[: len(header) // 2])  # cut inside: no header, no journal
    with pytest.raises(JournalError, match="not a tvsid journal"):
        _track(stream, j, resume=True)
    assert j.read_text() == header[: len(header) // 2]
