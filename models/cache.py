"""Values computed once per key: FE meshes, element matrices, interpolation matrices,
mesh sizes and modal responses.

A :class:`ModelCache` is an object that callers hold and pass: a diagnosis keeps one for
its candidates, a model space one for its models (``beam_space(cache=...)``), and
``assemble`` one for the pieces of its matrices (:data:`SHARED` unless given another).
Every key is the whole of what its value depends on -- a :class:`models.beam.Beam` is a
frozen value, compared field by field -- so a changed beam, mesh, sensor layout, mode
count or theory is a different key and is never served another's value:

==================  ==========================================================================
kind                key
==================  ==========================================================================
``nodes``           beam length, attachment positions, segment bounds, element count
``elements``        the beam's fields but its attachments and ends (``_ELEMENT_FIELDS`` of
                    :mod:`models.beam`), the nodes, theory, lumping
``interpolation``   the nodes, the free DOFs, the positions (bytes of float64 arrays)
``elements_for``    the beam, the mode count, the least element count, the error bound
``modal``           the beam, the element count, the mode count, the positions, the theory
==================  ==========================================================================

Each kind keeps its ``maxsize`` most recently used values.  Values are read-only arrays
or immutable records; lookups are safe from several threads (a value may then be computed
twice, never half-stored).
"""

from __future__ import annotations

import threading
from collections import OrderedDict

__all__ = ["SHARED", "ModelCache"]


class ModelCache:
    """Memoized model values by kind and key (see the module text)."""

    def __init__(self, maxsize=512):
        self.maxsize = int(maxsize)
        self._kinds = {}
        self._lock = threading.Lock()
        self.hits = self.misses = 0

    def get(self, kind, key, compute):
        """The value of ``kind`` at ``key``, computed by ``compute()`` the first time."""
        with self._lock:
            store = self._kinds.setdefault(kind, OrderedDict())
            if key in store:
                store.move_to_end(key)
                self.hits += 1
                return store[key]
        value = compute()
        with self._lock:
            self.misses += 1
            store[key] = value
            if len(store) > self.maxsize:
                store.popitem(last=False)
        return value

    def __reduce__(self):  # a copy sent to a worker process starts empty (no lock to send)
        return (ModelCache, (self.maxsize,))

    def clear(self):
        """Forget every value (a benchmark's cold start)."""
        with self._lock:
            self._kinds.clear()
            self.hits = self.misses = 0

    def __len__(self):
        return sum(len(s) for s in self._kinds.values())

    def __repr__(self):
        sizes = ", ".join(f"{k}: {len(s)}" for k, s in self._kinds.items())
        return f"ModelCache({sizes or 'empty'}; {self.hits} hits, {self.misses} misses)"

    def modal_data(self, beam, n_elements, n_modes, positions, *, theory="euler"):
        """The FE ModalData of ``beam`` (``n_elements``, ``theory``) at ``positions`` with
        ``n_modes`` modes (:func:`models.beam.fe_modal_data`); raises where it has none."""
        from .beam import assemble, fe_modal_data

        x = tuple(float(v) for v in positions)
        return self.get("modal", (beam, int(n_elements), int(n_modes), x, theory),
                        lambda: fe_modal_data(assemble(beam, n_elements, theory=theory,
                                                       cache=self), n_modes, list(x)))


SHARED = ModelCache()  # what assemble uses when no cache is passed
