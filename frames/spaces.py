"""Regular model spaces as knowledge bases, in the three storage layouts of eqs. (24)-(27)."""

from itertools import product

from .kb import KnowledgeBase

__all__ = ["LAYOUTS", "model_name", "regular_space"]

LAYOUTS = ("none", "common", "all")


def model_name(digits):
    """The frame name of the model whose distinguishing parameters are ``digits``."""
    return "m" + "_".join(map(str, digits))


def regular_space(n, depth, k, *, inherit="all"):
    """A regular model space of N = n**depth models (eq. 20) with k common parameters.

    Model ``d = (d_1, ..., d_L)`` (each ``d_j`` in ``0..n-1``, L = ``depth``) reads the
    common parameters ``s1..sk`` (values ``1.0..k``) and the distinguishing parameters
    ``v1..vL`` with ``v_j = d_j``.  The layouts store the same models differently:

    ``"none"``
        N frames with no parents, each storing its k + L values: N(k + L) (eq. 24).
    ``"common"``
        a ``common`` frame storing ``s1..sk``; N children each storing its L values
        ``v_j``: NL + k (eq. 25).
    ``"all"``
        ``common`` stores ``s1..sk`` and, as *defaults*, the prototype's values
        ``v_j = 0``.  Model ``0...0`` (the prototype) is a child of ``common`` and stores
        ``v1 = 0``; every other model is a child of the model with its last nonzero
        digit set to 0 (each prototype reappears among its own children) and stores the
        one ``v_j`` that digit gives: N + k values (eq. 27).

    Only value facets are counted (see :meth:`KnowledgeBase.count_values`).

    >>> regular_space(2, 3, 4, inherit="all").count_values()  # N + k = 8 + 4
    12
    """
    if inherit not in LAYOUTS:
        raise ValueError(f"inherit must be one of {LAYOUTS}, got {inherit!r}")
    if n < 1 or depth < 1 or k < 0:
        raise ValueError(f"need n >= 1, depth >= 1, k >= 0; got n={n}, depth={depth}, k={k}")
    kb = KnowledgeBase()
    common = {f"s{i + 1}": float(i + 1) for i in range(k)}
    if inherit != "none":
        root = kb.create("common", slots=common)
    for d in product(range(n), repeat=depth):  # lexicographic: parents before children
        own = {f"v{j + 1}": dj for j, dj in enumerate(d)}
        if inherit == "none":
            kb.create(model_name(d), slots=common | own)
        elif inherit == "common":
            kb.create(model_name(d), parents=["common"], slots=own)
        else:
            nonzero = [j for j, dj in enumerate(d) if dj]
            if not nonzero:
                for j in range(depth):
                    root.define(f"v{j + 1}", default=0)
                kb.create(model_name(d), parents=["common"], slots={"v1": 0})
                continue
            j = nonzero[-1]
            parent = d[:j] + (0,) + d[j + 1:]
            kb.create(model_name(d), parents=[model_name(parent)], slots={f"v{j + 1}": d[j]})
    return kb
