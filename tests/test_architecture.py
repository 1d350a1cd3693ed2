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
