"""Defects found by trying the runtime as a user would; each test failed before its fix."""

import threading
from concurrent.futures import ThreadPoolExecutor

import pytest

from frames import FrameError, KnowledgeBase, RequireError, explain, send_all


def _wrapped_chain():
    kb = KnowledgeBase()
    root = kb.create("root", slots={"base": 20.0})
    root.define("w", if_needed=lambda f, s: f.get("base"))
    mid = kb.create("mid", parents=["root"])
    mid.wrap("w", get=lambda f, s, inner: inner + 0.5)
    leaf = kb.create("leaf", parents=["mid"])
    return kb, root, mid, leaf


def test_a_memoized_demon_result_keeps_the_wrapper_of_an_intermediate_frame():
    # was 20.5 on the first read, then 20.0 from the memo (served before mid's wrapper)
    _, root, _, leaf = _wrapped_chain()
    assert [leaf.get("w") for _ in range(3)] == [20.5, 20.5, 20.5]
    assert explain(leaf, "w").value == leaf.get("w") == 20.5
    root.put("base", 30.0)  # the memo read base: it is invalidated, the wrapper stays
    assert leaf.get("w") == 30.5 == explain(leaf, "w").value


def test_explain_of_a_memoized_demon_value_names_the_demons_frame():
    _, _, _, leaf = _wrapped_chain()
    leaf.get("w")
    how = explain(leaf, "w")
    assert how.cache_hit and how.frame == "root" and how.facet == "if_needed"
    assert how.position == 2  # root's place in leaf's precedence list


def test_delete_of_a_frame_whose_active_value_wraps_an_inherited_value():
    kb, _, mid, leaf = _wrapped_chain()
    kb.delete("leaf")
    assert "leaf" not in kb
    kb.delete("mid")  # raised SlotMissing after removing some slots (half-deleted)
    assert "mid" not in kb and kb["root"].get("w") == 20.0


def test_delete_is_all_or_nothing_when_a_demon_raises():
    kb = KnowledgeBase()
    root = kb.create("root")
    root.define("b", if_removed=lambda f, s, new, old: (_ for _ in ()).throw(OSError("no")))
    f = kb.create("f", parents=["root"], slots={"a": 1, "b": 2})
    with pytest.raises(OSError):
        kb.delete("f")
    assert "f" in kb and (f.get("a"), f.get("b")) == (1, 2)


def test_flattened_reads_what_the_original_reads():
    kb, root, mid, leaf = _wrapped_chain()
    leaf.define("near", if_needed=lambda f, s: "leaf demon")
    root.put("near", "root value")  # nearer demon wins in Z order
    flat = kb.flattened()
    for name in ("root", "mid", "leaf"):
        for slot in ("w", "near", "base"):
            assert flat[name].get(slot) == kb[name].get(slot), (name, slot)
    assert flat["leaf"].get("w") == 20.5 and flat["leaf"].get("near") == "leaf demon"


def test_a_demon_that_reads_its_own_slot_is_a_frame_error_naming_the_cycle():
    kb = KnowledgeBase()
    a = kb.create("a")
    a.define("x", if_needed=lambda f, s: f.get("y") + 1)
    a.define("y", if_needed=lambda f, s: f.get("x") + 1)
    with pytest.raises(FrameError, match=r"cycle a\.x -> a\.y -> a\.x"):
        a.get("x")
    a.define("y", if_needed=lambda f, s: 1)  # the frame is usable afterwards
    assert a.get("x") == 2


def test_a_require_that_raises_is_a_frame_error_and_requires_apply_to_defaults():
    kb = KnowledgeBase()
    a = kb.create("a")
    a.define("length", require=lambda v: v > 0)
    with pytest.raises(RequireError, match="raised TypeError"):
        a.put("length", "long")  # '>' between str and int raises
    with pytest.raises(RequireError, match="default -1"):
        a.define("length", default=-1)
    b = kb.create("b", parents=["a"])
    with pytest.raises(RequireError):
        b.define("length", default=0.0)  # the inherited require applies
    a.define("width", default=-2.0)
    with pytest.raises(RequireError):
        a.define("width", require=lambda v: v > 0)  # a new require checks the default
    b.define("length", default=2.0)
    assert b.get("length") == 2.0


def test_dependencies_recorded_per_thread_with_a_thread_executor():
    """Two demons run at once on two threads; each memo depends on its own reads only
    (a shared record gave each the other's reads: changing one invalidated both)."""
    kb = KnowledgeBase()
    root = kb.create("root", slots={"p": 1.0, "q": 2.0})
    both = threading.Barrier(2, timeout=10)

    def reads(slot):
        def demon(f, s):
            both.wait()  # both demons are running now
            value = f.get(slot)
            both.wait()
            return value
        return demon

    kb.create("fp", parents=["root"]).define("v", if_needed=reads("p"))
    kb.create("fq", parents=["root"]).define("v", if_needed=reads("q"))
    for f in ("fp", "fq"):
        kb[f].define_method("value", lambda frame, nxt: frame.get("v"))
    with ThreadPoolExecutor(2) as pool:
        assert send_all([kb["fp"], kb["fq"]], "value", executor=pool) == [1.0, 2.0]
    root.put("q", 3.0)
    assert "v" in kb["fp"]._memo  # fp never read q
    assert "v" not in kb["fq"]._memo
