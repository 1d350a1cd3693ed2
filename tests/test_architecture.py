"""The architecture cannot drift unnoticed: import layers (import-linter) and style (ruff)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]


def _tool(name):
    exe = Path(sys.executable).with_name(name)
    found = str(exe) if exe.exists() else shutil.which(name)
    if found is None:
        pytest.fail(f"{name} is not installed: pip install '.[test]'")
    return found


def test_one_way_dependencies_hold():
    # the layers contract in pyproject.toml: frames -> models -> search|paramid -> gap -> tvsid
    run = subprocess.run([_tool("lint-imports")], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_code_style():
    run = subprocess.run([_tool("ruff"), "check", "."], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_frames_is_pure_python():
    # DESIGN.md: the frame runtime knows nothing of structures and needs no numpy
    code = "import sys, frames; sys.exit('numpy' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT).returncode == 0


def test_no_library_module_switches_the_matplotlib_backend():
    """matplotlib.use() in library code takes a notebook user's inline plots away: pictures
    are Figure objects of their own (tvsid.figures)."""
    import re
    from pathlib import Path

    root = Path(__file__).parents[1]
    switch = re.compile(r"matplotlib\.use\(|import matplotlib\.pyplot|from matplotlib "
                        r"import pyplot")
    offenders = [str(p.relative_to(root)) for pkg in
                 ("frames", "models", "search", "paramid", "gap", "tvsid")
                 for p in (root / pkg).rglob("*.py") if switch.search(p.read_text())]
    assert offenders == []


def test_the_application_layer_has_public_entry_points():
    import tvsid
    from gap import diagnose
    from tvsid.pipeline import identify
    from tvsid.tracker import Tracker

    assert tvsid.identify is identify and tvsid.Tracker is Tracker
    assert tvsid.diagnose is diagnose and set(tvsid.__all__) <= set(dir(tvsid)) | {"__version__"}


LIBRARY = ("frames", "models", "search", "paramid", "gap", "tvsid")


def test_rules_are_written_once_and_parameters_are_declared():
    """Parameters are :class:`search.stats.Parameter` s, not tuples recognised by length or
    by a name's suffix, and the gap diagnosis has one fitting engine."""
    import re

    shapes = re.compile(r"len\(p\) > 3|endswith\(\"position \(m\)\"\)|engine == \"scan\"|"
                        r"EQUIVALENT_ODDS >=|\* EQUIVALENT_ODDS")
    offenders = [f"{p.relative_to(ROOT)}:{i}" for pkg in LIBRARY
                 for p in (ROOT / pkg).rglob("*.py")
                 for i, line in enumerate(p.read_text().splitlines(), 1)
                 if shapes.search(line) and p.name != "evidence.py"
                 and not (p.name == "stats.py" and "within_odds" in line)]
    assert offenders == []


def test_the_diagnosis_reads_top_down():
    """gap/diagnose.py: every module-level function calls only functions defined below it
    (the steps first, their parts after), and its six steps are public."""
    import ast
    import importlib

    d = importlib.import_module("gap.diagnose")  # the attribute gap.diagnose is the function
    tree = ast.parse(Path(d.__file__).read_text())
    defined = {n.name: n.lineno for n in tree.body if isinstance(n, ast.FunctionDef)}
    up = []
    for fn in (n for n in tree.body if isinstance(n, ast.FunctionDef | ast.ClassDef)):
        for node in ast.walk(fn):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                name = node.func.id
                if name in defined and defined[name] < fn.lineno and name != fn.name:
                    up.append(f"{fn.name} calls {name} (line {defined[name]})")
    assert up == []
    steps = ["prepare", "localize", "candidates", "fit", "judge", "select", "report"]
    assert [s for s in steps if s in d.__all__] == steps
    assert sorted(steps, key=defined.get) == steps
