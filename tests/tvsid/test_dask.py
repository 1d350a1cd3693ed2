"""On a Dask LocalCluster (2 worker processes), every fan-out gives the serial result:
send_all, the search strategies, the gap diagnosis, the gap bench and tvsid track."""

import json
import subprocess
import sys

import numpy as np
import pytest

distributed = pytest.importorskip("dask.distributed")

from frames import KnowledgeBase, send_all  # noqa: E402
from gap import diagnose  # noqa: E402
from gap.bench import run_bench  # noqa: E402
from models.beam import Beam  # noqa: E402
from models.modal import corrupt  # noqa: E402
from models.space import PAPER_BEAM, SENSOR_FRACTIONS  # noqa: E402
from models.transfer import transfer_modal_data  # noqa: E402
from tvsid.cli import main  # noqa: E402
from tvsid.modelid import identify_model  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning",
                                        "ignore::ResourceWarning")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address="127.0.0.1:0")
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def _measured(beam, seed=1):
    x = np.asarray(SENSOR_FRACTIONS) * beam.length
    return corrupt(transfer_modal_data(beam, 5, x), 2, seed=seed)


def _same(a, b, rel=1e-9):
    """JSON values equal, floats to ``rel``: Dask's worker processes run their BLAS
    single-threaded (its nanny sets OMP_NUM_THREADS=1), whose sums round differently in
    the last digits, which a least-squares fit carries to about 1e-11."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k], rel) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y, rel) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float):
        return a == pytest.approx(b, rel=rel, abs=1e-300)
    return a == b


def _space():
    kb = KnowledgeBase()
    kb.create("root", slots={"k": 100.0}).define(
        "omega2", if_needed=lambda f, s: f.get("k") / f.get("m"))
    kb["root"].define_method("omega2", lambda f, nxt: f.get("omega2"))
    return [kb.create(f"m{i}", parents=["root"], slots={"m": 1.0 + i}) for i in range(12)]


def test_send_all(client):
    assert send_all(_space(), "omega2", executor=client.get_executor()) == \
        send_all(_space(), "omega2")


@pytest.mark.parametrize("strategy", ["best-first", "exhaustive"])
def test_search_same_model_same_C(client, strategy):
    md = _measured(Beam(**PAPER_BEAM).with_ends("pinned", "pinned").with_mass(0.7, 0.1))
    serial = identify_model(md, strategy=strategy)
    dask = identify_model(md, strategy=strategy, executor=client.get_executor())
    for key in ("model", "evaluations", "path", "J", "added_mass", "exact"):
        assert getattr(dask, key) == getattr(serial, key), key


def test_diagnosis_same_figures(client):
    nominal = Beam(**PAPER_BEAM)
    md = _measured(nominal.with_segment(0.3, 0.42, stiffness_factor=0.5), seed=4)
    serial = diagnose(nominal, md).to_dict()
    dask = diagnose(nominal, md, executor=client.get_executor()).to_dict()
    assert json.dumps(dask, sort_keys=True) == json.dumps(serial, sort_keys=True)


def test_gap_bench_cases_on_workers(client):
    serial = run_bench(2, seed=5)  # a no-effect control, a free-free local loss
    dask = run_bench(2, seed=5, executor=client.get_executor(), parallel="cases")
    assert json.dumps(dask, sort_keys=True) == json.dumps(serial, sort_keys=True)


def test_identify_on_a_scheduler_address(client, tmp_path, capsys):
    from models.measured.io import write_modal

    write_modal(_measured(Beam(**PAPER_BEAM).with_mass(PAPER_BEAM["length"], 0.1)),
                tmp_path / "m.uff")
    args = ["identify", "--measured", str(tmp_path / "m.uff"), "--json"]
    assert main(args) == 0
    serial = json.loads(capsys.readouterr().out)
    assert main(args + ["--scheduler", client.scheduler.address]) == 0
    assert _same(json.loads(capsys.readouterr().out), serial)
    assert main(args + ["--scheduler", client.scheduler.address, "--workers", "2"]) == 2
    assert "not both" in capsys.readouterr().err


def test_track_several_structures_on_a_local_cluster(tmp_path):
    from models.measured.io import write_modal

    base = Beam(**PAPER_BEAM)
    for name, states in {"bridge": [base, base.with_mass(base.length, 0.1)],
                         "mast": [base.with_ends("pinned", "pinned")] * 2}.items():
        (tmp_path / name).mkdir()
        for i, b in enumerate(states):
            write_modal(_measured(b, seed=i), tmp_path / name / f"e{i}.uff")

    def run(*extra):
        out = subprocess.run([sys.executable, "-m", "tvsid", "track", "--stream",
                              str(tmp_path / "bridge"), str(tmp_path / "mast"), "--journal",
                              str(tmp_path / "j.jsonl"), "--json", *extra],
                             capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, out.stderr
        recs = [json.loads(x) for x in out.stdout.splitlines()]
        return [{k: v for k, v in r.items() if k != "seconds"} for r in recs]

    serial = run()
    assert [(r["structure"], r["model"]) for r in serial] == [
        ("bridge", "cantilever"), ("bridge", "cantilever_tip_mass"),
        ("mast", "supported"), ("mast", "supported")]
    assert (tmp_path / "j-bridge.jsonl").read_text().count("\n") == 3  # header, 2 epochs
    for name in ("bridge", "mast"):  # a journal is never started over: new ones
        (tmp_path / f"j-{name}.jsonl").unlink()
    assert run("--workers", "2") == serial
