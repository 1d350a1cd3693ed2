"""The frame runtime: prototype frames, slots with facets, active values, inheritance, messages.

A frame is a prototype (LOOPS, Flavors, FRL): a name, an ordered list of parent frames
(ISA links) and its own slots.  Reads walk the C3 precedence list, nearest frame first;
writes touch only the frame written (think of ``collections.ChainMap``).

Glossary
--------
precedence list
    The C3 linearization of a frame and its ancestors (Python's MRO rule).
facet
    One of ``value``, ``default``, ``require``, ``if_needed``, ``if_added``,
    ``if_removed`` of a slot in one frame.
demon
    A procedure attached to a slot: ``if_needed(frame, slot) -> value`` computes a
    missing value; ``if_added(frame, slot, new, old)`` and
    ``if_removed(frame, slot, new, old)`` react to writes (``new`` is ``NOTHING`` on
    removal, ``old`` is ``NOTHING`` when there was no value).
active value
    A stored value wrapped in get/put functions (LOOPS): ``get(frame, slot, inner)``
    returns what a read sees, ``put(frame, slot, new)`` returns what is stored.
receiver
    The frame a read or message was addressed to.  Inherited demons and methods run
    with the receiver, never with the frame they were found in.

Frames are made by a :class:`frames.KnowledgeBase`, which owns the ISA links.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from .errors import FrameError, InheritanceError, RequireError, SlotMissing, UnknownSelector

__all__ = [
    "NOTHING",
    "FACETS",
    "QUALIFIERS",
    "ActiveValue",
    "Explanation",
    "Frame",
    "c3_linearization",
    "explain",
    "send",
    "send_all",
]


class _Nothing:
    """The absence of a facet (``None`` is a legitimate slot value)."""

    __slots__ = ()

    def __repr__(self):
        return "NOTHING"

    def __bool__(self):
        return False

    def __reduce__(self):  # keep the singleton through pickling (executors)
        return "NOTHING"


NOTHING = _Nothing()
FACETS = ("value", "default", "require", "if_needed", "if_added", "if_removed")
QUALIFIERS = ("around", "before", "primary", "after")


class _Slot:
    """The facets one frame holds for one slot."""

    __slots__ = FACETS

    def __init__(self):
        for facet in FACETS:
            setattr(self, facet, NOTHING)

    def empty(self):
        return all(getattr(self, f) is NOTHING for f in FACETS)


class ActiveValue:
    """A stored value wrapped in get/put functions; ``inner`` may be another ActiveValue.

    An innermost ``inner`` of ``NOTHING`` means "the value the slot would otherwise
    resolve to", so a wrapper can sit on an inherited value (as in LOOPS).
    """

    __slots__ = ("inner", "get", "put", "precedence")

    def __init__(self, inner=NOTHING, get=None, put=None, precedence=0):
        self.inner, self.get, self.put, self.precedence = inner, get, put, precedence

    def chain(self):
        """The wrappers from outermost to innermost."""
        out, av = [], self
        while isinstance(av, ActiveValue):
            out.append(av)
            av = av.inner
        return out

    def __repr__(self):
        return f"ActiveValue({self.inner!r}, precedence={self.precedence})"


@dataclass(frozen=True)
class Explanation:
    """How one read resolved: the user's "why" (see :func:`explain`)."""

    frame: str  # the frame whose facet answered
    slot: str
    facet: str  # "value", "default", "if_needed" or "cache"
    position: int  # index of that frame in the receiver's precedence list
    value: object
    demon_run: bool = False
    cache_hit: bool = False
    active: bool = False  # an active value's get functions shaped the value

    def __str__(self):
        how = ("memoized demon result" if self.cache_hit
               else "demon run" if self.demon_run else self.facet)
        act = " through active value(s)" if self.active else ""
        return (f"{self.slot} = {self.value!r}: {how}{act} of {self.frame!r} "
                f"(precedence position {self.position})")


class _Reads:
    """The slots one running demon has read; compared by identity."""

    __slots__ = ("pairs", "frame", "slot")

    def __init__(self, frame, slot):
        self.pairs = set()
        self.frame, self.slot = frame, slot


class Reading(threading.local):
    """The demons running now, per thread (a knowledge base holds one): reads made while
    a demon runs are its dependencies, and only the reads of its own thread."""

    def __init__(self):
        self.stack = []

    def __reduce__(self):  # a copy (an executor's pickle) starts with no demon running
        return (Reading, ())


def _name(x):
    return getattr(x, "name", x)


def c3_linearization(name, parents, parent_lists):
    """C3 merge of ``parent_lists`` (each a precedence list) and the ``parents`` order.

    Returns ``[name, ...]``; raises :class:`InheritanceError` naming the frames it cannot
    order.  Works on any hashable items, so the knowledge base can check a file before
    it builds a single frame.

    >>> c3_linearization("D", ["B", "C"], [["B", "A"], ["C", "A"]])
    ['D', 'B', 'C', 'A']
    """
    if len(set(parents)) != len(parents):
        raise InheritanceError(f"frame {_name(name)!r} lists a parent twice: "
                               f"{[_name(p) for p in parents]}")
    seqs = [list(s) for s in parent_lists if s] + ([list(parents)] if parents else [])
    out = [name]
    while seqs:
        for seq in seqs:
            head = seq[0]
            if not any(head in other[1:] for other in seqs):
                break
        else:
            heads = sorted({str(getattr(s[0], "name", s[0])) for s in seqs})
            raise InheritanceError(
                f"no consistent precedence order (C3) for frame {_name(name)!r}: its ancestors "
                f"{', '.join(map(repr, heads))} are ordered both ways")
        out.append(head)
        seqs = [s[1:] if s[0] == head else s for s in seqs]
        seqs = [s for s in seqs if s]
    return out


def _same(a, b):
    """Whether writing ``b`` over ``a`` changes nothing (arrays and odd types: changes)."""
    if a is b:
        return True
    try:
        return type(a) is type(b) and bool(a == b)
    except Exception:  # noqa: BLE001 - ambiguous comparisons count as a change
        return False


class Frame:
    """A prototype frame; create frames through :meth:`KnowledgeBase.create`.

    >>> from frames import KnowledgeBase
    >>> kb = KnowledgeBase()
    >>> root = kb.create("spring_mass", slots={"k": 100.0, "m": 1.0})
    >>> heavy = kb.create("heavy", parents=["spring_mass"], slots={"m": 2.0})
    >>> heavy.get("k"), heavy.get("m")
    (100.0, 2.0)
    """

    __slots__ = ("name", "kb", "parents", "precedence", "_slots", "_methods", "_children",
                 "_resolved", "_memo", "_dependents", "_reading", "__weakref__")

    def __init__(self, name, kb):
        self.name = name
        self.kb = kb
        self.parents = ()
        self.precedence = (self,)
        self._slots = {}  # slot name -> _Slot (own facets only)
        self._methods = {}  # selector -> {qualifier: function}
        self._children = []
        self._resolved = {}  # read acceleration: slot -> value; never semantic
        self._memo = {}  # demon results of *this* frame as receiver
        self._dependents = {}  # slot -> {(frame, slot)} memo entries that read it here
        self._reading = kb._reading  # demons running now, per thread (the KB's)

    def __repr__(self):
        isa = " isa " + ", ".join(p.name for p in self.parents) if self.parents else ""
        return f"<Frame {self.name}{isa}>"

    # -- reading -----------------------------------------------------------------
    # ``get`` has two versions: while no demon runs anywhere, a read records nothing and
    # is a dictionary lookup; while one runs, reads are recorded as its dependencies.  The
    # class swaps them as the first demon starts and the last one ends (a test per read
    # cost 20% of a warm read, which is 2x a Python attribute lookup without it)
    _demons = 0  # demons running now, in any thread and knowledge base
    _swap = threading.Lock()

    def get(self, slot):
        """The slot's value as this frame sees it; :class:`SlotMissing` if none."""
        try:
            return self._resolved[slot]
        except KeyError:
            pass  # resolve outside the handler: no chained KeyError in tracebacks
        return self._find(slot).value

    _get_fast = get

    def _get_recording(self, slot):
        for reads in self._reading.stack:  # this thread's running demons depend on it
            reads.pairs.add((self, slot))
        try:
            return self._resolved[slot]
        except KeyError:
            pass
        return self._find(slot).value

    @classmethod
    def _demon_started(cls, delta):
        with cls._swap:
            cls._demons += delta
            cls.get = cls._get_recording if cls._demons else cls._get_fast

    def explain(self, slot):
        """Read ``slot`` and say how it resolved (an :class:`Explanation`)."""
        for reads in self._reading.stack:
            reads.pairs.add((self, slot))
        return self._find(slot)

    def _candidates(self):
        """(position, frame, facet) in the read order of the knowledge base."""
        prec = self.precedence
        if self.kb.order == "Z":  # nearest frame wins, LOOPS and CLOS
            for i, f in enumerate(prec):
                yield i, f, "value"
                yield i, f, "default"
                yield i, f, "if_needed"
        else:  # "N": values anywhere, then defaults, then demons (FRL fget-n)
            for i, f in enumerate(prec):
                yield i, f, "value"
            for facet in ("default", "if_needed"):
                for i, f in enumerate(prec):
                    yield i, f, facet

    def _find(self, slot):
        how = self._scan(slot, self._candidates())
        if not how.active:  # active values run their get functions on every read
            self._resolved[slot] = how.value
        return how

    def _scan(self, slot, candidates):
        for pos, f, facet in candidates:
            facets = f._slots.get(slot)
            x = NOTHING if facets is None else getattr(facets, facet)
            if x is NOTHING:
                continue
            if facet == "if_needed":
                # the receiver's memo of this demon's result answers where the demon sits
                # in the read order, so wrappers nearer than the demon shape it every time
                if slot in self._memo:
                    return Explanation(f.name, slot, facet, pos, self._memo[slot],
                                       cache_hit=True)
                return Explanation(f.name, slot, facet, pos, self._run_demon(slot, x),
                                   demon_run=True)
            if isinstance(x, ActiveValue):
                chain = x.chain()
                base = Explanation(f.name, slot, facet, pos, chain[-1].inner)
                if base.value is NOTHING:  # the wrapper sits on what would resolve otherwise
                    base = self._scan(slot, candidates)
                value = base.value
                for av in reversed(chain):
                    if av.get is not None:
                        value = av.get(self, slot, value)
                return Explanation(base.frame, slot, base.facet, base.position, value,
                                   base.demon_run, base.cache_hit, active=True)
            return Explanation(f.name, slot, facet, pos, x)
        raise SlotMissing(self.name, slot)

    def _run_demon(self, slot, demon):
        stack = self._reading.stack
        for i, running in enumerate(stack):
            if running.frame is self and running.slot == slot:
                cycle = " -> ".join(f"{r.frame.name}.{r.slot}" for r in stack[i:])
                raise FrameError(f"frame {self.name!r}, slot {slot!r}: its if_needed demon "
                                 f"needs its own value (cycle {cycle} -> {self.name}.{slot})")
        reads = _Reads(self, slot)
        stack.append(reads)
        Frame._demon_started(+1)
        try:
            value = demon(self, slot)
        finally:
            for i in range(len(stack) - 1, -1, -1):  # remove *this* record
                if stack[i] is reads:
                    del stack[i]
                    break
            Frame._demon_started(-1)
        self._memo[slot] = value  # the read acceleration is set by _find, outside wrappers
        reads.pairs.add((self, slot))  # a new value or default here would shadow it
        self._depend(reads.pairs, slot)
        return value

    def _depend(self, pairs, slot):
        """Register this frame's memo of ``slot`` with every (frame, slot) it read."""
        for frame, read in pairs:
            frame._dependents.setdefault(read, set()).add((self, slot))

    # -- invalidation --------------------------------------------------------------
    def _invalidate(self, slot):
        """Forget this frame's memo of ``slot`` and every memo that read it here."""
        self._memo.pop(slot, None)
        self._resolved.pop(slot, None)
        for frame, read in self._dependents.pop(slot, ()):
            frame._invalidate(read)

    def _changed(self, slot):
        """How ``slot`` resolves may have changed here and in every descendant."""
        for f in self.subtree():
            f._invalidate(slot)

    def _relinked(self):
        """The precedence lists of this frame and its descendants changed."""
        for f in self.subtree():
            f.precedence = tuple(c3_linearization(
                f, list(f.parents), [list(p.precedence) for p in f.parents]))
            for slot in list(f._dependents) + list(f._memo) + list(f._resolved):
                f._invalidate(slot)

    def subtree(self):
        """This frame and all its descendants, each once, parents before children."""
        seen, order = set(), []

        def visit(f):  # depth-first post-order, reversed: a topological order
            seen.add(f)
            for c in f._children:
                if c not in seen:
                    visit(c)
            order.append(f)

        visit(self)
        return order[::-1]

    # -- writing ---------------------------------------------------------------------
    def put(self, slot, value):
        """Store ``value`` in this frame's ``slot`` (through its active values, if any).

        Every ``require`` along the precedence list must accept the value, or
        :class:`RequireError` is raised and nothing changes.  Writing the value already
        stored does nothing; otherwise the ``if_added`` demons fire, most specific
        first, with ``(self, slot, new, old)``.
        """
        self._check_require(slot, value)
        facets = self._slots.get(slot)
        if facets is None:
            facets = self._slots[slot] = _Slot()
        if isinstance(facets.value, ActiveValue):
            chain = facets.value.chain()
            for av in chain:  # outermost put first
                if av.put is not None:
                    value = av.put(self, slot, value)
            old = chain[-1].inner
            if _same(old, value):
                return
            chain[-1].inner = value
        else:
            old = facets.value
            if _same(old, value):
                return
            facets.value = value
        self._changed(slot)
        self._fire("if_added", slot, value, old)

    def _check_require(self, slot, value, what="value", extra=None):
        """Every ``require`` along the precedence list (and ``extra``, a predicate being
        defined) must accept ``value``; a predicate that raises refuses it too."""
        checks = [(f.name, f._slots[slot].require) for f in self.precedence
                  if slot in f._slots and f._slots[slot].require is not NOTHING]
        if extra is not None:
            checks.insert(0, (self.name, extra))
        for owner, require in checks:
            name = getattr(require, "__qualname__", require)
            try:
                ok = require(value)
            except Exception as exc:  # noqa: BLE001 - a user predicate: any error refuses
                raise RequireError(f"frame {self.name!r}, slot {slot!r}: the require facet of "
                                   f"frame {owner!r} ({name!r}) raised "
                                   f"{type(exc).__name__} on {what} {value!r}: {exc}") from exc
            if not ok:
                raise RequireError(f"frame {self.name!r}, slot {slot!r}: {what} {value!r} "
                                   f"refused by the require facet of frame {owner!r} "
                                   f"({name!r})")

    def remove(self, slot):
        """Remove this frame's own value of ``slot``; the ``if_removed`` demons fire."""
        facets = self._slots.get(slot)
        stored = NOTHING if facets is None else facets.value
        holder = stored.chain()[-1] if isinstance(stored, ActiveValue) else None
        old = holder.inner if holder is not None else stored
        if old is NOTHING:
            raise SlotMissing(self.name, slot)
        if holder is not None:
            holder.inner = NOTHING
        else:
            facets.value = NOTHING
            if facets.empty():
                del self._slots[slot]
        self._changed(slot)
        self._fire("if_removed", slot, NOTHING, old)

    def _fire(self, facet, slot, new, old):
        for f in self.precedence:
            facets = f._slots.get(slot)
            if facets is not None and getattr(facets, facet) is not NOTHING:
                getattr(facets, facet)(self, slot, new, old)

    def define(self, slot, **facets):
        """Set facets other than ``value`` (``default=``, ``require=``, ``if_needed=``, ...).

        Pass ``NOTHING`` to clear a facet.  Use :meth:`put` for values.
        """
        bad = set(facets) - set(FACETS[1:])
        if bad:
            raise FrameError(f"frame {self.name!r}, slot {slot!r}: unknown facet(s) "
                             f"{sorted(bad)}; expected some of {list(FACETS[1:])} "
                             f"(write values with put)")
        for facet, x in facets.items():
            if facet != "default" and x is not NOTHING and not callable(x):
                raise FrameError(f"frame {self.name!r}, slot {slot!r}: facet {facet!r} "
                                 f"must be callable, got {x!r}")
        default = facets.get("default", self.facet(slot, "default"))
        require = facets.get("require")
        if default is not NOTHING and ("default" in facets or require):
            # a default is read like a value: it must pass the same requires
            self._check_require(slot, default, "default", extra=require or None)
        own = self._slots.setdefault(slot, _Slot())
        for facet, x in facets.items():
            setattr(own, facet, x)
        if own.empty():
            del self._slots[slot]
        self._changed(slot)
        return self

    def facet(self, slot, facet):
        """This frame's own ``facet`` of ``slot`` (``NOTHING`` when absent); no inheritance."""
        facets = self._slots.get(slot)
        return NOTHING if facets is None else getattr(facets, facet)

    def own_slots(self):
        """Names of the slots this frame holds any facet of."""
        return list(self._slots)

    def slot_names(self):
        """Every slot name this frame can see along its precedence list."""
        return list(dict.fromkeys(s for f in self.precedence for s in f._slots))

    # -- active values -------------------------------------------------------------------
    def wrap(self, slot, get=None, put=None, precedence=0):
        """Wrap this frame's stored value of ``slot`` in an active value and return it.

        Higher ``precedence`` wraps outside; among equal precedence the newer wraps the
        older.  With no stored value the wrapper sits on the inherited value.
        """
        facets = self._slots.setdefault(slot, _Slot())
        new = ActiveValue(get=get, put=put, precedence=precedence)
        chain = facets.value.chain() if isinstance(facets.value, ActiveValue) else []
        outer = [av for av in chain if av.precedence > precedence]
        inner = [av for av in chain if av.precedence <= precedence]
        chain = outer + [new] + inner
        base = chain[-1].inner if inner else facets.value
        new.inner = NOTHING
        self._rechain(facets, chain, base)
        self._changed(slot)
        return new

    def unwrap(self, slot, active):
        """Remove one active value (as returned by :meth:`wrap`) from ``slot``."""
        facets = self._slots.get(slot)
        chain = facets.value.chain() if facets and isinstance(facets.value, ActiveValue) else []
        if not any(av is active for av in chain):
            raise FrameError(f"frame {self.name!r}, slot {slot!r}: no such active value")
        base = chain[-1].inner
        self._rechain(facets, [av for av in chain if av is not active], base)
        self._changed(slot)

    @staticmethod
    def _rechain(facets, chain, base):
        for outer, inner in zip(chain, chain[1:], strict=False):
            outer.inner = inner
        if chain:
            chain[-1].inner = base
            facets.value = chain[0]
        else:
            facets.value = base

    # -- messages -----------------------------------------------------------------------
    def define_method(self, selector, function, qualifier="primary"):
        """Attach a method; primary and around methods are ``fn(frame, call_next, *args)``,
        before and after methods ``fn(frame, *args)``."""
        if qualifier not in QUALIFIERS:
            raise FrameError(f"frame {self.name!r}, method {selector!r}: unknown qualifier "
                             f"{qualifier!r}; expected one of {list(QUALIFIERS)}")
        if not callable(function):
            raise FrameError(f"frame {self.name!r}, method {selector!r}: {function!r} "
                             f"is not callable")
        self._methods.setdefault(selector, {})[qualifier] = function
        return self

    def methods(self):
        """This frame's own methods: ``{selector: {qualifier: function}}``."""
        return {s: dict(q) for s, q in self._methods.items()}

    def understands(self, selector):
        """Whether some frame of the precedence list has a primary method for it."""
        return any("primary" in f._methods.get(selector, {}) for f in self.precedence)

    def send(self, selector, *args, **kwargs):
        """Send a message to this frame (see :func:`send`)."""
        return send(self, selector, *args, **kwargs)


class Trial(Frame):
    """A child of ``parent`` with ``slots`` of its own, held by no knowledge base: the
    parent's values, demons and methods answer for it as for a child made by
    :meth:`KnowledgeBase.create`, and nothing of the knowledge base changes.  It is no
    frame's child, and its demons' results are memoized in it alone, registered with no
    other frame (which therefore never invalidates them: a trial answers for one
    evaluation, while the knowledge base stands still).  What an estimate is scored as:
    a model at trial values of its parameters, from any number of threads at once.

    >>> from frames import KnowledgeBase
    >>> kb = KnowledgeBase()
    >>> _ = kb.create("spring_mass", slots={"k": 100.0, "m": 1.0})
    >>> Trial(kb["spring_mass"], {"m": 4.0}).get("m"), len(kb), kb["spring_mass"].get("m")
    (4.0, 1, 1.0)
    """

    __slots__ = ()

    def __init__(self, parent, slots=None):
        super().__init__(f"{parent.name}~trial", parent.kb)
        self.parents = (parent,)
        self.precedence = (self, *parent.precedence)
        for slot, value in (slots or {}).items():
            self.put(slot, value)

    def _depend(self, pairs, slot):
        for frame, read in pairs:
            if frame is self:
                self._dependents.setdefault(read, set()).add((self, slot))


def explain(frame, slot):
    """How ``frame.get(slot)`` resolves: frame, facet, precedence position, demon or cache.

    >>> from frames import KnowledgeBase
    >>> kb = KnowledgeBase()
    >>> _ = kb.create("root", slots={"k": 100.0})
    >>> child = kb.create("child", parents=["root"])
    >>> print(explain(child, "k"))
    k = 100.0: value of 'root' (precedence position 1)
    """
    return frame.explain(slot)


def send(frame, selector, *args, **kwargs):
    """Run the effective method of ``selector`` for ``frame`` (CLOS standard combination).

    Around methods run first, most specific first, each able to ``call_next()``; the
    innermost ``call_next`` runs the before methods (most specific first), the most
    specific primary method (which may ``call_next()`` to the next primary) and the after
    methods (least specific first), and returns the primary's result.  ``call_next()``
    with no arguments passes the current ones on.

    >>> from frames import KnowledgeBase
    >>> kb = KnowledgeBase()
    >>> base = kb.create("base").define_method("hello", lambda f, nxt: "base")
    >>> kid = kb.create("kid", parents=["base"])
    >>> _ = kid.define_method("hello", lambda f, nxt: f"kid+{nxt()}")
    >>> send(kid, "hello")
    'kid+base'
    """
    found = {q: [] for q in QUALIFIERS}
    for f in frame.precedence:
        for q, fn in f._methods.get(selector, {}).items():
            found[q].append(fn)
    if not any(found.values()):
        raise UnknownSelector(frame.name, selector)
    if not found["primary"]:
        raise UnknownSelector(frame.name, selector + " (no primary method)")
    after = found["after"][::-1]

    def chain(fns, i, a, k, last):
        def call_next(*a2, **k2):
            a3, k3 = (a2, k2) if (a2 or k2) else (a, k)
            if i + 1 < len(fns):
                return chain(fns, i + 1, a3, k3, last)
            if last is None:
                raise FrameError(f"frame {frame.name!r}, message {selector!r}: "
                                 f"call_next from the least specific primary method")
            return last(a3, k3)
        return fns[i](frame, call_next, *a, **k)

    def core(a, k):
        for fn in found["before"]:
            fn(frame, *a, **k)
        result = chain(found["primary"], 0, a, k, None)
        for fn in after:
            fn(frame, *a, **k)
        return result

    if found["around"]:
        return chain(found["around"], 0, args, kwargs, core)
    return core(args, kwargs)


def send_all(frames, selector, *args, executor=None, **kwargs):
    """Send one message to many frames; results in the order of ``frames``.

    With a :class:`concurrent.futures.Executor` the messages run through it (the paper's
    parallel querying of models); the results are the same as the serial run.
    """
    frames = list(frames)
    if executor is None:
        return [send(f, selector, *args, **kwargs) for f in frames]
    futures = [executor.submit(send, f, selector, *args, **kwargs) for f in frames]
    return [fut.result() for fut in futures]
