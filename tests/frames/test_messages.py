"""Standard method combination (CLOS) and parallel querying of models."""

from concurrent.futures import ThreadPoolExecutor

import pytest

from frames import FrameError, KnowledgeBase, UnknownSelector, send, send_all


def test_standard_method_combination_order_with_call_next():
    trace = []
    kb = KnowledgeBase()
    base = kb.create("base")
    mid = kb.create("mid", parents=["base"])
    leaf = kb.create("leaf", parents=["mid"])

    def around(tag):
        def fn(frame, call_next, x):
            trace.append(f"around {tag} in")
            result = call_next()
            trace.append(f"around {tag} out")
            return f"[{tag} {result}]"
        return fn

    def primary(tag, calls_next):
        def fn(frame, call_next, x):
            trace.append(f"primary {tag}")
            return f"{tag}:{x}" + (f"<{call_next(x + 1)}" if calls_next else "")
        return fn

    for f in (base, mid, leaf):
        tag = f.name
        f.define_method("respond", around(tag), "around")
        f.define_method("respond", lambda fr, x, t=tag: trace.append(f"before {t}"), "before")
        f.define_method("respond", lambda fr, x, t=tag: trace.append(f"after {t}"), "after")
    base.define_method("respond", primary("base", False))
    leaf.define_method("respond", primary("leaf", True))  # mid has no primary

    result = send(leaf, "respond", 1)
    # CLOS standard method combination, written out by hand
    assert trace == [
        "around leaf in", "around mid in", "around base in",
        "before leaf", "before mid", "before base",
        "primary leaf", "primary base",
        "after base", "after mid", "after leaf",
        "around base out", "around mid out", "around leaf out",
    ]
    assert result == "[leaf [mid [base leaf:1<base:2]]]"


def test_call_next_past_the_last_primary_is_an_error():
    kb = KnowledgeBase()
    kb.create("a").define_method("go", lambda f, nxt: nxt())
    with pytest.raises(FrameError, match="'a'.*'go'.*call_next"):
        send(kb["a"], "go")


def test_unknown_selector_names_frame_and_selector():
    kb = KnowledgeBase()
    kb.create("a").define_method("go", lambda f, nxt: 1, "before")
    with pytest.raises(UnknownSelector, match="'a'.*'fly'"):
        kb["a"].send("fly")
    with pytest.raises(AttributeError):
        send(kb["a"], "fly")
    with pytest.raises(UnknownSelector, match="no primary"):
        send(kb["a"], "go")


def _space():
    kb = KnowledgeBase()
    kb.create("root", slots={"k": 100.0}).define(
        "omega2", if_needed=lambda f, s: f.get("k") / f.get("m"))
    kb["root"].define_method("omega2", lambda f, nxt: f.get("omega2"))
    return kb, [kb.create(f"m{i}", parents=["root"], slots={"m": 1.0 + i}) for i in range(40)]


def test_send_all_through_an_executor_matches_serial():
    _, models = _space()
    serial = send_all(models, "omega2")
    _, fresh = _space()  # no memo shared with the serial run
    with ThreadPoolExecutor(4) as pool:
        parallel = send_all(fresh, "omega2", executor=pool)
    assert parallel == serial == [100.0 / (1.0 + i) for i in range(40)]
