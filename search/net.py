"""Discrimination nets over model frames: built whole (networkx) or generated lazily.

A net is a rooted tree of models ordered by level of abstraction (eq. 19,
``LA = C(v) - C(v_j)``: the number of distinguishing parameters a model leaves
unspecified).  The search walks *expanded nodes* ``(key, depth)``: with
``self_children=True`` (the paper's variant) every prototype reappears among its own
children one level down, standing for "this model, no further detail"; its J is not
computed twice.  With ``self_children=False`` the tree is the conventional one.

Both kinds of net answer ``children(key, depth)`` (the keys one level down, the self copy
first) and ``frame(key)`` (what the objective J is given).
"""

from __future__ import annotations

import networkx as nx

from frames import NOTHING, SlotMissing

__all__ = ["GraphNet", "LazyNet", "discrimination_net", "frame_net", "regular_lazy_net",
           "tree_net"]


class GraphNet:
    """A discrimination net held whole as a networkx DiGraph (edges parent -> child).

    Node attributes: ``frame`` (what J is given; default the key), ``level`` (number of
    distinguishing parameters specified) and ``LA`` (eq. 19).  Edge attribute
    ``parameter``: the index of the distinguishing parameter the child adds (default: the
    parent's level, i.e. one parameter per level).
    """

    def __init__(self, graph, root, *, self_children=True, n_parameters=None):
        if root not in graph:
            raise ValueError(f"root {root!r} is not a node of the net")
        if not nx.is_tree(graph.to_undirected(as_view=True)) or any(
                graph.in_degree(n) > 1 for n in graph):
            raise ValueError("a discrimination net must be a rooted tree")
        self.graph, self.root, self.self_children = graph, root, self_children
        depth = nx.shortest_path_length(graph, root)
        for n, d in depth.items():
            graph.nodes[n].setdefault("level", d)
        self.n_parameters = n_parameters or max(depth.values())
        for n in graph:
            graph.nodes[n]["LA"] = self.n_parameters - graph.nodes[n]["level"]  # eq. (19)

    def __repr__(self):
        kind = "self-children" if self.self_children else "conventional"
        return (f"GraphNet({self.graph.number_of_nodes() - 1} models, "
                f"{self.n_parameters} levels, {kind})")

    def frame(self, key):
        return self.graph.nodes[key].get("frame", key)

    def name(self, key):
        f = self.frame(key)
        return getattr(f, "name", str(key))

    def _parameter(self, parent, child):
        return self.graph.edges[parent, child].get("parameter", self.graph.nodes[parent]["level"])

    def children(self, key, depth):
        succ = list(self.graph.successors(key))
        if not self.self_children:
            return succ if depth == self.graph.nodes[key]["level"] else []
        proper = [c for c in succ if self._parameter(key, c) == depth]
        deeper = any(self._parameter(key, c) > depth for c in succ)
        if key == self.root:  # the root is no model: it never reappears below itself
            return proper
        return ([key] if proper or deeper else []) + proper

    def models(self):
        """Every model of the net (all nodes but the root)."""
        return [n for n in self.graph if n != self.root]


class LazyNet:
    """A net whose children are generated on demand, so that it is never built whole.

    ``children(key, depth)`` returns the keys one level below the expanded node; a key
    equal to ``key`` is its self copy.  ``frame(key)`` maps a key to what J is given
    (default: the key itself).
    """

    def __init__(self, root, children, *, frame=None, name=None, self_children=True):
        self.root, self._children, self.self_children = root, children, self_children
        self._frame = frame or (lambda key: key)
        self._name = name or (lambda key: getattr(self._frame(key), "name", str(key)))

    def __repr__(self):
        return f"LazyNet(root={self.root!r})"

    def children(self, key, depth):
        return list(self._children(key, depth))

    def frame(self, key):
        return self._frame(key)

    def name(self, key):
        return self._name(key)


def _null(value):
    return value is NOTHING or value is None or value is False or value == 0 or value == ""


def _specified(frame, parameter):
    slots = (parameter,) if isinstance(parameter, str) else tuple(parameter)
    values = []
    for s in slots:
        try:
            values.append(frame.get(s))
        except SlotMissing:
            values.append(NOTHING)
    return None if all(_null(v) for v in values) else tuple(values)


def discrimination_net(kb, parameters, *, root, frames=None, self_children=True):
    """Build the net of ``kb``'s models from an ordering of distinguishing parameters.

    Parameters
    ----------
    kb : frames.KnowledgeBase
    parameters : list
        The distinguishing parameters v_1..v_L in search order; each a slot name or a
        tuple of slot names (specified when any of them is set and not null: None, 0,
        False, "" and missing are null).
    root : str
        The root frame (holds the common parameters s; it is no model itself).
    frames : list of str, optional
        The models; default every frame but the root whose ``in_space`` slot is not False.

    A model's level is the number of parameters it specifies; its parent in the net is the
    model that specifies the same values of all of them but the last (the root when
    there is none).  The net's edges carry that parameter's index.
    """
    if frames is None:
        frames = [f.name for f in kb if f.name != root and _in_space(f)]
    values = {}
    for name in frames:
        spec = [_specified(kb[name], p) for p in parameters]
        values[name] = spec
    g = nx.DiGraph()
    g.add_node(root, frame=kb[root], level=0)
    for name in frames:
        g.add_node(name, frame=kb[name], level=sum(v is not None for v in values[name]))
    for name in frames:
        spec = values[name]
        given = [j for j, v in enumerate(spec) if v is not None]
        if not given:
            raise ValueError(f"frame {name!r} specifies none of the distinguishing "
                             f"parameters {parameters}; it cannot be placed in the net")
        last = given[-1]
        want = spec[:last] + [None] + spec[last + 1:]
        parents = [p for p in frames if values[p] == want]
        if len(parents) > 1:  # the nearest along the precedence list
            order = [f.name for f in kb[name].precedence]
            parents.sort(key=lambda p: order.index(p) if p in order else len(order))
        g.add_edge(parents[0] if parents else root, name, parameter=last)
    return GraphNet(g, root, self_children=self_children, n_parameters=len(parameters))


def _in_space(frame):
    try:
        return frame.get("in_space") is not False
    except SlotMissing:
        return True


def tree_net(tree, *, self_children=True, root="root"):
    """A GraphNet from nested data: ``{name: (J, {child: (J, {...}), ...}), ...}``.

    Node attribute ``J`` holds the value; handy for the theory and its tests.
    """
    g = nx.DiGraph()
    g.add_node(root, level=0)

    def add(parent, sub, level):
        for name, (value, kids) in sub.items():
            g.add_node(name, J=value, level=level)
            g.add_edge(parent, name)
            add(name, kids, level + 1)

    add(root, tree, 1)
    return GraphNet(g, root, self_children=self_children)


def frame_net(kb, root, *, children_slot="children", self_children=True):
    """A lazy net over frames whose ``children`` slot (an if-needed demon, typically)
    lists the frames one level down; only the frames the search visits are made."""
    def children(frame, depth):
        kids = list(frame.get(children_slot) or [])
        return [kb[k] if isinstance(k, str) else k for k in kids]

    return LazyNet(kb[root], children, self_children=self_children)


def regular_lazy_net(n, depth):
    """The regular self-children space of n**depth models (eq. 20), generated lazily.

    A model is a tuple of ``depth`` digits in ``0..n-1``; digit j is v_j, and 0 is the
    prototype's value, so the child with digit 0 *is* its parent (the self copy).  The
    root's n children are the level-1 prototypes ``(v, 0, ..., 0)``.
    """
    if n < 1 or depth < 1:
        raise ValueError(f"need n >= 1 and depth >= 1, got n={n}, depth={depth}")

    def children(key, d):
        if d == depth:
            return []
        if d == 0:
            return [(v,) + (0,) * (depth - 1) for v in range(n)]
        return [key[:d] + (v,) + key[d + 1:] for v in range(n)]

    return LazyNet((), children, name=lambda k: "".join(map(str, k)) or "root")
