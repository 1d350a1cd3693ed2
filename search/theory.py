"""The paper's search theory: evaluation counts, model separations per level, the
convergence conditions and the effect of parameter errors (eqs. 22-23, 30-48, A1-A6).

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
    "conventional_condition",
    "evaluations_irregular",
    "evaluations_regular",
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
            families.setdefault(depth + 1, []).append(fam_values)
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
        spreads = [max(f) - min(f) for f in families.get(k, []) if f]
        out.append(Separation(k, min(gaps) if gaps else math.inf,
                              max(spreads) if spreads else 0.0))
    return out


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


def parameter_error_bound(j_of_theta, theta, dh, *, step=None, tol=1e-9):
    """The largest symmetric error delta_b of the parameter ``theta`` (eq. 46) for which
    |J(theta + d) - J(theta)| < dh / 2 (eq. 48) holds for all |d| < delta_b.

    ``j_of_theta`` is J as a function of the parameter for the true model.  Scans outward
    and bisects the first crossing on each side.
    """
    limit = j_change_bound(dh)
    j0 = j_of_theta(theta)
    step = step or max(abs(theta), 1.0) * 1e-3
    bounds = []
    for sign in (1, -1):
        lo, hi = 0.0, step
        while abs(j_of_theta(theta + sign * hi) - j0) < limit:
            lo, hi = hi, 2 * hi
            if hi > 1e12 * step:
                break
        while hi - lo > tol * max(1.0, hi):
            mid = 0.5 * (lo + hi)
            if abs(j_of_theta(theta + sign * mid) - j0) < limit:
                lo = mid
            else:
                hi = mid
        bounds.append(lo)
    return min(bounds)


def appendix_example():
    """The appendix's spring-mass example (Fig. A1), reproduced from its model values.

    Level 1 discriminates on the sum of the spring constants (eq. A2 with p = 1, q = 0):
    one spring 100, two springs 200 N/m.  Level 2 on omega^2 = sum(k)/m (p = 0, q = 1):
    left branch 100 and 50, right branch 100 and 150 rad^2/s^2.  Returns the bounds of
    eqs. (A3)-(A4), the choices of (A5) and (A6) and the omega_1^2 range.
    """
    from models.spring_mass import appendix_space

    kb = appendix_space()
    level1 = {n: kb[n].get("sum_k") for n in ("a1_one_spring", "a1_two_springs")}
    left = {n: kb[n].get("omega2") for n in ("a1_one_spring_m1", "a1_one_spring_m4")}
    right = {n: kb[n].get("omega2") for n in ("a1_two_springs_m4", "a1_two_springs_w150")}
    dh1 = abs(level1["a1_two_springs"] - level1["a1_one_spring"])  # Delta-h*(1) = 100
    half1 = j_change_bound(dh1)  # eq. (A3): 50
    k1 = (level1["a1_one_spring"] - half1, level1["a1_one_spring"] + half1)
    k2 = (level1["a1_two_springs"] - half1, level1["a1_two_springs"] + half1)
    # (A5): true system m1 = 1, k = 100, so J^m = 100 at level 1; parameters at the error
    # limit make the models read 149 (left) and 151 (right)
    measured = 100.0
    a5 = (abs(149.0 - measured), abs(151.0 - measured))
    dh2 = min(abs(a - b) for a, b in itertools.combinations(left.values(), 2))  # 50
    half2 = j_change_bound(dh2)  # 25
    # (A6): omega^2 of both left models off by +24: 124 and 74 against 100
    a6 = (abs(left["a1_one_spring_m1"] + 24 - measured),
          abs(left["a1_one_spring_m4"] + 24 - measured))
    w_range = (left["a1_one_spring_m1"] - half2, left["a1_one_spring_m1"] + half2)
    # integer estimates omega_1^2 = 100 + e (both left models shifted by e) that still
    # select m1 with the margin of eq. (48)
    chosen = [w for w in range(0, 201) if abs(w - measured) < half2
              and abs(w - measured) < abs(left["a1_one_spring_m4"] + (w - 100) - measured)]
    return {"dh_star_level1": dh1, "k1_bounds": k1, "k2_bounds": k2, "A5": a5,
            "dh_star_level2": dh2, "A6": a6, "omega1_squared_range": w_range,
            "integer_omega1_squared_that_select_m1": (min(chosen), max(chosen)),
            "right_branch_separation": abs(right["a1_two_springs_w150"]
                                           - right["a1_two_springs_m4"])}
