"""The paper's search theory: evaluation counts, model separations per level, the
convergence conditions and the effect of parameter errors (eqs. 22-23, 30-48, 52-53,
A1-A6).

Separations at level k of a net, over its expanded nodes (with self copies; a leaf
above the deepest level counts at every level below it too, as the search compares it
there):

- ``dh_star(k)`` (Delta-h*, eq. 31): the smallest |J_a - J_b| between two distinct
  models at level k;
- ``dh_bar(k)`` (Delta-h-bar, eq. 31): the largest |J_a - J_b| within one family at level
  k, a family being an expanded node's children together with that node (the paper's
  "each parent model is included", eq. 35) -- so it bounds how far a parent's J is from
  its best child's, eq. (38).

Well ordered, eq. (43): ``dh_star(k) > dh_bar(k+1)`` at every level; the conventional tree
needs eq. (45): ``2 dh_bar(k+1) < dh_star(k)``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

__all__ = [
    "Separation",
    "appendix_example",
    "condition_47",
    "conventional_condition",
    "evaluations_irregular",
    "evaluations_regular",
    "family_spreads",
    "first_order_change",
    "j_change_bound",
    "parameter_error_bound",
    "separations",
    "well_ordered",
]


def evaluations_regular(n, depth):
    """C of a best-first search without backtracking on a regular self-children tree,
    eq. (22): ``C = n + sum_{i=2}^{L} (n - 1) = n + (L - 1)(n - 1)``."""
    if n < 1 or depth < 1:
        raise ValueError(f"need n >= 1 and L >= 1, got n={n}, L={depth}")
    return n + (depth - 1) * (n - 1)


def evaluations_irregular(branching):
    """C on an irregular tree, eq. (23): ``C = n_01 + sum_{i=2}^{L} (n_{i-1,b} - 1)``.

    ``branching`` lists the branching factors of the nodes expanded along the search
    path: the root's n_01 first, then each best node's (its self copy included).
    """
    branching = list(branching)
    if not branching:
        raise ValueError("need at least the root's branching factor")
    return branching[0] + sum(b - 1 for b in branching[1:])


@dataclass(frozen=True)
class Separation:
    level: int
    dh_star: float  # smallest separation of distinct models at this level
    dh_bar: float  # largest spread within one family at this level (parent included)


def _levels(net, objective):
    """Expanded nodes per level and the families below each expanded node."""
    levels, families = {}, {}
    frontier = [(net.root, 0)]
    cache = {}

    def J(key):
        if key not in cache:
            cache[key] = float(objective(net.frame(key)))
        return cache[key]

    leaves = []  # (key, level) of nodes with no children
    while frontier:
        nxt = []
        for key, depth in frontier:
            kids = net.children(key, depth)
            if not kids:
                if key != net.root:
                    leaves.append((key, depth))
                continue
            fam = [(k, J(k)) for k in kids]
            if key != net.root:
                fam_values = [J(key)] + [v for _, v in fam]
            else:
                fam_values = [v for _, v in fam]
            families.setdefault(depth + 1, []).append((net.name(key), fam_values))
            levels.setdefault(depth + 1, {}).update(dict(fam))
            nxt += [(k, depth + 1) for k in kids]
        frontier = nxt
    # a leaf stands for itself at every level below it: the search compares it there too
    deepest = max(levels, default=0)
    for key, depth in leaves:
        for k in range(depth + 1, deepest + 1):
            levels[k][key] = cache[key]
    return levels, families


def separations(net, objective):
    """Delta-h* and Delta-h-bar (eq. 31) for every level of the net: list of Separation."""
    levels, families = _levels(net, objective)
    out = []
    for k in sorted(levels):
        values = sorted(levels[k].values())
        gaps = [b - a for a, b in itertools.pairwise(values)]
        spreads = [max(f) - min(f) for _, f in families.get(k, []) if f]
        out.append(Separation(k, min(gaps) if gaps else math.inf,
                              max(spreads) if spreads else 0.0))
    return out


def family_spreads(net, objective):
    """Delta-h-bar of each family (an expanded node with its children, eq. 35), per
    node: a list of ``(level of the children, node name, spread)``."""
    _, families = _levels(net, objective)
    return [(k, name, max(f) - min(f)) for k in sorted(families)
            for name, f in families[k] if f]


def well_ordered(net, objective):
    """Eq. (43): Delta-h*(k) > Delta-h-bar(k + 1) at every level."""
    sep = separations(net, objective)
    return all(a.dh_star > b.dh_bar for a, b in itertools.pairwise(sep))


def conventional_condition(net, objective):
    """Eq. (45): 2 Delta-h-bar(k + 1) < Delta-h*(k) at every level."""
    sep = separations(net, objective)
    return all(2 * b.dh_bar < a.dh_star for a, b in itertools.pairwise(sep))


def j_change_bound(dh):
    """Eq. (48): the evaluation error a parameter-set error may cause, |dJ| < dh / 2."""
    return dh / 2


def parameter_error_bound(j_of_theta, theta, dh, *, step=None, tol=1e-9, lower=-math.inf,
                          upper=math.inf):
    """The largest symmetric error delta_b of the parameter ``theta`` (eq. 46) for which
    |J(theta + d) - J(theta)| < dh / 2 (eq. 48) holds for all |d| < delta_b.

    ``j_of_theta`` is J as a function of the parameter for the true model.  Scans outward
    and bisects the first crossing on each side; a side reaches no further than the
    parameter's physical range [``lower``, ``upper``] (a mass >= 0), so there the bound is
    the distance to the range's end.
    """
    limit = j_change_bound(dh)
    j0 = j_of_theta(theta)
    step = step or max(abs(theta), 1.0) * 1e-3
    bounds = []
    for sign in (1, -1):
        room = (upper - theta) if sign > 0 else (theta - lower)
        lo, hi = 0.0, min(step, room)
        while hi < room and abs(j_of_theta(theta + sign * hi) - j0) < limit:
            lo, hi = hi, min(2 * hi, room)
            if hi > 1e12 * step:
                break
        if hi >= room and abs(j_of_theta(theta + sign * hi) - j0) < limit:
            bounds.append(room)  # the whole physical range keeps |dJ| within the bound
            continue
        while hi - lo > tol * max(1.0, hi):
            mid = 0.5 * (lo + hi)
            if abs(j_of_theta(theta + sign * mid) - j0) < limit:
                lo = mid
            else:
                hi = mid
        bounds.append(lo)
    return min(bounds)


def first_order_change(j_of_theta, theta, dtheta):
    """Eq. (53): the change of J a parameter error causes, ``(dJ/dtheta) dtheta =
    J(theta + dtheta) - J(theta)`` (the first-order difference of eq. 52)."""
    return j_of_theta(theta + dtheta) - j_of_theta(theta)


def condition_47(j_of_theta, theta, dthetas):
    """Eq. (47) at the true model: ``(dJ/dtheta) dtheta > 0`` for every error in
    ``dthetas`` (nonzero), i.e. any parameter error moves J up from its value at the true
    parameters (eq. 57), so the true model stays the best in its family."""
    return all(first_order_change(j_of_theta, theta, d) > 0 for d in dthetas if d != 0)


def _inside(bound):
    """The largest whole error strictly inside ``bound`` (eq. 48 is strict): 49 for 50."""
    return math.ceil(bound) - 1


def appendix_example():
    """The appendix's spring-mass example (Fig. A1), derived from its model space.

    Level 1 discriminates on the sum of the spring constants (eq. A2 with p = 1, q = 0),
    level 2 on omega^2 = sum(k) / m (p = 0, q = 1); the true system is the one-spring model
    with m1 = 1 (k = 100, omega^2 = 100).  At each level the separation Delta-h* of the
    models compared bounds the evaluation error by eq. (48), |dJ| < Delta-h*/2: that is
    (A3)-(A4) (the spring-constant ranges) and the +-25 on omega^2.  (A5) and (A6) put
    each model's J at the worst whole error inside that bound, in the adverse direction
    (toward the wrong model), and check that the search still picks the right one:
    49 < 51 and 24 < 26.  Returns the separations, bounds, both inequalities, the
    omega_1^2 range (the paper prints 75 < omega_1^2 < 124; the strict bound gives
    (75, 125), and the whole values that select m1 are 76..124).
    """
    from models.spring_mass import appendix_space

    kb = appendix_space()
    true = kb["a1_one_spring_m1"]
    level1 = {n: kb[n].get("sum_k") for n in ("a1_one_spring", "a1_two_springs")}
    left = {n: kb[n].get("omega2") for n in ("a1_one_spring_m1", "a1_one_spring_m4")}
    right = {n: kb[n].get("omega2") for n in ("a1_two_springs_m4", "a1_two_springs_w150")}
    # level 1 (eq. A2: J = sum k): the measured J^m is the true system's
    measured1 = true.get("sum_k")
    dh1 = min(abs(a - b) for a, b in itertools.combinations(level1.values(), 2))
    half1 = j_change_bound(dh1)  # eq. (48)
    k1 = (level1["a1_one_spring"] - half1, level1["a1_one_spring"] + half1)  # (A3)
    k2 = (level1["a1_two_springs"] - half1, level1["a1_two_springs"] + half1)  # (A4)
    e1 = _inside(half1)  # 49: the models' J near the error limit, each toward the other
    j_left = level1["a1_one_spring"] + e1 * (1 if level1["a1_two_springs"] > measured1 else -1)
    j_right = level1["a1_two_springs"] - e1 * (1 if level1["a1_two_springs"] > measured1
                                               else -1)
    a5 = (abs(j_left - measured1), abs(j_right - measured1))  # (A5): 49 < 51
    branch = "a1_one_spring" if a5[0] < a5[1] else "a1_two_springs"
    # level 2 (J = omega^2) below the branch chosen
    measured2 = true.get("omega2")
    dh2 = min(abs(a - b) for a, b in itertools.combinations(left.values(), 2))
    half2 = j_change_bound(dh2)
    e2 = _inside(half2)  # 24: both models' omega^2 off by the same error, at the limit
    a6 = tuple(abs(v + e2 - measured2) for v in left.values())  # (A6): 24 < 26
    w_range = (measured2 - half2, measured2 + half2)
    wrong = left["a1_one_spring_m4"]
    chosen = [w for w in range(0, 2 * int(measured2) + 1)
              if abs(w - measured2) < half2
              and abs(w - measured2) < abs(wrong + (w - measured2) - measured2)]
    return {"dh_star_level1": dh1, "k1_bounds": k1, "k2_bounds": k2,
            "level1_worst_error": e1, "J_left": j_left, "J_right": j_right, "A5": a5,
            "branch_selected": branch, "dh_star_level2": dh2, "level2_worst_error": e2,
            "A6": a6, "omega1_squared_range": w_range,
            "integer_omega1_squared_that_select_m1": (min(chosen), max(chosen)),
            "right_branch_separation": abs(right["a1_two_springs_w150"]
                                           - right["a1_two_springs_m4"])}
