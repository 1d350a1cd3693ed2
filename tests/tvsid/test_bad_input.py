"""Malformed input, table-driven, across identify, gap, gap-bench, track, modes and paper.

Each case writes its own bad files into an empty folder, runs the command there (in this
process, so a traceback fails the test) and checks: exit status 2, exactly one line on
stderr naming the file, field or value, no library warning, no traceback, and no file
left behind or modified.
"""

import json
import os
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from tests.tvsid.test_gap_cli import SPEC as BEAM_TOML  # one valid beam spec for both
from tvsid.cli import main


def _beam_with(**changes):
    lines = []
    for line in BEAM_TOML.splitlines():
        key = line.split("=")[0].strip()
        if key in changes:
            value = changes.pop(key)
            if value is None:
                continue
            line = f"{key} = {value}"
        lines.append(line)
    lines += [f"{k} = {v}" for k, v in changes.items()]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """Valid files the cases refer to: a beam, modal data (JSON, UFF), FRFs, a stream."""
    from models.beam import Beam, assemble
    from models.measured.frf import frf_of, rayleigh, write_frf
    from models.measured.io import write_modal
    from models.modal import corrupt
    from models.transfer import transfer_modal_data

    d = tmp_path_factory.mktemp("good")
    (d / "beam.toml").write_text(BEAM_TOML)
    from models.space import beam_space

    beam_space().save(d / "kb.toml")
    beam = Beam(1.2, 0.019, 0.0048, 69.4e9, 2705.0).with_mass(1.2, 0.06)
    x = np.linspace(0, 1.2, 7)
    md = corrupt(transfer_modal_data(beam, 5, x), 2, seed=1)
    write_modal(md, d / "modes.json")
    write_modal(md, d / "modes.uff")
    (d / "stream").mkdir()
    for i in range(2):
        write_modal(corrupt(md, 2, seed=10 + i), d / "stream" / f"epoch{i}.json")
    fe = assemble(Beam(1.0, 0.025, 0.006, 70e9, 2700), 40)
    C = rayleigh(fe.M, fe.K, 0.01, 5.0, 200.0)
    write_frf(frf_of(fe, np.linspace(0.25, 1.0, 4), 1.0, np.arange(1.0, 240.0, 0.25), C=C,
                     noise=0.01, rng=3), d / "frf.uff")
    return d


def _modes_json(**changes):
    data = {"frequencies_hz": [4.8, 30.5, 85.0], "positions": [0.0, 0.6, 1.2],
            "shapes": [[0.0, 0.3, 1.0], [0.0, -0.8, 1.0], [0.0, 0.6, 1.0]]}
    data.update(changes)
    return json.dumps({k: v for k, v in data.items() if v is not None})


def _uff_cut(good, how):
    text = (good / "modes.uff").read_text()
    if how == "mid-dataset":
        return text[: int(len(text) * 0.8)]
    lines = text.rstrip("\n").split("\n")
    assert lines[-1].strip() == "-1"
    return "\n".join(lines[:-1]) + "\n"  # the last dataset lacks its closing -1


def _frf_cut(good):
    text = (good / "frf.uff").read_text()
    return text[: int(len(text) * 0.9)]


def _journal(lines):
    return "".join(json.dumps(x) + "\n" for x in lines)


IDENTIFY = ["identify", "--measured"]
GAP = ["gap", "--beam", "{good}/beam.toml", "--measured"]
# (id, argv, files written into the case folder, regex the one stderr line must match)
CASES = [
    ("identify: no such file", IDENTIFY + ["nope.json"], {}, r"nope\.json.*no such file"),
    ("identify: empty JSON", IDENTIFY + ["m.json"], {"m.json": ""}, r"m\.json.*not valid JSON"),
    ("identify: not JSON", IDENTIFY + ["m.json"], {"m.json": "{frequencies"}, r"m\.json.*JSON"),
    ("identify: JSON list", IDENTIFY + ["m.json"], {"m.json": "[1, 2]"}, r"m\.json.*object"),
    ("identify: no frequencies", IDENTIFY + ["m.json"], {"m.json": '{"positions": [0]}'},
     r"m\.json.*frequencies_hz"),
    ("identify: unknown key", IDENTIFY + ["m.json"], {"m.json": _modes_json(colour="red")},
     r"m\.json.*unknown keys.*colour"),
    ("identify: frequencies strings", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=["a", "b", "c"])}, r"m\.json.*frequencies_hz"),
    ("identify: boolean frequency", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=[4.8, True, 85.0])},
     r"m\.json.*frequencies_hz.*true"),
    ("identify: boolean shape entry", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(shapes=[[0.0, 0.3, True], [0.0, -0.8, 1.0], [0.0, 0.6, 1.0]])},
     r"m\.json.*shapes.*true"),
    ("identify: boolean position", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(positions=[False, 0.6, 1.2])}, r"m\.json.*positions.*false"),
    ("identify: negative frequency", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=[-4.8, 30.5, 85.0])}, r"m\.json.*positive"),
    ("identify: NaN frequency", IDENTIFY + ["m.json"],
     {"m.json": _modes_json().replace("30.5", "NaN")}, r"m\.json.*finite"),
    ("identify: unsorted frequencies", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=[30.5, 4.8, 85.0])}, r"m\.json.*sorted"),
    ("identify: duplicate frequencies", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=[4.8, 30.5, 30.5])}, r"m\.json.*same frequency"),
    ("identify: duplicate positions", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(positions=[0.0, 0.6, 0.6])}, r"m\.json.*0\.6 m is given 2 times"),
    ("identify: zero shape", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(shapes=[[0.0, 0.3, 1.0], [0.0, 0.0, 0.0], [0.0, 0.6, 1.0]])},
     r"m\.json.*mode 2 is zero"),
    ("identify: shapes count", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(shapes=[[0.0, 0.3, 1.0]])}, r"m\.json.*1 shapes for 3"),
    ("identify: shapes without positions", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(positions=None)}, r"m\.json.*without 'positions'"),
    ("identify: empty frequencies", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=[], shapes=None)}, r"m\.json.*no modes"),
    ("identify: frequencies an object", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz={"a": 1})}, r"m\.json.*frequencies_hz"),
    ("identify: deeply nested JSON", IDENTIFY + ["m.json"],
     {"m.json": '{"frequencies_hz": ' + "[" * 100000 + "]" * 100000 + "}"},
     r"m\.json.*nested"),
    ("identify: negative damping", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(damping_ratios=[0.01, -0.02, 0.01])}, r"m\.json.*damping"),
    ("identify: sensors outside the beam", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(positions=[0.0, 0.6, 3.0])}, r"m\.json.*outside the beam"),
    ("identify: unknown suffix", IDENTIFY + ["m.txt"], {"m.txt": "1 2 3"},
     r"m\.txt.*not a UFF"),
    ("identify: negative threshold", IDENTIFY + ["{good}/modes.json", "--threshold", "-1"],
     {}, r"--threshold.*-1"),
    ("identify: NaN threshold", IDENTIFY + ["{good}/modes.json", "--threshold", "nan"], {},
     r"--threshold.*nan"),
    ("identify: alpha of 1", IDENTIFY + ["{good}/modes.json", "--alpha", "1"], {},
     r"--alpha.*between 0 and 1"),
    ("identify: alpha of 0", IDENTIFY + ["{good}/modes.json", "--alpha", "0"], {},
     r"--alpha.*0"),
    ("identify: unknown objective", IDENTIFY + ["{good}/modes.json", "--objective", "l2"], {},
     r"--objective.*l2"),
    ("track: alpha above 1", ["track", "--stream", "{good}/stream", "--alpha", "1.5"], {},
     r"--alpha.*1\.5"),
    ("identify: negative noise", IDENTIFY + ["{good}/modes.json", "--noise-freq", "-0.1"], {},
     r"--noise-freq.*-0\.1"),
    ("identify: zero shape noise", IDENTIFY + ["{good}/modes.json", "--noise-shape", "0"], {},
     r"--noise-shape.*0"),
    ("identify: NaN shape noise", IDENTIFY + ["{good}/modes.json", "--noise-shape", "nan"],
     {}, r"--noise-shape.*nan"),
    ("identify: unknown space", IDENTIFY + ["{good}/modes.json", "--space", "bogus"], {},
     r"bogus"),
    ("identify: missing space file", IDENTIFY + ["{good}/modes.json", "--space", "kb.toml"],
     {}, r"kb\.toml"),
    ("identify: malformed space file", IDENTIFY + ["{good}/modes.json", "--space", "kb.json"],
     {"kb.json": '{"frames": 3}'}, r"kb\.json"),
    ("identify: UFF cut mid-dataset", IDENTIFY + ["m.uff"], {"m.uff": "uff:mid-dataset"},
     r"m\.uff.*complete datasets"),
    ("identify: UFF without its last -1", IDENTIFY + ["m.uff"], {"m.uff": "uff:last"},
     r"m\.uff.*complete datasets"),
    ("identify: empty UFF", IDENTIFY + ["m.uff"], {"m.uff": ""}, r"m\.uff.*empty"),
    ("identify: garbage UFF", IDENTIFY + ["m.uff"], {"m.uff": "hello\nworld\n"},
     r"m\.uff"),
    ("identify: workers 0", IDENTIFY + ["{good}/modes.json", "--workers", "0"], {},
     r"--workers.*0"),
    ("identify: scheduler and workers",
     IDENTIFY + ["{good}/modes.json", "--workers", "2", "--scheduler", "tcp://127.0.0.1:9"],
     {}, r"--scheduler or --workers"),
    ("identify: modes 0 of FRFs", IDENTIFY + ["{good}/frf.uff", "--modes", "0"], {},
     r"--modes.*0"),
    ("gap: no beam file", ["gap", "--beam", "b.toml", "--measured", "{good}/modes.json"], {},
     r"b\.toml.*no such file"),
    ("gap: beam not TOML", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": "[beam\n"}, r"b\.toml.*TOML"),
    ("gap: no [beam] table", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": "length = 1\n"}, r"b\.toml.*\[beam\]"),
    ("gap: unknown beam key", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(colour='"red"')}, r"b\.toml.*colour"),
    ("gap: missing beam key", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(density=None)}, r"b\.toml.*density"),
    ("gap: boolean length", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(length="true")}, r"b\.toml.*length.*true"),
    ("gap: string length", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(length='"1.2"')}, r"b\.toml.*length"),
    ("gap: negative length", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(length="-1.2")}, r"b\.toml.*length"),
    ("gap: huge modulus", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(youngs_modulus="1e308")}, r"b\.toml.*youngs_modulus"),
    ("gap: infinite density", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(density="inf")}, r"b\.toml.*density"),
    ("gap: unknown end", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(left='"glued"')}, r"b\.toml.*glued"),
    ("gap: Poisson ratio 0.7", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(poisson_ratio="0.7")}, r"b\.toml.*poisson_ratio"),
    ("gap: holdout 0", GAP + ["{good}/modes.json", "--holdout", "0"], {}, r"holdout.*0"),
    ("gap: holdout too many", GAP + ["{good}/modes.json", "--holdout", "9"], {},
     r"holdout.*9"),
    ("gap: zero shape noise", GAP + ["{good}/modes.json", "--noise-shape", "0"], {},
     r"--noise-shape"),
    ("gap: zero frequency noise", GAP + ["{good}/modes.json", "--noise-freq", "0"], {},
     r"--noise-freq.*> 0.*'0'"),
    ("gap: measured outside", GAP + ["m.json"], {"m.json": _modes_json(
        positions=[0.0, 0.6, 2.0])}, r"m\.json.*outside the beam"),
    ("gap: plot into a file", GAP + ["{good}/modes.json", "--plot", "p"], {"p": "a file"},
     r"\bp\b.*not a folder"),
    ("gap-bench: cases 0", ["gap-bench", "--cases", "0"], {}, r"--cases.*0"),
    ("gap-bench: cases -3", ["gap-bench", "--cases", "-3"], {}, r"--cases.*-3"),
    ("track: no stream", ["track", "--stream", "nowhere"], {}, r"nowhere.*no such"),
    ("track: empty stream", ["track", "--stream", "s"], {"s/": None}, r"\bs\b.*no measurement"),
    ("track: nothing readable", ["track", "--stream", "s", "--journal", "j.jsonl"],
     {"s/a.json": "nonsense", "s/b.json": "[1]"}, r"\bs\b.*no file.*could be read"),
    ("track: resume on a measurement file",
     ["track", "--stream", "{good}/stream", "--journal", "m.json", "--resume"],
     {"m.json": _modes_json()}, r"m\.json.*not a tvsid journal"),
    ("track: resume on a non-journal list",
     ["track", "--stream", "{good}/stream", "--journal", "j.jsonl", "--resume"],
     {"j.jsonl": _journal([[1, 2]])}, r"j\.jsonl.*line 1.*not a tvsid journal"),
    ("track: journal without its own header and no resume",
     ["track", "--stream", "{good}/stream", "--journal", "j.jsonl"],
     {"j.jsonl": "my notes\n"}, r"j\.jsonl: exists; --resume continues it"),
    ("track: journal folder missing",
     ["track", "--stream", "{good}/stream", "--journal", "no/j.jsonl"], {},
     r"no/j\.jsonl"),
    ("track: negative threshold", ["track", "--stream", "{good}/stream", "--threshold", "-2"],
     {}, r"--threshold.*-2"),
    ("modes: no such file", ["modes", "--frf", "f.uff"], {}, r"f\.uff.*no such file"),
    ("modes: not UFF", ["modes", "--frf", "f.uff"], {"f.uff": "garbage\n"}, r"f\.uff"),
    ("modes: modes not FRFs", ["modes", "--frf", "{good}/modes.uff"], {},
     r"modes\.uff.*58"),
    ("modes: FRF file cut short", ["modes", "--frf", "f.uff"], {"f.uff": "frf:cut"},
     r"f\.uff.*complete datasets"),
    ("modes: --out suffix", ["modes", "--frf", "{good}/frf.uff", "--out", "m.txt"], {},
     r"m\.txt"),
    ("modes: --out folder missing",
     ["modes", "--frf", "{good}/frf.uff", "--out", "no/m.json"], {}, r"no/m\.json"),
    ("modes: --out with a bad --plot",
     ["modes", "--frf", "{good}/frf.uff", "--out", "m.json", "--plot", "p"], {"p": "file"},
     r"\bp\b.*not a folder"),
    ("modes: band reversed", ["modes", "--frf", "{good}/frf.uff", "--band", "100", "5"], {},
     r"--band 100 5.*LO < HI"),
    ("modes: band negative", ["modes", "--frf", "{good}/frf.uff", "--band", "-1", "50"], {},
     r"--band.*-1"),
    ("modes: modes 0", ["modes", "--frf", "{good}/frf.uff", "--modes", "0"], {},
     r"--modes.*0"),
    ("paper: trials 0", ["paper", "search", "--trials", "0"], {}, r"--trials.*0"),
    # issue 26: absurd input answered as a fit, datasets dropped in silence, tracebacks
    ("identify: frequencies 1000 times every model's", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=[4800.0, 30500.0, 85000.0])},
     r"m\.json.*factor 2.*every model.*unit error"),
    ("identify: frequencies times 1e300", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=[4.8e300, 30.5e300, 85.0e300])}, r"factor 2"),
    ("gap: frequencies times 1e-300", GAP + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=[4.8e-300, 30.5e-300, 85.0e-300])},
     r"m\.json.*factor 2.*nominal beam"),
    ("track: a FIFO as the stream", ["track", "--stream", "s"], {"s": "fifo:"},
     r"\bs\b.*FIFO"),
    ("gap: nominal with 1000 times the density", GAP[:2] + ["b.toml", "--measured",
     "{good}/modes.json"], {"b.toml": _beam_with(density="2710e3")},
     r"modes\.json.*factor 2.*nominal beam"),
    ("gap: density 2.71", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(density="2.71")}, r"factor 2.*nominal beam"),
    ("gap: beam in millimetres", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(length="1200", width="19", height="4.8")},
     r"factor 2.*millimetres\?"),
    ("gap: width 4.9e-324", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(width="4.9e-324")}, r"b\.toml.*floating point"),
    ("gap: length 1e308", GAP[:2] + ["b.toml", "--measured", "{good}/modes.json"],
     {"b.toml": _beam_with(length="1e308")}, r"b\.toml.*floating point"),
    ("identify: UFF blank line before a dataset number", IDENTIFY + ["m.uff"],
     {"m.uff": "uff:blank"}, r"m\.uff.*block 4.*damaged header"),
    ("identify: UFF 55 changed to 56", IDENTIFY + ["m.uff"], {"m.uff": "uff:56"},
     r"m\.uff.*block 4.*56"),
    ("identify: UFF 55 changed to 164", IDENTIFY + ["m.uff"], {"m.uff": "uff:164"},
     r"m\.uff"),
    ("identify: UFF values per node changed", IDENTIFY + ["m.uff"], {"m.uff": "uff:vpn"},
     r"m\.uff.*values-per-node"),
    ("modes: FRF 58 changed to 2411", ["modes", "--frf", "f.uff"], {"f.uff": "frf:2411"},
     r"f\.uff"),
    ("identify: a folder named d.uff", IDENTIFY + ["d.uff"], {"d.uff/": None},
     r"d\.uff.*folder"),
    ("identify: a FIFO as the measurement", IDENTIFY + ["m.json"], {"m.json": "fifo:"},
     r"m\.json.*FIFO"),
    ("track: a FIFO as the journal", ["track", "--stream", "{good}/stream", "--journal",
     "j.jsonl"], {"j.jsonl": "fifo:"}, r"j\.jsonl.*FIFO"),
    ("identify: shapes at one sensor", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(positions=[1.2], shapes=[[1.0], [1.0], [1.0]])},
     r"m\.json.*one sensor"),
    ("identify: six sensors at one point", IDENTIFY + ["m.json"], {"m.json": _modes_json(
        positions=[0.6 + 1e-9 * k for k in range(6)], shapes=[[0.0, 0.1, 0.2, 0.3, 0.4, 1.0],
                                                             [1.0, 0.9, 0.8, 0.7, 0.6, 0.5],
                                                             [0.1, 1.0, 0.2, 0.3, 0.4, 0.5]])},
     r"m\.json.*apart.*one deflection"),
    ("gap: six sensors 0.6 um from the clamp", GAP + ["m.json"], {"m.json": _modes_json(
        positions=[1e-7 * k for k in range(6)], shapes=[[0.0, 0.1, 0.2, 0.3, 0.4, 1.0],
                                                        [0.0, 0.9, 0.8, 0.7, 0.6, 1.0],
                                                        [0.0, 1.0, 0.2, 0.3, 0.4, 0.5]])},
     r"m\.json.*apart.*one deflection"),
    ("gap: two modes, a sensor 0.15 mm beyond the beam", GAP + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=[2.7, 17.0], positions=[0.0, 0.6, 1.20015],
                            shapes=[[0.0, 0.3, 1.0], [0.0, -0.8, 1.0]])},
     r"m\.json.*outside the beam"),
    ("identify: two modes 1e-12 apart", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=[4.8, 4.8 + 1e-12, 85.0])},
     r"m\.json.*modes 1 and 2.*apart"),
    ("identify: frequencies given as strings", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=["4.8", "30.5", "85.0"])},
     r"m\.json.*frequencies_hz.*must be numbers"),
    ("identify: a null frequency", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(frequencies_hz=[4.8, None, 85.0])},
     r"m\.json.*frequencies_hz.*null"),
    ("identify: shapes times 1e200", IDENTIFY + ["m.json"],
     {"m.json": _modes_json(shapes=[[0.0, 0.3e200, 1e200], [0.0, -0.8, 1.0],
                                    [0.0, 0.6, 1.0]])}, r"m\.json.*mode 1 peaks at 1e\+200"),
    ("identify: space nested too deeply", IDENTIFY + ["{good}/modes.json", "--space",
     "kb.json"], {"kb.json": '{"format": "tvsid-kb", "frames": ' + "[" * 50000 + "]" * 50000
                  + "}"}, r"kb\.json.*nested too deeply"),
    ("identify: space demon not callable", IDENTIFY + ["{good}/modes.json", "--space",
     "kb.toml"], {"kb.toml": "kb:demon"}, r"kb\.toml.*not callable"),
    ("identify: space demon that raises", IDENTIFY + ["{good}/modes.json", "--space",
     "kb.toml"], {"kb.toml": "kb:raises"}, r"kb\.toml.*model 'structure'.*TypeError"),
    ("identify: space length a string", IDENTIFY + ["{good}/modes.json", "--space",
     "kb.toml"], {"kb.toml": "kb:long"}, r"length must be a positive number.*long"),
    ("identify: space end glued", IDENTIFY + ["{good}/modes.json", "--space", "kb.toml"],
     {"kb.toml": "kb:glued"}, r"kb\.toml.*model 'cantilever'.*glued"),
    ("identify: space of a million elements", IDENTIFY + ["{good}/modes.json", "--space",
     "kb.toml"], {"kb.toml": "kb:elements"}, r"kb\.toml.*n_elements.*1000000"),
    ("identify: scheduler foo", IDENTIFY + ["{good}/modes.json", "--scheduler", "foo"], {},
     r"--scheduler 'foo'.*HOST:PORT"),
    ("identify: scheduler empty", IDENTIFY + ["{good}/modes.json", "--scheduler", ""], {},
     r"--scheduler ''"),
    ("gap: scheduler bogus://h:1", GAP + ["{good}/modes.json", "--scheduler", "bogus://h:1"],
     {}, r"--scheduler 'bogus://h:1'"),
    ("gap: plot under a file", GAP + ["{good}/modes.json", "--plot", "f/p"], {"f": "x"},
     r"--plot f/p.*not a folder"),
    ("modes: plot in /proc", ["modes", "--frf", "{good}/frf.uff", "--plot", "/proc/tvsid-x"],
     {}, r"--plot /proc/tvsid-x.*cannot write"),
    ("demo: plot under a file", ["demo", "--plot", "f/p"], {"f": "x"}, r"--plot.*not a folder"),
    ("paper: fig10 plot in /proc", ["paper", "fig10", "--plot", "/proc/tvsid-x"], {},
     r"--plot /proc/tvsid-x"),
]

KB_MUTATIONS = {  # a saved beam space, one thing changed
    "demon": ('if_needed = "models.space.beam_demon"', 'if_needed = "models.space.PAPER_BEAM"'),
    "raises": ('if_needed = "models.space.beam_demon"', 'if_needed = "json.loads"'),
    "long": ("[frames.slots.length]\nvalue = 1.20015", '[frames.slots.length]\nvalue = "long"'),
    "glued": ('[frames.slots.left]\nvalue = "clamped"', '[frames.slots.left]\nvalue = "glued"'),
    "elements": ("[frames.slots.n_elements]\nvalue = 40",
                 "[frames.slots.n_elements]\nvalue = 1000000"),
}


def _uff_mutated(good, how):
    """The good modes.uff with its third dataset 55's header damaged."""
    lines = (good / "modes.uff").read_text().split("\n")
    i = [k for k, line in enumerate(lines) if line.strip() == "55"][2]
    if how == "blank":
        lines.insert(i, "")
    elif how in ("56", "164"):
        lines[i] = lines[i].replace("    55", f"{how:>6}")
    else:  # values per node: 3 -> 2 in the dataset's record 6
        j = next(k for k in range(i, len(lines)) if lines[k].split()[-1:] == ["3"])
        lines[j] = lines[j][:-1] + "2"
    return "\n".join(lines)


def _frf_mutated(good):
    lines = (good / "frf.uff").read_text().split("\n")
    i = [k for k, line in enumerate(lines) if line.strip() == "58"][1]
    lines[i] = lines[i].replace("    58", "  2411")
    return "\n".join(lines)


def _write(d, good, files):
    for name, content in files.items():
        path = d / name
        if name.endswith("/"):
            path.mkdir(parents=True)
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        if content == "fifo:":
            os.mkfifo(path)
            continue
        if content.startswith("kb:"):
            old, new = KB_MUTATIONS[content[3:]]
            text = (good / "kb.toml").read_text()
            assert old in text
            content = text.replace(old, new, 1)
        elif content.startswith("uff:") and content[4:] in ("blank", "56", "164", "vpn"):
            content = _uff_mutated(good, content[4:])
        elif content == "frf:2411":
            content = _frf_mutated(good)
        elif content == "uff:mid-dataset":
            content = _uff_cut(good, "mid-dataset")
        elif content == "uff:last":
            content = _uff_cut(good, "last")
        elif content == "frf:cut":
            content = _frf_cut(good)
        path.write_text(content)


def _snapshot(*folders):
    return {p: p.read_bytes() for d in folders for p in sorted(Path(d).rglob("*"))
            if p.is_file()}


@pytest.mark.parametrize("name,argv,files,expect", CASES, ids=[c[0] for c in CASES])
def test_malformed_input(name, argv, files, expect, good, tmp_path, monkeypatch, capsys):
    _write(tmp_path, good, files)
    monkeypatch.chdir(tmp_path)
    before = _snapshot(tmp_path, good)
    argv = [a.replace("{good}", str(good)) for a in argv]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rc = main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert rc == 2, err
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert re.search(expect, lines[0], re.I), lines[0]
    assert not [str(w.message) for w in caught]
    assert _snapshot(tmp_path, good) == before  # nothing written, nothing changed


def test_there_are_at_least_sixty_cases_across_the_commands():
    commands = {c[1][0] for c in CASES}
    assert len(CASES) >= 60 and {"identify", "gap", "track", "modes"} <= commands
