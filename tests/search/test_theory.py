"""The paper's search theory checked on generated trees: eqs. (22), (23), (43), (45),
the parameter-error bounds (46)-(48) and the appendix example (A3)-(A6)."""

import itertools

import pytest
from hypothesis import find, given, settings
from hypothesis import strategies as st

from search.net import regular_lazy_net, tree_net
from search.strategies import best_first, exhaustive, hill_climb
from search.theory import (
    appendix_example,
    conventional_condition,
    evaluations_irregular,
    evaluations_regular,
    parameter_error_bound,
    separations,
    well_ordered,
)


def J_of(net):
    return lambda key: net.graph.nodes[key]["J"]


@st.composite
def trees(draw, max_depth=3, max_branch=4):
    """Random irregular trees of J values (integers 1..200, so J never meets 0).  The first
    model of level 1 always has children, so no tree is a one-level choice (those made
    the filtered tests below vacuous: 228 of 300 examples were)."""
    counter = itertools.count()

    def sub(depth, first=False):
        if depth > max_depth:
            return {}
        low = 2 if depth == 1 else (1 if first and max_depth >= 2 else 0)
        n = draw(st.integers(low, max_branch))
        out = {}
        for i in range(n):
            out[f"m{next(counter)}"] = (draw(st.integers(1, 200)),
                                        sub(depth + 1, first=depth == 1 and i == 0))
        return out

    return sub(1)


def best_leaf(net):
    return min(net.graph.nodes[n]["J"] for n in net.models() if not net.graph.out_degree(n))


# eqs. (43) and (45) as stated are tested on constructed nets below (ordered_trees): a
# filter over random trees let 9 of 300 through, nearly all of them trivial

def test_the_condition_is_not_vacuous():
    # a tree violating (43) on which best-first misses the optimum, found by hypothesis
    def misleads(tree):
        net = tree_net(tree, self_children=True)
        return (not well_ordered(net, J_of(net))
                and best_first(net, J_of(net)).J > exhaustive(net, J_of(net)).J)

    bad = find(trees(max_depth=2), misleads, settings=settings(max_examples=2000))
    net = tree_net(bad)
    assert best_first(net, J_of(net)).J > exhaustive(net, J_of(net)).J


@settings(max_examples=200, deadline=None)
@given(trees())
def test_measured_c_equals_eq23_when_nothing_is_backtracked(tree):
    net = tree_net(tree, self_children=True)
    result = best_first(net, J_of(net))
    expanded = [t for t in result.trace if "expanded" in t]
    chain = [t["expanded"] for t in expanded]
    # a chain: each expanded node is a child (or self copy) of the one before
    names = [t["children"] for t in expanded]
    if all(chain[i + 1] in [c for c, _ in names[i]] for i in range(len(chain) - 1)):
        assert result.evaluations == evaluations_irregular(len(c) for c in names)
    # hill-climbing never evaluates more than best-first's worst case
    assert hill_climb(net, J_of(net)).evaluations <= exhaustive(net, J_of(net)).evaluations


@pytest.mark.parametrize(("n", "depth"), [(2, 1), (2, 4), (3, 3), (5, 2), (10, 3)])
def test_measured_c_equals_eq22_on_regular_trees(n, depth):
    target = tuple((3 * i + 1) % n for i in range(depth))

    def J(key):  # well ordered: the first digits matter most
        return 1 + sum((k != t) * 10.0 ** (depth - i) for i, (k, t) in
                       enumerate(zip(key, target, strict=True)))

    net = regular_lazy_net(n, depth)
    result = best_first(net, J)
    assert result.key == target and result.J == 1
    assert result.evaluations == evaluations_regular(n, depth) == n + (depth - 1) * (n - 1)


def test_evaluation_formulas():
    assert evaluations_regular(10, 6) == 55
    assert evaluations_irregular([3, 2, 4]) == 3 + 1 + 3
    with pytest.raises(ValueError):
        evaluations_regular(0, 2)


def test_separations_per_level():
    tree = {"A": (10, {"A1": (8, {}), "A2": (12, {})}), "B": (20, {"B1": (17, {})})}
    sep = separations(tree_net(tree), J_of(tree_net(tree)))
    assert [(s.level, s.dh_star, s.dh_bar) for s in sep] == [(1, 10, 10), (2, 2, 4)]
    assert well_ordered(tree_net(tree), J_of(tree_net(tree)))  # (43): 10 > 4
    assert conventional_condition(tree_net(tree), J_of(tree_net(tree)))  # (45): 2*4 < 10
    wider = {"A": (10, {"A1": (8, {}), "A2": (15, {})}), "B": (20, {"B1": (17, {})})}
    net = tree_net(wider)
    assert well_ordered(net, J_of(net)) and not conventional_condition(net, J_of(net))


def test_parameter_error_bound_eq48():
    # J = (omega^2 model - 100)^2 with omega^2 = k / m, m = 1: |dJ| < dh/2 for |dk| < bound
    bound = parameter_error_bound(lambda k: abs(k - 100.0), 100.0, dh=100.0)
    assert bound == pytest.approx(50.0, rel=1e-6)  # eq. (A3): delta cannot exceed 50


def test_appendix_example():
    a = appendix_example()
    assert a["k1_bounds"] == (50.0, 150.0) and a["k2_bounds"] == (150.0, 250.0)  # (A3), (A4)
    assert a["A5"] == (49.0, 51.0) and a["A5"][0] < a["A5"][1]  # (A5): 49 < 51
    assert a["A6"] == (24.0, 26.0)  # (A6): 24 < 26
    assert a["omega1_squared_range"] == (75.0, 125.0)
    # the paper prints 75 < omega_1^2 < 124: the integers that select m1 are 76..124
    assert a["integer_omega1_squared_that_select_m1"] == (76, 124)
    assert a["right_branch_separation"] == a["dh_star_level2"] == 50.0  # uniform separation


def test_appendix_numbers_follow_from_the_space(monkeypatch):
    """A5 and A6 come from the model values and eq. (48), not typed in: stiffen the
    two-spring branch to 150 + 150 N/m and Delta-h*(1) = 200, the worst error inside its
    half is 99, and (A5) becomes 99 < 101 (the level-2 numbers stay)."""
    import models.spring_mass as sm

    layout = tuple((n, p, dict(s, springs=[150.0, 150.0]) if n == "a1_two_springs" else s)
                   for n, p, s in sm.A1_LAYOUT)
    monkeypatch.setattr(sm, "A1_LAYOUT", layout)
    a = appendix_example()
    assert a["dh_star_level1"] == 200.0 and a["level1_worst_error"] == 99
    assert a["A5"] == (99.0, 101.0) and a["branch_selected"] == "a1_one_spring"
    assert a["A6"] == (24.0, 26.0)


def test_eq_47_first_order_change():
    """Eq. (47)/(53): at the true parameter every error raises J (a minimum), away from
    it an error toward the truth lowers J."""
    from search.theory import condition_47, first_order_change

    def J(k):
        return (k / 1.0 - 100.0) ** 2  # omega^2 misfit of the m1 model

    assert condition_47(J, 100.0, [-5.0, -0.1, 0.1, 5.0])
    assert first_order_change(J, 100.0, 3.0) == pytest.approx(9.0)
    assert not condition_47(J, 110.0, [-5.0, 5.0])  # -5 moves toward the truth


@st.composite
def ordered_trees(draw):
    """Trees of depth 2 or 3 whose separations hold by construction: the models of level
    k lie about S_k apart (S_k = 50 S_(k+1)), each family at level k+1 spans at most
    4.4 S_(k+1), so Delta-h*(k) ~ 0.9 S_k > 2 Delta-h-bar(k+1): eqs. (43) and (45) hold.
    Every example has depth >= 2 (none is a one-level choice); which node is best at each
    level, the offsets' signs and the jitter are drawn."""
    depth = draw(st.integers(2, 3))
    scale = [50.0 ** (depth - k + 1) for k in range(depth + 2)]  # scale[k]: S_k
    counter = itertools.count()

    def family(level, parent_j):
        if level > depth:
            return {}
        n = draw(st.integers(2, 4))
        steps = draw(st.permutations(range(1, n + 1)))
        out = {}
        for j in steps:
            sign = draw(st.sampled_from([-1, 1])) if level > 1 else 1
            jitter = draw(st.floats(0.0, 0.1))
            value = parent_j + sign * (j + jitter) * scale[level]
            out[f"m{next(counter)}"] = (value, family(level + 1, value))
        return out

    return family(1, 10 * scale[1]), depth


def _no_backtracking(result):
    """Each expanded node is a child (or the self copy) of the node expanded before."""
    expanded = [t for t in result.trace if "expanded" in t]
    return all(expanded[i + 1]["expanded"] in [c for c, _ in expanded[i]["children"]]
               for i in range(len(expanded) - 1))


@settings(max_examples=150, deadline=None)
@given(ordered_trees())
def test_eq43_best_first_with_self_children_never_backtracks(tree_depth):
    tree, depth = tree_depth
    net = tree_net(tree, self_children=True)
    assert depth >= 2 and well_ordered(net, J_of(net))  # never vacuous: no filtering
    result = best_first(net, J_of(net))
    assert result.J == exhaustive(net, J_of(net)).J
    assert _no_backtracking(result) and len(result.path) >= 3  # it went two levels down


@settings(max_examples=150, deadline=None)
@given(ordered_trees())
def test_eq45_hill_climbing_reaches_the_best_leaf_without_backtracking(tree_depth):
    tree, depth = tree_depth
    net = tree_net(tree, self_children=False)
    assert depth >= 2 and conventional_condition(net, J_of(net))
    result = hill_climb(net, J_of(net))
    assert result.J == best_leaf(net) and _no_backtracking(result)
    assert best_first(net, J_of(net)).J == best_leaf(net)


def test_where_eq45_fails_hill_climbing_can_miss_the_best_leaf():
    """A counterexample exists and is found: a tree violating (45) on which hill-climbing
    ends on a worse leaf than the best one."""
    def misleads(tree):
        net = tree_net(tree, self_children=False)
        return (not conventional_condition(net, J_of(net))
                and hill_climb(net, J_of(net)).J > best_leaf(net))

    bad = find(trees(max_depth=2), misleads, settings=settings(max_examples=2000))
    net = tree_net(bad, self_children=False)
    assert hill_climb(net, J_of(net)).J > best_leaf(net)
