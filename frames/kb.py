"""The knowledge base: frames by name, ISA links, files, and memory accounting."""

from __future__ import annotations

import importlib
import json
import logging
import math
import tomllib
from pathlib import Path

import networkx as nx

from .errors import FrameError, InheritanceError, KnowledgeBaseError, UnknownFrame
from .files import atomic_write
from .frame import (
    FACETS,
    NOTHING,
    QUALIFIERS,
    ActiveValue,
    Frame,
    Reading,
    _Slot,
    c3_linearization,
)

__all__ = ["KnowledgeBase", "dotted_name", "resolve_dotted"]

log = logging.getLogger(__name__)

FORMAT = "tvsid-kb"
VERSION = 1
_CALLABLE_FACETS = FACETS[2:]  # require and the demons


def dotted_name(obj):
    """The importable ``module.qualname`` of a function, checked to import back to it."""
    name = f"{getattr(obj, '__module__', '')}.{getattr(obj, '__qualname__', '')}"
    try:
        back = resolve_dotted(name)
    except KnowledgeBaseError:
        back = None
    if back is not obj:
        raise KnowledgeBaseError(f"{obj!r} has no importable dotted name (lambdas, local "
                                 f"functions and bound methods cannot be saved)")
    return name


def resolve_dotted(name):
    """Import ``package.module.attribute[.attribute...]`` and return the object."""
    if not isinstance(name, str) or not name or "<" in name:
        raise KnowledgeBaseError(f"{name!r} is not an importable dotted name")
    parts = name.split(".")
    for i in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            break
        return obj
    raise KnowledgeBaseError(f"cannot import {name!r}")


def _plain(x, where):
    """Check that ``x`` is plain data (JSON/TOML-able); return it."""
    if isinstance(x, bool | int | str) or x is None:
        return x
    if isinstance(x, float):
        if not math.isfinite(x):
            raise KnowledgeBaseError(f"{where}: {x!r} is not a finite number")
        return x
    if isinstance(x, list | tuple):
        return [_plain(v, where) for v in x]
    if isinstance(x, dict) and all(isinstance(k, str) for k in x):
        return {k: _plain(v, where) for k, v in x.items()}
    raise KnowledgeBaseError(f"{where}: {type(x).__name__} value {x!r} is not plain data "
                             f"(numbers, strings, booleans, lists, string-keyed tables)")


class KnowledgeBase:
    """Frames by name with their ISA links.

    Parameters
    ----------
    order : {"Z", "N"}
        Read order.  "Z" (default): for each frame of the precedence list its value,
        default, then demon; the nearest frame wins (LOOPS, CLOS).  "N": values anywhere
        first, then defaults, then demons (FRL's ``fget-n``).

    Examples
    --------
    >>> kb = KnowledgeBase()
    >>> _ = kb.create("structure", slots={"E": 69e9})
    >>> _ = kb.create("cantilever", parents=["structure"], slots={"left": "clamped"})
    >>> kb["cantilever"].get("E")
    69000000000.0
    >>> sorted(kb.graph().edges)
    [('structure', 'cantilever')]
    """

    def __init__(self, *, order="Z"):
        if order not in ("Z", "N"):
            raise FrameError(f"unknown read order {order!r}; expected 'Z' or 'N'")
        self._order = order
        self._frames = {}
        self._reading = Reading()  # the demons running now, per thread (frames share it)

    @property
    def order(self):
        return self._order

    def __repr__(self):
        return f"<KnowledgeBase order={self._order} frames={len(self._frames)}>"

    def __getitem__(self, name):
        if isinstance(name, Frame):
            return name
        try:
            return self._frames[name]
        except KeyError:
            raise UnknownFrame(name) from None

    def __contains__(self, name):
        return name in self._frames

    def __iter__(self):
        return iter(self._frames.values())

    def __len__(self):
        return len(self._frames)

    def names(self):
        return list(self._frames)

    # -- structure --------------------------------------------------------------------
    def create(self, name, parents=(), *, slots=None, methods=None):
        """Make a frame under ``parents`` (names or frames); its initial ``slots`` values
        are written with :meth:`Frame.put`, so ``require`` checks and ``if_added`` demons
        apply.  ``methods`` is ``{selector: function or {qualifier: function}}``."""
        if not isinstance(name, str) or not name:
            raise FrameError(f"a frame name must be a non-empty string, got {name!r}")
        if name in self._frames:
            raise FrameError(f"a frame named {name!r} exists already")
        parents = [self[p] for p in parents]
        frame = Frame(name, self)
        self._set_parents(frame, parents)
        self._frames[name] = frame
        try:
            for selector, fns in (methods or {}).items():
                fns = fns if isinstance(fns, dict) else {"primary": fns}
                for qualifier, fn in fns.items():
                    frame.define_method(selector, fn, qualifier)
            for slot, value in (slots or {}).items():
                frame.put(slot, value)
        except Exception:
            self._detach(frame)
            raise
        return frame

    def _set_parents(self, frame, parents):
        """Make ``parents`` the frame's parents if C3 can order them; else change nothing."""
        for p in parents:
            if p is frame or frame in p.precedence:
                path = [a.name for a in p.precedence if frame in a.precedence]
                raise InheritanceError(
                    f"linking {frame.name!r} under {p.name!r} would make a cycle: "
                    f"{p.name!r} already inherits from {frame.name!r} (via {path})")
        # check the whole subtree before touching anything
        trial = {frame: tuple(c3_linearization(frame, parents,
                                               [list(p.precedence) for p in parents]))}
        for f in frame.subtree()[1:]:
            trial[f] = tuple(c3_linearization(
                f, list(f.parents), [list(trial.get(p, p.precedence)) for p in f.parents]))
        for p in frame.parents:
            p._children.remove(frame)
        frame.parents = tuple(parents)
        for p in parents:
            p._children.append(frame)
        frame._relinked()

    def link(self, child, parent, *, position=None):
        """Add ``parent`` to ``child``'s parents (at ``position``, default last)."""
        child, parent = self[child], self[parent]
        if parent in child.parents:
            raise InheritanceError(f"{child.name!r} is already linked under {parent.name!r}")
        parents = list(child.parents)
        parents.insert(len(parents) if position is None else position, parent)
        self._set_parents(child, parents)

    def unlink(self, child, parent):
        """Remove ``parent`` from ``child``'s parents."""
        child, parent = self[child], self[parent]
        if parent not in child.parents:
            raise InheritanceError(f"{child.name!r} is not linked under {parent.name!r}")
        self._set_parents(child, [p for p in child.parents if p is not parent])

    def delete(self, name):
        """Delete a frame with no children; its ``if_removed`` demons fire per value."""
        frame = self[name]
        if frame._children:
            raise InheritanceError(
                f"frame {frame.name!r} still has children "
                f"{[c.name for c in frame._children]}; unlink or delete them first")
        # all or nothing: only slots that store a value are removed (an active value that
        # wraps an inherited value stores none); should an if_removed demon raise, the
        # values already removed are put back as they were and the frame stays
        stored = []
        for slot in frame.own_slots():
            v = frame.facet(slot, "value")
            holder = v.chain()[-1] if isinstance(v, ActiveValue) else None
            if (holder.inner if holder is not None else v) is not NOTHING:
                stored.append((slot, v, holder, holder.inner if holder is not None else v))
        done = []
        try:
            for item in stored:
                done.append(item)  # before: remove takes the value, then fires demons
                frame.remove(item[0])
        except BaseException:
            for slot, _v, holder, inner in done:
                if holder is not None:
                    holder.inner = inner
                else:
                    frame._slots.setdefault(slot, _Slot()).value = inner
                frame._changed(slot)
            raise
        self._detach(frame)

    def _detach(self, frame):
        for slot in list(frame._dependents):
            frame._invalidate(slot)
        for p in frame.parents:
            p._children.remove(frame)
        frame.parents = ()
        self._frames.pop(frame.name, None)

    def graph(self):
        """The ISA graph as a networkx DiGraph: an edge parent -> child per link (attribute
        ``position``: the parent's place in the child's parent list; node attribute
        ``frame``)."""
        g = nx.DiGraph()
        for f in self._frames.values():
            g.add_node(f.name, frame=f)
        for f in self._frames.values():
            for i, p in enumerate(f.parents):
                g.add_edge(p.name, f.name, position=i)
        return g

    # -- memory accounting: eqs. (24)-(28) ----------------------------------------------
    def count_values(self, frames=None):
        """The number of stored value facets (the paper's sigma, eqs. 24-27).

        Counted: one per slot of each frame (all frames, or those named) whose ``value``
        facet holds something (an active value counts once, for the value it wraps).
        Not counted: defaults, requires, demons and methods (the procedures beta of a
        frame, not its data alpha) and memoized demon results (a cache, not storage).
        """
        chosen = self if frames is None else [self[f] for f in frames]
        n = 0
        for f in chosen:
            for slot in f.own_slots():
                v = f.facet(slot, "value")
                if isinstance(v, ActiveValue):
                    v = v.chain()[-1].inner
                n += v is not NOTHING
        return n

    def flattened(self, frames=None):
        """A replicated copy: each frame (all, or those named) alone, with no parents, that
        reads every slot as the original does.

        A slot the original resolves through a value or a default is stored as a value;
        one it resolves through a demon gets that demon (run later, with the copy as
        receiver); active values along the way are copied around what they wrap.
        Requires and the other demons are copied from the nearest frame holding them;
        the most specific method of each selector and qualifier is copied (method
        combination across frames is not kept).  Compare ``count_values`` of the two.
        """
        flat = KnowledgeBase(order=self._order)
        for f in (self if frames is None else [self[x] for x in frames]):
            g = flat.create(f.name)
            for slot in f.slot_names():
                for facet in _CALLABLE_FACETS:
                    if facet == "if_needed":
                        continue
                    fn = next((a.facet(slot, facet) for a in f.precedence
                               if a.facet(slot, facet) is not NOTHING), NOTHING)
                    if fn is not NOTHING:
                        g._slots.setdefault(slot, _Slot()).__setattr__(facet, fn)
                wrappers, how = _resolution(f, slot)
                own = g._slots.setdefault(slot, _Slot())
                base = NOTHING
                if how[0] == "data":
                    base = how[1]
                elif how[0] == "demon":
                    own.if_needed = how[1]
                if wrappers:
                    chain = [ActiveValue(NOTHING, av.get, av.put, av.precedence)
                             for av in wrappers]
                    Frame._rechain(own, chain, base)  # a copy: no demons fire
                elif base is not NOTHING:
                    own.value = base
                if own.empty():
                    del g._slots[slot]
            for a in reversed(f.precedence):
                for selector, fns in a._methods.items():
                    for q, fn in fns.items():
                        g.define_method(selector, fn, q)
        return flat

    # -- files --------------------------------------------------------------------------
    def to_dict(self):
        """Plain data: frames in an order where parents come first."""
        frames = []
        for f in self._topological():
            slots = {}
            for slot in f.own_slots():
                entry = {}
                for facet in FACETS:
                    x = f.facet(slot, facet)
                    where = f"frame {f.name!r}, slot {slot!r}, facet {facet!r}"
                    if x is NOTHING:
                        continue
                    if facet == "value" and isinstance(x, ActiveValue):
                        entry["active"] = [
                            {"get": dotted_name(av.get) if av.get else "",
                             "put": dotted_name(av.put) if av.put else "",
                             "precedence": av.precedence} for av in x.chain()]
                        x = x.chain()[-1].inner
                        if x is NOTHING:
                            continue
                    if facet in _CALLABLE_FACETS:
                        entry[facet] = _saved_name(x, where)
                    else:
                        entry[facet] = _plain(x, where)
                slots[slot] = entry
            methods = {s: {q: _saved_name(fn, f"frame {f.name!r}, method {s!r}")
                           for q, fn in qs.items()} for s, qs in f._methods.items()}
            frames.append({"name": f.name, "parents": [p.name for p in f.parents],
                           "slots": slots, "methods": methods})
        return {"format": FORMAT, "version": VERSION, "order": self._order, "frames": frames}

    def save(self, path):
        """Write the knowledge base as JSON (``.json``) or TOML (``.toml``), atomically."""
        path = Path(path)
        data = self.to_dict()
        if path.suffix == ".json":
            text = json.dumps(data, indent=1)
        elif path.suffix == ".toml":
            import tomli_w

            _check_toml(data, path)
            text = tomli_w.dumps(data)
        else:
            raise KnowledgeBaseError(f"{path}: unknown knowledge-base format "
                                     f"{path.suffix!r}; expected .json or .toml")
        atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"),
                     error=KnowledgeBaseError)

    @classmethod
    def from_file(cls, path):
        """A new knowledge base read from a JSON or TOML file (see :meth:`load`)."""
        data = _read(Path(path))
        kb = cls(order=data.get("order", "Z") if isinstance(data, dict) else "Z")
        kb.load_dict(data, source=str(path))
        return kb

    def load(self, path):
        """Add the frames of a JSON or TOML file; all or nothing.

        The file is checked whole (format, names, parents, facets, importable demon and
        method names, a C3 order) before any frame is made; on any error a
        :class:`KnowledgeBaseError` names the file and the problem and this knowledge
        base is left as it was.  Loading restores state: no demon fires.
        """
        self.load_dict(_read(Path(path)), source=str(path))

    def load_dict(self, data, *, source="<data>"):
        """Add frames from :meth:`to_dict` data; all or nothing (see :meth:`load`)."""
        try:
            plan = _check(data, source, self)
        except RecursionError:  # a value nested deeper than any frame's slot holds
            raise KnowledgeBaseError(f"{source}: a value is nested too deeply to "
                                     f"check") from None
        made = []
        try:
            for name, parents, slots, methods in plan:
                frame = Frame(name, self)
                self._set_parents(frame, [self[p] for p in parents])
                self._frames[name] = frame
                made.append(frame)
                for slot, facets in slots.items():
                    for facet, x in facets.items():
                        if facet == "active":
                            for av in reversed(x):
                                frame.wrap(slot, av["get"], av["put"], av["precedence"])
                        elif facet == "value":
                            pass
                        else:
                            frame.define(slot, **{facet: x})
                    if "value" in facets:  # stored as a copy: loading fires no demon
                        held = frame._slots.setdefault(slot, _Slot())
                        if isinstance(held.value, ActiveValue):
                            held.value.chain()[-1].inner = facets["value"]
                        else:
                            held.value = facets["value"]
                        frame._changed(slot)
                for selector, qs in methods.items():
                    for q, fn in qs.items():
                        frame.define_method(selector, fn, q)
        except Exception as exc:
            for frame in reversed(made):
                self._detach(frame)
            raise KnowledgeBaseError(f"{source}: {exc}") from exc

    def _topological(self):
        return [self._frames[n] for n in nx.topological_sort(self.graph())]


def _resolution(frame, slot):
    """How ``frame`` reads ``slot``, without running anything: (the active values met on
    the way, outermost first; ``("data", value)``, ``("demon", fn)`` or ``("none",)``)."""
    wrappers = []
    for _pos, f, facet in frame._candidates():
        x = f.facet(slot, facet)
        if x is NOTHING:
            continue
        if facet == "if_needed":
            return wrappers, ("demon", x)
        if isinstance(x, ActiveValue):
            chain = x.chain()
            wrappers.extend(chain)
            if chain[-1].inner is NOTHING:
                continue  # it wraps what would resolve otherwise
            return wrappers, ("data", chain[-1].inner)
        return wrappers, ("data", x)
    return wrappers, ("none",)


def _saved_name(fn, where):
    try:
        return dotted_name(fn)
    except KnowledgeBaseError as exc:
        raise KnowledgeBaseError(f"{where}: {exc}") from None


def _check_toml(data, path):
    def walk(x, where):
        if x is None:
            raise KnowledgeBaseError(f"{path}: {where} is None, which TOML cannot hold; "
                                     f"save as .json")
        if isinstance(x, dict):
            for k, v in x.items():
                walk(v, f"{where}.{k}")
        elif isinstance(x, list):
            for i, v in enumerate(x):
                walk(v, f"{where}[{i}]")

    walk(data, "kb")


def _read(path):
    if path.exists() and not path.is_file():  # a FIFO's read would wait forever
        raise KnowledgeBaseError(f"{path}: not a regular file, expected a knowledge-base "
                                 f"file")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise KnowledgeBaseError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        if path.suffix == ".json":
            return json.loads(raw.decode("utf-8"))
        if path.suffix == ".toml":
            return tomllib.loads(raw.decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise KnowledgeBaseError(f"{path}: not valid {path.suffix[1:].upper()} ({exc})") from None
    except RecursionError:
        raise KnowledgeBaseError(f"{path}: not a knowledge base (nested too deeply to "
                                 f"read)") from None
    raise KnowledgeBaseError(f"{path}: unknown knowledge-base format {path.suffix!r}; "
                             f"expected .json or .toml")


def _check(data, source, kb):
    """Validate knowledge-base data whole; return the frames to make, parents first."""
    def fail(msg):
        raise KnowledgeBaseError(f"{source}: {msg}")

    if not isinstance(data, dict) or data.get("format") != FORMAT:
        fail(f"not a tvsid knowledge base (expected a table with format = {FORMAT!r})")
    if data.get("version") != VERSION:
        fail(f"unsupported version {data.get('version')!r}; this tvsid reads {VERSION}")
    if data.get("order", "Z") != kb.order:
        fail(f"read order {data.get('order')!r} differs from the knowledge base's "
             f"{kb.order!r}")
    frames = data.get("frames")
    if not isinstance(frames, list):
        fail("'frames' must be a list of frame tables")
    plan, seen, precedence = [], set(), {}
    for i, fr in enumerate(frames):
        if not isinstance(fr, dict) or not isinstance(fr.get("name"), str) or not fr["name"]:
            fail(f"frame #{i} has no name")
        name = fr["name"]
        unknown = set(fr) - {"name", "parents", "slots", "methods"}
        if unknown:
            fail(f"frame {name!r}: unknown keys {sorted(unknown)}")
        if name in seen or name in kb:
            fail(f"frame {name!r} is defined twice")
        parents = fr.get("parents", [])
        if not isinstance(parents, list) or not all(isinstance(p, str) for p in parents):
            fail(f"frame {name!r}: 'parents' must be a list of frame names")
        for p in parents:
            if p not in seen and p not in kb:
                fail(f"frame {name!r}: parent {p!r} is not defined before it")
        try:
            precedence[name] = c3_linearization(
                name, parents,
                [precedence[p] if p in precedence else [a.name for a in kb[p].precedence]
                 for p in parents])
        except InheritanceError as exc:
            fail(str(exc))
        slots = fr.get("slots", {})
        if not isinstance(slots, dict):
            fail(f"frame {name!r}: 'slots' must be a table")
        checked = {}
        for slot, facets in slots.items():
            where = f"frame {name!r}, slot {slot!r}"
            if not isinstance(facets, dict):
                fail(f"{where}: expected a table of facets, got {facets!r}")
            bad = set(facets) - set(FACETS) - {"active"}
            if bad:
                fail(f"{where}: unknown facet(s) {sorted(bad)}; expected some of "
                     f"{list(FACETS) + ['active']}")
            out = {}
            for facet, x in facets.items():
                if facet in _CALLABLE_FACETS:
                    out[facet] = _resolve_callable(x, f"{where}, facet {facet!r}", fail)
                elif facet == "active":
                    if not isinstance(x, list):
                        fail(f"{where}: 'active' must be a list of wrappers")
                    out[facet] = [
                        {"get": _resolve_callable(av.get("get"), where, fail, optional=True),
                         "put": _resolve_callable(av.get("put"), where, fail, optional=True),
                         "precedence": _int(av.get("precedence", 0), where, fail)}
                        for av in x]
                else:
                    try:
                        out[facet] = _plain(x, where)
                    except KnowledgeBaseError as exc:
                        fail(str(exc))
            checked[slot] = out
        methods = fr.get("methods", {})
        if not isinstance(methods, dict):
            fail(f"frame {name!r}: 'methods' must be a table")
        mchecked = {}
        for selector, qs in methods.items():
            where = f"frame {name!r}, method {selector!r}"
            if not isinstance(qs, dict) or set(qs) - set(QUALIFIERS):
                fail(f"{where}: expected a table of {list(QUALIFIERS)}")
            mchecked[selector] = {q: _resolve_callable(fn, where, fail) for q, fn in qs.items()}
        seen.add(name)
        plan.append((name, parents, checked, mchecked))
    log.debug("%s: %d frames checked", source, len(plan))
    return plan


def _int(x, where, fail):
    if not isinstance(x, int) or isinstance(x, bool):
        fail(f"{where}: precedence must be an integer, got {x!r}")
    return x


def _resolve_callable(name, where, fail, optional=False):
    if optional and name in (None, ""):
        return None
    try:
        fn = resolve_dotted(name)
    except KnowledgeBaseError as exc:
        fail(f"{where}: {exc}")
    if not callable(fn):
        fail(f"{where}: {name!r} is not callable")
    return fn
