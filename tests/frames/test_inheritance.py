"""Reads, writes, demons, memoization and active values along the precedence list."""

import pytest

from frames import (
    NOTHING,
    FrameError,
    InheritanceError,
    KnowledgeBase,
    RequireError,
    SlotMissing,
    explain,
)
from tests.frames import helpers


@pytest.fixture
def chain():
    """structure -> cantilever -> tip_mass (single inheritance)."""
    kb = KnowledgeBase()
    kb.create("structure", slots={"E": 69e9, "k": 100.0})
    kb["structure"].define("m", default=1.0)
    kb.create("cantilever", parents=["structure"], slots={"left": "clamped"})
    kb.create("tip_mass", parents=["cantilever"], slots={"m": 2.0})
    return kb


@pytest.fixture
def diamond():
    """top <- left, right <- bottom, as class bottom(left, right)."""
    kb = KnowledgeBase()
    kb.create("top", slots={"x": "top", "y": "top"})
    kb.create("left", parents=["top"], slots={"x": "left"})
    kb.create("right", parents=["top"], slots={"x": "right", "y": "right"})
    kb.create("bottom", parents=["left", "right"])
    return kb


def test_values_and_defaults_inherit_down_a_chain(chain):
    tip, cant = chain["tip_mass"], chain["cantilever"]
    assert tip.get("E") == 69e9 and tip.get("left") == "clamped"
    assert tip.get("m") == 2.0  # own value beats the root default
    assert cant.get("m") == 1.0  # the root default
    assert [f.name for f in tip.precedence] == ["tip_mass", "cantilever", "structure"]


def test_diamond_follows_c3(diamond):
    b = diamond["bottom"]
    assert [f.name for f in b.precedence] == ["bottom", "left", "right", "top"]
    assert b.get("x") == "left"  # nearest along the precedence list
    assert b.get("y") == "right"  # right comes before top
    how = explain(b, "y")
    assert (how.frame, how.facet, how.position) == ("right", "value", 2)


def test_z_order_nearest_default_beats_farther_value():
    for order, expected in (("Z", "near default"), ("N", "far value")):
        kb = KnowledgeBase(order=order)
        kb.create("far", slots={"s": "far value"})
        kb.create("near", parents=["far"]).define("s", default="near default")
        assert kb["near"].get("s") == expected, order
        assert explain(kb["near"], "s").facet == ("default" if order == "Z" else "value")


def test_n_order_demons_come_after_every_default():
    kb = KnowledgeBase(order="N")
    kb.create("far").define("s", default="far default")
    kb.create("near", parents=["far"]).define("s", if_needed=lambda f, s: "demon")
    assert kb["near"].get("s") == "far default"
    kb2 = KnowledgeBase()  # Z: the nearer demon wins
    kb2.create("far").define("s", default="far default")
    kb2.create("near", parents=["far"]).define("s", if_needed=lambda f, s: "demon")
    assert kb2["near"].get("s") == "demon"


def test_missing_slot_names_frame_and_slot(chain):
    with pytest.raises(SlotMissing, match="'tip_mass'.*'height'"):
        chain["tip_mass"].get("height")
    with pytest.raises(KeyError):  # SlotMissing is a KeyError too
        chain["tip_mass"].get("height")


def test_demon_runs_with_the_asking_frame_and_is_memoized_there_only(chain):
    chain["structure"].define("omega2", if_needed=helpers.omega_squared)
    tip, cant = chain["tip_mass"], chain["cantilever"]
    assert cant.get("omega2") == 100.0  # k/m with m the root default 1.0
    assert tip.get("omega2") == 50.0  # the child's own m = 2.0: never the parent's cache
    assert helpers.CALLS == [("cantilever", "omega2"), ("tip_mass", "omega2")]
    assert tip.get("omega2") == 50.0 and cant.get("omega2") == 100.0
    assert len(helpers.CALLS) == 2  # both memoized
    assert explain(tip, "omega2").cache_hit
    assert tip.facet("omega2", "value") is NOTHING  # a memo is never a stored value
    assert chain.count_values() == 4  # E, k, left and m: no memo, no default


def test_changing_an_inherited_parameter_invalidates_everything_below(chain):
    chain["structure"].define("omega2", if_needed=helpers.omega_squared)
    frames = [chain[n] for n in ("structure", "cantilever", "tip_mass")]
    before = [f.get("omega2") for f in frames]
    helpers.CALLS.clear()
    chain["structure"].put("k", 400.0)
    after = [f.get("omega2") for f in frames]
    assert after == [4 * b for b in before]
    assert len(helpers.CALLS) == 3


def test_dependency_tracking_spares_unrelated_and_sibling_changes(chain):
    kb = chain
    kb.create("sibling", parents=["cantilever"], slots={"m": 3.0})
    kb["structure"].define("omega2", if_needed=helpers.omega_squared)
    tip = kb["tip_mass"]
    tip.get("omega2")
    helpers.CALLS.clear()
    kb["structure"].put("E", 70e9)  # not read by the demon
    kb["sibling"].put("m", 4.0)  # another branch
    assert tip.get("omega2") == 50.0 and helpers.CALLS == []
    tip.put("m", 4.0)  # read by the demon, in the asking frame
    assert tip.get("omega2") == 25.0 and len(helpers.CALLS) == 1


def test_a_value_appearing_upstream_shadows_a_memoized_demon(chain):
    chain["structure"].define("omega2", if_needed=helpers.omega_squared)
    tip = chain["tip_mass"]
    assert tip.get("omega2") == 50.0
    chain["cantilever"].put("omega2", 7.0)  # a stored value nearer than the demon
    assert tip.get("omega2") == 7.0
    assert explain(tip, "omega2").frame == "cantilever"


def test_nested_demons_invalidate_transitively():
    kb = KnowledgeBase()
    root = kb.create("root", slots={"k": 100.0, "m": 4.0})
    root.define("omega2", if_needed=helpers.omega_squared)
    root.define("omega", if_needed=lambda f, s: f.get("omega2") ** 0.5)
    child = kb.create("child", parents=["root"])
    assert child.get("omega") == 5.0
    root.put("m", 1.0)
    assert child.get("omega") == 10.0


def test_relinking_changes_precedence_and_invalidates(chain):
    chain["structure"].define("omega2", if_needed=helpers.omega_squared)
    kb = chain
    kb.create("heavy", slots={"m": 10.0})
    tip = kb.create("plain", parents=["cantilever"])
    assert tip.get("omega2") == 100.0
    kb.link("plain", "heavy", position=0)
    assert [f.name for f in tip.precedence] == ["plain", "heavy", "cantilever", "structure"]
    assert tip.get("omega2") == 10.0
    kb.unlink("plain", "heavy")
    assert tip.get("omega2") == 100.0


def test_write_rules(chain):
    kb = chain
    kb["structure"].define("m", require=helpers.positive)
    kb["structure"].define("m", if_added=helpers.record_added)
    kb["cantilever"].define("m", if_added=lambda f, s, new, old: helpers.CALLS.append(
        ("cantilever demon", f.name, new)))
    tip = kb["tip_mass"]
    with pytest.raises(RequireError, match="'tip_mass'.*'m'.*-1.0.*'structure'"):
        tip.put("m", -1.0)
    assert tip.get("m") == 2.0 and helpers.CALLS == []  # nothing changed, nothing fired
    tip.put("m", 2.0)  # the value already stored: a no-op
    assert helpers.CALLS == []
    tip.put("m", 3.0)
    # most specific first, inherited demons run with the written frame
    assert helpers.CALLS == [("cantilever demon", "tip_mass", 3.0),
                             ("added", "tip_mass", "m", 3.0, 2.0)]
    helpers.CALLS.clear()
    removed = []
    kb["structure"].define("m", if_removed=lambda f, s, new, old: removed.append((new, old)))
    tip.remove("m")
    assert removed == [(NOTHING, 3.0)] and tip.get("m") == 1.0
    with pytest.raises(SlotMissing):
        tip.remove("m")


def test_active_values_nest_by_precedence_then_age():
    kb = KnowledgeBase()
    f = kb.create("f", slots={"x": 1})
    log = []

    def wrapper(tag):
        def get(frame, slot, inner):
            log.append(tag)
            return f"{tag}({inner})"
        return get

    f.wrap("x", get=wrapper("low"), precedence=0)
    f.wrap("x", get=wrapper("high"), precedence=5)
    f.wrap("x", get=wrapper("newer"), precedence=0)  # equal precedence: wraps the older
    assert f.get("x") == "high(newer(low(1)))"
    assert log == ["low", "newer", "high"]  # inner first
    assert f.get("x") == "high(newer(low(1)))" and len(log) == 6  # run on every read
    assert explain(f, "x").active


def test_active_value_put_and_inherited_wrapping():
    kb = KnowledgeBase()
    kb.create("root", slots={"length_mm": 1200.0})
    child = kb.create("child", parents=["root"])
    # a wrapper with no stored value sits on the inherited value
    av = child.wrap("length_mm", get=lambda f, s, inner: inner / 1000.0)
    assert child.get("length_mm") == 1.2
    # put functions shape what is stored (outermost first)
    child.unwrap("length_mm", av)
    child.wrap("length_mm", put=lambda f, s, new: round(new, 1))
    child.put("length_mm", 999.94)
    assert child.get("length_mm") == 999.9
    assert kb.count_values() == 2


def test_define_rejects_unknown_facets_and_non_callables(chain):
    with pytest.raises(FrameError, match="unknown facet.*'colour'"):
        chain["structure"].define("E", colour="red")
    with pytest.raises(FrameError, match="must be callable"):
        chain["structure"].define("E", if_needed=3)


def test_cycles_and_inconsistent_orders_are_refused_and_change_nothing(diamond):
    kb = diamond
    with pytest.raises(InheritanceError, match="cycle.*'top'.*'bottom'"):
        kb.link("top", "bottom")
    with pytest.raises(InheritanceError, match="cycle"):
        kb.link("top", "top")
    kb.create("a")
    kb.create("b")
    kb.create("ab", parents=["a", "b"])
    with pytest.raises(InheritanceError, match="C3.*'a'.*'b'"):
        kb.create("ba_ab", parents=["b", "a", "ab"])
    assert "ba_ab" not in kb
    assert [f.name for f in kb["bottom"].precedence] == ["bottom", "left", "right", "top"]
    with pytest.raises(InheritanceError, match="still has children"):
        kb.delete("top")


def test_create_link_unlink_delete_and_graph(diamond):
    kb = diamond
    g = kb.graph()
    assert set(g.edges) == {("top", "left"), ("top", "right"), ("left", "bottom"),
                            ("right", "bottom")}
    assert g.edges["right", "bottom"]["position"] == 1
    removed = []
    kb["top"].define("x", if_removed=lambda f, s, new, old: removed.append((f.name, old)))
    kb.delete("bottom")
    kb.delete("left")
    assert removed == [("left", "left")]
    assert set(kb.graph().edges) == {("top", "right")}


def test_a_trial_child_answers_for_its_parent_and_changes_nothing():
    """A Trial reads its parent's values, defaults and demons with its own values on top,
    and leaves the knowledge base as it was: no frame, no child link, no memo."""
    from frames import KnowledgeBase, Trial

    kb = KnowledgeBase()
    root = kb.create("structure", slots={"E": 2.0, "m": 1.0})
    root.define("omega", if_needed=lambda f, s: (f.get("E") / f.get("m")) ** 0.5)
    child = kb.create("heavy", ["structure"], slots={"m": 4.0})
    assert child.get("omega") == pytest.approx(0.5 ** 0.5)
    before = (kb.names(), [c.name for c in root._children], dict(root._dependents))
    t = Trial(child, {"m": 8.0})
    assert t.get("omega") == pytest.approx(0.25 ** 0.5) and t.get("E") == 2.0
    assert (kb.names(), [c.name for c in root._children], dict(root._dependents)) == before
    assert child.get("omega") == pytest.approx(0.5 ** 0.5)  # the parent's memo untouched
