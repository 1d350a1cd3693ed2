"""The precedence list is CPython's MRO: same order, same rejections."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frames import InheritanceError, KnowledgeBase, c3_linearization


@st.composite
def hierarchies(draw):
    """Random DAGs: frame i picks an ordered list of distinct parents among 0..i-1."""
    n = draw(st.integers(1, 9))
    parents = []
    for i in range(n):
        ps = draw(st.lists(st.integers(0, i - 1), unique=True, max_size=min(i, 4))) if i else []
        parents.append(ps)
    return parents


def python_mro(parents):
    """Build the hierarchy as classes; None where CPython rejects a class."""
    classes = []
    for i, ps in enumerate(parents):
        if any(classes[p] is None for p in ps):
            classes.append(None)
            continue
        try:
            classes.append(type(f"F{i}", tuple(classes[p] for p in ps) or (object,), {}))
        except TypeError:
            classes.append(None)
    return [None if c is None else [k.__name__ for k in c.__mro__ if k is not object]
            for c in classes]


@settings(max_examples=400, deadline=None)
@given(hierarchies())
def test_precedence_equals_cpython_mro(parents):
    expected = python_mro(parents)
    kb = KnowledgeBase()
    for i, ps in enumerate(parents):
        if any(f"F{p}" not in kb for p in ps):
            assert expected[i] is None
            continue
        try:
            frame = kb.create(f"F{i}", parents=[f"F{p}" for p in ps])
        except InheritanceError:
            assert expected[i] is None, f"F{i}: CPython accepts {expected[i]}"
            continue
        assert expected[i] == [f.name for f in frame.precedence]


def test_a_known_inconsistent_hierarchy_is_rejected_by_both():
    # X(O), Y(O), A(X, Y), B(Y, X), Z(A, B): the classic C3 failure
    o = type("O", (), {})
    x, y = type("X", (o,), {}), type("Y", (o,), {})
    a, b = type("A", (x, y), {}), type("B", (y, x), {})
    with pytest.raises(TypeError):
        type("Z", (a, b), {})
    with pytest.raises(InheritanceError, match="'Z'.*'X'.*'Y'"):
        c3_linearization("Z", ["A", "B"],
                         [["A", "X", "Y", "O"], ["B", "Y", "X", "O"]])
