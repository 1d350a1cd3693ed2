"""What the environment does to a command: a scheduler that is no scheduler, a picture
folder that cannot be one, a full disk, a closed standard output, Ctrl-C.  Each failed on
main at 7a80958 with a traceback, a hang or a file left behind."""

import errno
import json
import socket
import subprocess
import sys
import threading

import numpy as np
import pytest

from models.beam import Beam
from models.measured.io import write_modal
from models.modal import corrupt
from models.space import PAPER_BEAM, SENSOR_FRACTIONS
from models.transfer import transfer_modal_data
from tests.tvsid.test_gap_cli import SPEC
from tvsid import distributed
from tvsid.cli import main


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("hostile")
    (d / "beam.toml").write_text(SPEC)
    truth = Beam(1.2, 0.019, 0.0048, 69.4e9, 2705.0).with_mass(1.2, 0.06)
    write_modal(corrupt(transfer_modal_data(truth, 5, np.linspace(0, 1.2, 7)), 2, seed=1),
                d / "m.json")
    base = Beam(**(PAPER_BEAM | {"youngs_modulus": PAPER_BEAM["youngs_modulus"] * 1.004}))
    (d / "stream").mkdir()
    x = np.asarray(SENSOR_FRACTIONS) * base.length
    for i in range(3):
        write_modal(corrupt(transfer_modal_data(base, 5, x), 2, seed=i),
                    d / "stream" / f"e{i}.json")
    return d


def _one_line(capsys):
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.fixture
def server():
    """A local TCP server that accepts and either never answers or answers as HTTP."""
    made = []

    def start(kind):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        s.listen(4)
        s.settimeout(0.2)
        stop = threading.Event()

        def serve():
            conns = []
            while not stop.is_set():
                try:
                    c, _ = s.accept()
                except TimeoutError:
                    continue
                conns.append(c)
                if kind == "http":
                    c.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
            for c in conns:
                c.close()

        t = threading.Thread(target=serve, daemon=True)
        t.start()
        made.append((s, stop, t))
        return f"tcp://127.0.0.1:{s.getsockname()[1]}"

    yield start
    for s, stop, t in made:
        stop.set()
        t.join(2)
        s.close()


@pytest.mark.parametrize("kind,expect", [("silent", r"no Dask scheduler answered within"),
                                         ("http", r"does not speak Dask's protocol")])
def test_a_scheduler_address_that_is_no_scheduler_is_one_line_in_time(
        kind, expect, server, files, monkeypatch, capsys):
    # a silent socket hung for more than 600 s; an HTTP reply allocated 3 EiB
    pytest.importorskip("distributed")
    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT_S", 1.0)
    address = server(kind)
    rc = main(["identify", "--measured", str(files / "m.json"), "--scheduler", address])
    assert rc == 2
    import re
    assert re.search(expect, _one_line(capsys))


@pytest.mark.parametrize("where", ["under a file", "/proc", "read-only"])
def test_a_picture_folder_that_cannot_be_one_is_refused_before_the_work(
        where, files, tmp_path, monkeypatch, capsys):
    import tvsid.cli as cli

    (tmp_path / "f").write_text("a file")
    plot = {"under a file": tmp_path / "f" / "p", "/proc": "/proc/tvsid-x",
            "read-only": tmp_path / "ro"}[where]
    if where == "read-only":  # as root no mode bit refuses: the file system's answer
        def refuse(*a, **k):
            raise OSError(errno.EROFS, "Read-only file system")
        monkeypatch.setattr(cli.tempfile, "TemporaryFile", refuse)
    ran = []
    monkeypatch.setattr("gap.diagnose", lambda *a, **k: ran.append(1))
    rc = main(["gap", "--beam", str(files / "beam.toml"), "--measured",
               str(files / "m.json"), "--plot", str(plot)])
    assert rc == 2 and not ran  # refused before any diagnosis
    assert "--plot" in _one_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]  # nothing made


@pytest.mark.parametrize("failure", [KeyboardInterrupt, "full disk"])
def test_pictures_begun_are_removed_when_the_command_stops(failure, files, tmp_path,
                                                           monkeypatch, capsys):
    # Ctrl-C left P/stabilization.png; a full disk an empty folder
    import tvsid.gapreport as report

    def plot_and_stop(d, folder):
        (folder_path := tmp_path / "p" / "q").joinpath("gap.png").write_bytes(b"png")
        assert folder_path.is_dir()
        if failure is KeyboardInterrupt:
            raise KeyboardInterrupt
        from tvsid.errors import UsageError
        raise UsageError(f"{folder}/more.png: cannot write (No space left on device)")

    monkeypatch.setattr(report, "plot_diagnosis", plot_and_stop)
    rc = main(["gap", "--beam", str(files / "beam.toml"), "--measured",
               str(files / "m.json"), "--plot", str(tmp_path / "p" / "q")])
    assert rc == (130 if failure is KeyboardInterrupt else 2)
    capsys.readouterr()
    assert list(tmp_path.iterdir()) == []


def test_a_full_disk_stops_tracking_in_one_line_and_the_journal_resumes(files, tmp_path,
                                                                      monkeypatch, capsys):
    # the journal write was logged as "epoch failed", then a traceback
    import tvsid.tracker as tracker

    real, calls = tracker.os.fsync, []

    def fsync(fd):
        calls.append(fd)
        if len(calls) == 3:  # the header, epoch 1, then the disk is full
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd)

    monkeypatch.setattr(tracker.os, "fsync", fsync)
    j = tmp_path / "j.jsonl"
    argv = ["track", "--stream", str(files / "stream"), "--journal", str(j), "--json"]
    assert main(argv) == 2
    line = _one_line(capsys)
    assert "cannot write the journal" in line and "--resume" in line
    lines = j.read_text().splitlines()
    assert len(lines) == 2 and json.loads(lines[1])["epoch"] == 1  # nothing torn
    monkeypatch.setattr(tracker.os, "fsync", real)
    assert main(argv + ["--resume"]) == 0
    out = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [r["epoch"] for r in out] == [2, 3]


def test_a_closed_standard_output_ends_quietly(files, tmp_path):
    # track --json | head -n 1 raised BrokenPipeError; > /dev/full an OSError
    cmd = [sys.executable, "-m", "tvsid", "track", "--stream", str(files / "stream"),
           "--journal", str(tmp_path / "j.jsonl"), "--json"]
    run = subprocess.run(f"{subprocess.list2cmdline(cmd)} | head -n 1", shell=True,
                         capture_output=True, text=True)
    assert json.loads(run.stdout)["epoch"] == 1
    assert "Traceback" not in run.stderr and "Error" not in run.stderr, run.stderr
    with open("/dev/full", "w") as full:
        run = subprocess.run([sys.executable, "-m", "tvsid", "identify", "--measured",
                              str(files / "m.json"), "--json"], stdout=full,
                             stderr=subprocess.PIPE, text=True)
    assert run.returncode == 2 and run.stderr.strip().splitlines() == [
        "tvsid identify: cannot write to standard output (No space left on device)"]


def test_ctrl_c_while_the_command_line_is_imported_is_one_line():
    # a KeyboardInterrupt inside the imports ended in a traceback
    code = ("import runpy, sys, types\n"
            "m = types.ModuleType('tvsid.cli')\n"
            "def stop(name):\n"
            "    raise KeyboardInterrupt\n"
            "m.__getattr__ = stop\n"
            "sys.modules['tvsid.cli'] = m\n"
            "runpy.run_module('tvsid', run_name='__main__')\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 130 and run.stderr.strip() == "tvsid: interrupted", run.stderr


@pytest.mark.slow
def test_ctrl_c_on_a_local_cluster_is_one_line(files):
    # the worker processes, which the terminal's Ctrl-C reaches too, printed tracebacks
    import os
    import signal
    import time

    pytest.importorskip("distributed")
    cmd = [sys.executable, "-m", "tvsid", "gap-bench", "--cases", "400", "--workers", "1"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True, env=os.environ | {"TQDM_DISABLE": "1"},
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # the cluster is up (1 s alone, 3-5 s beside a loaded test worker); 400 cases run
    # for minutes, so the signal never lands in the interpreter's shutdown (-2)
    time.sleep(8.0)
    os.killpg(p.pid, signal.SIGINT)  # as a terminal does: the whole process group
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert err.strip().splitlines() == ["tvsid gap-bench: interrupted"], err


def test_a_local_cluster_logs_nothing_and_serves_no_dashboard(files):
    # --workers printed about 30 of Dask's INFO lines and served its dashboard on 8787
    pytest.importorskip("distributed")
    with distributed.executor(workers=1) as ex:
        services = ex._client.scheduler_info()["services"]
    assert 8787 not in services.values()
    run = subprocess.run([sys.executable, "-m", "tvsid", "identify", "--measured",
                          str(files / "m.json"), "--workers", "1", "--json"],
                         capture_output=True, text=True)
    assert run.returncode == 0 and run.stderr == "", run.stderr


def test_a_file_written_through_a_symlink_keeps_the_link_and_is_synced(tmp_path,
                                                                    monkeypatch):
    # --out onto a symlink replaced the link; atomic_write renamed an unsynced file
    import os

    import frames.files as files_module
    from frames.files import atomic_write

    target = tmp_path / "real.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    synced, real = [], os.fsync
    monkeypatch.setattr(files_module.os, "fsync", lambda fd: (synced.append(fd), real(fd)))
    atomic_write(link, lambda tmp: open(tmp, "w").write("new"))
    assert link.is_symlink() and target.read_text() == "new" and link.read_text() == "new"
    assert len(synced) >= 1
