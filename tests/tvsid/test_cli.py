"""The command line: exit codes, JSON on stdout, one-line errors."""

import json
import subprocess
import sys

import pytest

from tvsid.cli import PLANNED, main


def test_demo_prints_the_space_and_the_storage_counts(capsys):
    assert main(["demo"]) == 0
    out = capsys.readouterr().out
    assert "one_spring_m4" in out and "eq. (27)" in out


def test_demo_json_is_pure_json_with_the_paper_counts(capsys):
    assert main(["demo", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    g = data["regular_space"]
    assert (g["inherit_none"], g["inherit_common"], g["inherit_all"]) == (
        g["eq24_N_k_plus_L"], g["eq25_NL_plus_k"], g["eq27_N_plus_k"])
    omega = {r["model"]: r["omega_rad_s"] for r in data["models"]}
    assert omega["one_spring_m4"] == pytest.approx((100.0 / 2.0) ** 0.5)  # eq. (12)
    assert omega["two_springs"] == pytest.approx((200.0 / 1.0) ** 0.5)
    mass_from = {r["model"]: r["mass_from"] for r in data["models"]}
    assert mass_from["one_spring_m1"] == "spring_mass"  # inherited, Fig. 5b


@pytest.mark.parametrize("name", sorted(PLANNED))
def test_planned_commands_say_so_in_one_line(name, capsys):
    assert main([name]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not available" in err


def test_help_lists_every_subcommand():
    run = subprocess.run([sys.executable, "-m", "tvsid", "--help"], capture_output=True,
                         text=True)
    assert run.returncode == 0
    for name in ["demo", *PLANNED]:
        assert name in run.stdout


def test_unknown_arguments_exit_2():
    run = subprocess.run([sys.executable, "-m", "tvsid", "demo", "--bogus"],
                         capture_output=True, text=True)
    assert run.returncode == 2 and "Traceback" not in run.stderr


def test_paper_fig8_json(capsys):
    assert main(["paper", "fig8", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {r["model"] for r in data["frequencies"]} == {
        "cantilever", "supported", "clamped_supported"}
    assert all(abs(r["relative_difference"]) < 0.01 for r in data["frequencies"])
    assert all(abs(r["paper"] - r["computed"]) < 0.002 for r in data["cantilever_mode_1"])


def test_paper_fig8_text(capsys):
    assert main(["paper", "fig8"]) == 0
    assert "2.6996" in capsys.readouterr().out
