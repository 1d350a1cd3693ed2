"""Search strategies over a discrimination net: one frontier loop, each strategy a thin
function over it (as in Norvig's PAIP ``tree-search``).

Every strategy returns a :class:`SearchResult`: the best model, its J, the number of model
evaluations C (a model whose J was computed is not counted again, so a self copy costs
nothing), the path of model names from the root, a trace, and ``exact`` (whether J met the
threshold).
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
from dataclasses import dataclass, field

__all__ = ["SearchResult", "best_first", "exhaustive", "hill_climb", "search"]

log = logging.getLogger(__name__)


@dataclass
class SearchResult:
    """What a search found and what it cost."""

    key: object  # the net key of the best model
    frame: object  # what J was given for it (a frame, usually)
    name: str
    J: float
    evaluations: int  # C: distinct models whose J was computed
    path: list  # model names from the root (the root's own name first)
    exact: bool  # J <= threshold
    strategy: str
    searched: bool = True  # False when the previous model was kept
    trace: list = field(default_factory=list)

    def to_dict(self):
        return {"model": self.name, "J": self.J, "evaluations": self.evaluations,
                "exact": self.exact, "path": list(self.path), "strategy": self.strategy,
                "searched": self.searched}


class _Scorer:
    """J with memory: each model key is evaluated once; children may go through an
    executor (concurrent.futures)."""

    def __init__(self, net, objective, executor):
        self.net, self.objective, self.executor = net, objective, executor
        self.cache = {}

    def __call__(self, keys):
        todo = [k for k in dict.fromkeys(keys) if k not in self.cache]
        if self.executor is not None and len(todo) > 1:
            values = list(self.executor.map(self.objective, [self.net.frame(k) for k in todo]))
        else:
            values = [self.objective(self.net.frame(k)) for k in todo]
        for k, v in zip(todo, values, strict=True):
            v = float(v)
            if math.isnan(v):
                raise ValueError(f"J of model {self.net.name(k)!r} is NaN")
            self.cache[k] = v
        return [self.cache[k] for k in keys]


def search(net, objective, combine, *, threshold=0.0, previous=None, executor=None,
           strategy="search", max_steps=None, goal=None):
    """The one frontier loop.

    The frontier holds evaluated, unexpanded nodes ``(J, -depth, tie, key, depth, path)``.
    Each step takes the front node; stops if it meets ``threshold`` or is a leaf;
    otherwise evaluates its children and lets ``combine(new, rest)`` make the next
    frontier (``None`` from combine means "exhausted": the best model seen is returned).

    ``goal(key, J)``, when given, replaces both stops: the search ends at the first leaf
    at the front that is a goal; a leaf that is not is dropped and the search goes on
    (ending, when the frontier empties, with the best model seen).
    """
    score = _Scorer(net, objective, executor)
    trace = []
    if previous is not None:  # the root holds the previously identified model
        (j_prev,) = score([previous])
        trace.append({"step": 0, "kept_check": net.name(previous), "J": j_prev})
        if j_prev <= threshold:
            return SearchResult(previous, net.frame(previous), net.name(previous), j_prev,
                                len(score.cache), [net.name(previous)], True, strategy,
                                searched=False, trace=trace)
    tie = itertools.count()
    root_name = net.name(net.root)
    paths = {}  # the path by which each model was first reached

    def expand(key, depth, path):
        kids = net.children(key, depth)
        values = score(kids)
        for k in kids:
            paths.setdefault(k, path + [net.name(k)])
        trace.append({"step": len(trace), "expanded": net.name(key), "depth": depth,
                      "children": [(net.name(k), v) for k, v in zip(kids, values,
                                                                    strict=True)]})
        return [(v, -(depth + 1), next(tie), k, depth + 1, path + [net.name(k)])
                for k, v in zip(kids, values, strict=True)]

    frontier = combine(expand(net.root, 0, [root_name]), [])
    steps = 0
    while frontier:
        best = frontier[0]
        j, _, _, key, depth, path = best
        leaf = not net.children(key, depth)
        if goal is not None:
            if leaf and goal(key, j):
                return SearchResult(key, net.frame(key), net.name(key), j, len(score.cache),
                                    path, True, strategy, trace=trace)
            if leaf:
                frontier = frontier[1:]
                continue
        elif j <= threshold or leaf:
            return SearchResult(key, net.frame(key), net.name(key), j, len(score.cache), path,
                                j <= threshold, strategy, trace=trace)
        steps += 1
        if max_steps is not None and steps > max_steps:
            break
        frontier = combine(expand(key, depth, path), frontier[1:])
        if frontier is None:
            break
    if not score.cache:
        raise ValueError("the net has no models")
    key = min(score.cache, key=score.cache.get)
    return SearchResult(key, net.frame(key), net.name(key), score.cache[key], len(score.cache),
                        paths.get(key, [root_name, net.name(key)]),
                        score.cache[key] <= threshold, strategy, trace=trace)


def _best_first_combine(new, rest):
    # sorted by J; among equal J the deeper node first, so a self copy carries on down
    return list(heapq.merge(sorted(new), rest))


def best_first(net, objective, *, threshold=0.0, previous=None, executor=None, goal=None):
    """Best-first search (the paper's): a queue of evaluated nodes sorted by J; expand the
    best; stop when the front node meets ``threshold`` or is a leaf (or, with ``goal``, at
    the first leaf that is a goal: see :func:`search`).

    ``previous`` (a key of the net) is the previously identified model held at the root:
    kept, with one evaluation, while its J meets the threshold.
    """
    return search(net, objective, _best_first_combine, threshold=threshold,
                  previous=previous, executor=executor, strategy="best-first", goal=goal)


def hill_climb(net, objective, *, threshold=0.0, previous=None, executor=None, goal=None):
    """Hill-climbing: go down to the best child at each level, never back."""
    return search(net, objective, lambda new, rest: sorted(new)[:1], threshold=threshold,
                  previous=previous, executor=executor, strategy="hill-climb", goal=goal)


def exhaustive(net, objective, *, threshold=0.0, executor=None):
    """Evaluate every model of the net (breadth-first) and return the best: C = N."""
    def breadth_first(new, rest):
        # only nodes with children stay on the frontier, so the loop never stops early
        frontier = rest + [n for n in new if net.children(n[3], n[4])]
        return frontier or None

    result = search(net, objective, breadth_first, threshold=-math.inf, executor=executor,
                    strategy="exhaustive")
    result.exact = result.J <= threshold
    return result
