"""The paper's search theory checked on generated trees: eqs. (22), (23), (43), (45),
the parameter-error bounds (46)-(48) and the appendix example (A3)-(A6)."""

import itertools

import pytest
from hypothesis import HealthCheck, assume, find, given, settings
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
    """Random irregular trees of J values (integers 1..200, so J never meets 0)."""
    counter = itertools.count()

    def sub(depth):
        if depth > max_depth:
            return {}
        n = draw(st.integers(0 if depth > 1 else 2, max_branch))
        out = {}
        for _ in range(n):
            out[f"m{next(counter)}"] = (draw(st.integers(1, 200)), sub(depth + 1))
        return out

    return sub(1)


def best_leaf(net):
    return min(net.graph.nodes[n]["J"] for n in net.models() if not net.graph.out_degree(n))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(trees())
def test_well_ordered_trees_give_the_exhaustive_optimum(tree):
    net = tree_net(tree, self_children=True)
    assume(well_ordered(net, J_of(net)))
    assert best_first(net, J_of(net)).J == exhaustive(net, J_of(net)).J


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(trees())
def test_conventional_trees_under_eq45_give_the_best_leaf(tree):
    net = tree_net(tree, self_children=False)
    assume(conventional_condition(net, J_of(net)))
    assert best_first(net, J_of(net)).J == best_leaf(net)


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
