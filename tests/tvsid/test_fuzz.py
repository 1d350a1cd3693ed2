"""Seeded mutation fuzzing of the input files: a JSON and a UFF 55 of modes, a UFF 58 of FRFs
and a beam TOML, each mutated a hundred ways (a line deleted, duplicated, swapped or
blanked; a number replaced by 0, -1, 1e308, NaN, a word, nothing, or scaled; the file cut
at a byte; a character changed).

What must hold for every mutant, read the way the command line reads it:
- it is refused with one of the project's input errors (one line naming the file), or
- it is read whole: the same number of modes, sensors, FRFs and lines as the original
  (no dataset, record or sensor dropped in silence), and where the mutation touched no
  number the very same data (a blank or reordered text line is its documented equivalent).
A beam is also put to the plausibility gate of the diagnosis.  Any other exception fails.
A seeded subset of the mutants that were read runs through the whole command: exit 0, or
exit 2 with one line, and never a traceback.
"""

import re
import warnings
from collections import Counter

import numpy as np
import pytest

from frames import KnowledgeBaseError
from gap.diagnose import DiagnosisError, check_nominal
from models.beam import Beam, assemble
from models.measured.frf import frf_of, rayleigh, read_frf, write_frf
from models.measured.io import read_beam, read_modal, write_modal
from models.modal import ModalDataError, corrupt
from models.transfer import transfer_modal_data
from tests.tvsid.test_gap_cli import SPEC
from tvsid.cli import main

N = 100  # mutants per file
NUMBER = re.compile(rb"-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")
REPLACEMENTS = [b"0", b"-1", b"1e308", b"NaN", b"abc", b"", b"x1000", b"x1.001", b"7"]


def mutate(data, rng):
    """One seeded mutation of ``data`` (bytes): (kind, mutated bytes)."""
    lines = data.split(b"\n")
    kind = rng.choice(["delete", "duplicate", "swap", "blank", "number", "number", "number",
                       "cut", "char"])
    i = int(rng.integers(len(lines)))
    if kind == "delete":
        del lines[i]
    elif kind == "duplicate":
        lines.insert(i, lines[i])
    elif kind == "swap":
        j = min(i + 1, len(lines) - 1)
        lines[i], lines[j] = lines[j], lines[i]
    elif kind == "blank":
        lines.insert(i, b"")
    elif kind == "number":
        spans = [m.span() for m in NUMBER.finditer(data)]
        a, b = spans[int(rng.integers(len(spans)))]
        new = REPLACEMENTS[int(rng.integers(len(REPLACEMENTS)))]
        if new.startswith(b"x"):  # scaled, in the token's own form
            new = repr(float(data[a:b]) * float(new[1:])).encode()
        return kind, data[:a] + new + data[b:]
    elif kind == "cut":
        return kind, data[:int(rng.integers(1, len(data)))]
    else:
        k = int(rng.integers(len(data)))
        return kind, data[:k] + bytes([int(rng.integers(33, 127))]) + data[k + 1:]
    return kind, b"\n".join(lines)


ERRORS = (ModalDataError, DiagnosisError, KnowledgeBaseError)  # the CLI's one-line errors


def _modal_shape(md):
    return (md.n_modes, None if md.positions is None else md.positions.size,
            md.shapes is None)


def _frf_shape(f):
    return (f.H.shape, tuple(f.nodes))


@pytest.fixture(scope="module")
def originals(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz")
    truth = Beam(1.2, 0.019, 0.0048, 69.4e9, 2705.0).with_mass(1.2, 0.06)
    md = corrupt(transfer_modal_data(truth, 4, np.linspace(0, 1.2, 6)), 2, seed=1)
    write_modal(md, d / "modes.json")
    write_modal(md, d / "modes.uff")
    fe = assemble(Beam(1.0, 0.025, 0.006, 70e9, 2700), 30)
    C = rayleigh(fe.M, fe.K, 0.01, 5.0, 200.0)
    write_frf(frf_of(fe, np.linspace(0.25, 1.0, 3), 1.0, np.arange(2.0, 240.0, 2.0), C=C,
                     noise=0.01, rng=3), d / "frf.uff")
    (d / "beam.toml").write_text(SPEC)
    return d


def _read(kind, path, original):
    """The mutant read as the command line reads it; the error type's name when refused."""
    if kind == "frf":
        return read_frf(path)
    if kind == "beam":
        beam = read_beam(path)
        try:
            check_nominal(beam, original)  # the diagnosis's gate
        except DiagnosisError as exc:
            raise DiagnosisError(f"{path}: {exc}") from None
        return beam
    return read_modal(path)


CASES = {"json": "modes.json", "uff55": "modes.uff", "frf": "frf.uff", "beam": "beam.toml"}


@pytest.mark.parametrize("kind", list(CASES))
def test_every_mutant_is_refused_in_one_line_or_read_whole(kind, originals, tmp_path):
    src = originals / CASES[kind]
    data = src.read_bytes()
    measured = read_modal(originals / "modes.json")
    original = _read(kind, src, measured)
    rng = np.random.default_rng({"json": 1, "uff55": 2, "frf": 3, "beam": 4}[kind])
    counts, read_ok = Counter(), []
    for n in range(N):
        how, mutant = mutate(data, rng)
        path = tmp_path / f"m{n}{src.suffix}"
        path.write_bytes(mutant)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no library warning reaches a user
            try:
                got = _read(kind, path, measured)
            except ERRORS as exc:
                msg = str(exc)
                assert "\n" not in msg.strip() and str(path.name) in msg, (how, msg)
                counts[f"{how}: refused"] += 1
                continue
        if kind == "beam":
            counts[f"{how}: read"] += 1
            read_ok.append((how, path))
            continue
        shape = _frf_shape if kind == "frf" else _modal_shape
        assert shape(got) == shape(original), (how, "read short", shape(got))
        same = (np.array_equal(got.H, original.H) if kind == "frf" else got == original)
        if how not in ("number", "char", "swap", "cut"):  # touched no value: the same data
            assert same, (how, "read other data without a number changed", path.read_text())
        counts[f"{how}: {'read, same' if same else 'read, a value changed'}"] += 1
        read_ok.append((how, path))
    print(f"\n{kind}: {dict(sorted(counts.items()))}")
    refused = sum(v for k, v in counts.items() if k.endswith("refused"))
    assert 0 < refused < N  # both outcomes occur: the mutations bite
    # a seeded few of those read, through the whole command
    argv = {"json": ["identify", "--measured"], "uff55": ["identify", "--measured"],
            "frf": ["modes", "--frf"],
            "beam": ["gap", "--measured", str(originals / "modes.json"), "--beam"]}[kind]
    for how, path in [read_ok[int(i)] for i in rng.choice(len(read_ok), 2, replace=False)]:
        rc = main(argv + [str(path)])
        assert rc in (0, 2), (how, rc)
