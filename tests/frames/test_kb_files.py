"""Knowledge bases saved and loaded as JSON and TOML; bad files leave the KB as it was."""

import json

import pytest

from frames import KnowledgeBase, KnowledgeBaseError, explain
from tests.frames import helpers


def sample():
    kb = KnowledgeBase()
    root = kb.create("spring_mass", slots={"k": 100.0, "x0": 0.01, "tags": ["1-DOF"]})
    root.define("m", default=1.0, require=helpers.positive, if_added=helpers.record_added)
    root.define("omega2", if_needed=helpers.omega_squared)
    root.define_method("describe", helpers.describe)
    kb.create("heavy", parents=["spring_mass"], slots={"m": 2.0})
    kb["heavy"].wrap("k", get=helpers.double, precedence=3)
    kb.create("two_springs", parents=["spring_mass"], slots={"springs": 2})
    kb.create("both", parents=["heavy", "two_springs"])
    return kb


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_round_trip(tmp_path, suffix):
    kb = sample()
    path = tmp_path / f"kb{suffix}"
    kb.save(path)
    back = KnowledgeBase.from_file(path)
    assert back.to_dict() == kb.to_dict()
    assert set(back.graph().edges) == set(kb.graph().edges)
    for name in kb.names():
        for slot in ("k", "m", "omega2", "x0", "tags"):
            assert back[name].get(slot) == kb[name].get(slot)
    assert back["both"].send("describe") == "model both"
    assert explain(back["both"], "k").active
    assert back.count_values() == kb.count_values() == 5  # the wrapper on k stores nothing
    helpers.CALLS.clear()
    back["heavy"].put("m", 3.0)  # demons came back by dotted name
    assert helpers.CALLS == [("added", "heavy", "m", 3.0, 2.0)]


def test_loading_fires_no_demon(tmp_path):
    path = tmp_path / "kb.json"
    sample().save(path)
    helpers.CALLS.clear()
    KnowledgeBase.from_file(path)
    assert helpers.CALLS == []


def test_unsavable_things_are_named(tmp_path):
    kb = KnowledgeBase()
    kb.create("a").define("x", if_needed=lambda f, s: 1)
    with pytest.raises(KnowledgeBaseError, match="'a'.*'x'.*if_needed.*lambda"):
        kb.save(tmp_path / "kb.json")
    kb2 = KnowledgeBase()
    kb2.create("a", slots={"x": object()})
    with pytest.raises(KnowledgeBaseError, match="'a'.*'x'.*not plain data"):
        kb2.save(tmp_path / "kb.json")
    kb3 = KnowledgeBase()
    kb3.create("a", slots={"x": None})
    with pytest.raises(KnowledgeBaseError, match="None.*TOML"):
        kb3.save(tmp_path / "kb.toml")
    with pytest.raises(KnowledgeBaseError, match="unknown knowledge-base format"):
        kb3.save(tmp_path / "kb.yaml")
    assert list(tmp_path.iterdir()) == []  # nothing half-written


def good():
    return {"format": "tvsid-kb", "version": 1, "order": "Z", "frames": [
        {"name": "root", "parents": [], "slots": {"k": {"value": 1.0}}},
        {"name": "kid", "parents": ["root"], "slots": {}}]}


def mutate(change):
    data = good()
    change(data)
    return data


BAD = {
    "not a kb": ({"hello": 1}, "not a tvsid knowledge base"),
    "version": (mutate(lambda d: d.update(version=9)), "unsupported version 9"),
    "frames": (mutate(lambda d: d.update(frames={})), "'frames' must be a list"),
    "no name": (mutate(lambda d: d["frames"].append({"parents": []})), "frame #2 has no name"),
    "twice": (mutate(lambda d: d["frames"].append({"name": "kid"})), "'kid' is defined twice"),
    "parent": (mutate(lambda d: d["frames"].append({"name": "x", "parents": ["ghost"]})),
               "'x': parent 'ghost' is not defined"),
    "facet": (mutate(lambda d: d["frames"][1]["slots"].update(m={"colour": 1})),
              "'kid', slot 'm': unknown facet"),
    "demon": (mutate(lambda d: d["frames"][1]["slots"].update(m={"if_needed": "no.such.fn"})),
              "cannot import 'no.such.fn'"),
    "callable": (mutate(lambda d: d["frames"][1]["slots"].update(m={"if_needed": "math.pi"})),
                 "'math.pi' is not callable"),
    "qualifier": (mutate(lambda d: d["frames"][1].update(methods={"go": {"sideways": "x"}})),
                  "method 'go'"),
    "c3": ({"format": "tvsid-kb", "version": 1, "frames": [
        {"name": "a"}, {"name": "b"}, {"name": "ab", "parents": ["a", "b"]},
        {"name": "bad", "parents": ["b", "a", "ab"]}]}, "C3"),
    "order": (mutate(lambda d: d.update(order="N")), "read order 'N'"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_malformed_files_are_refused_whole(tmp_path, case):
    data, message = BAD[case]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    kb = sample()
    before = kb.to_dict()
    with pytest.raises(KnowledgeBaseError, match=message) as err:
        kb.load(path)
    assert str(path) in str(err.value)
    assert kb.to_dict() == before  # a failed load leaves the knowledge base as it was


def test_unreadable_and_unparsable_files(tmp_path):
    kb = sample()
    with pytest.raises(KnowledgeBaseError, match="cannot read"):
        kb.load(tmp_path / "missing.json")
    (tmp_path / "broken.toml").write_text("[frames\nname=")
    with pytest.raises(KnowledgeBaseError, match="broken.toml: not valid TOML"):
        kb.load(tmp_path / "broken.toml")
    (tmp_path / "kb.txt").write_text("{}")
    with pytest.raises(KnowledgeBaseError, match="unknown knowledge-base format"):
        kb.load(tmp_path / "kb.txt")


def test_load_adds_frames_under_existing_ones(tmp_path):
    kb = sample()
    path = tmp_path / "extra.json"
    path.write_text(json.dumps({"format": "tvsid-kb", "version": 1, "frames": [
        {"name": "stiff", "parents": ["spring_mass"], "slots": {"k": {"value": 400.0}}}]}))
    kb.load(path)
    assert kb["stiff"].get("omega2") == 400.0
