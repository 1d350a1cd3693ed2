"""Estimates are values and caches never serve a stale response.

Scoring a model at trial parameters creates nothing in the user's knowledge base
(:class:`frames.Trial`), in identify, track and a threaded diagnosis; a cached response is
keyed by everything it depends on, so a changed beam, mesh or layout is computed afresh."""

from concurrent.futures import ThreadPoolExecutor
from dataclasses import fields, replace

import numpy as np
import pytest

from frames import KnowledgeBase
from models.beam import Beam, assemble, fe_modal_data
from models.cache import ModelCache
from models.modal import corrupt
from models.space import SENSOR_FRACTIONS, beam_space, space_cache
from models.transfer import transfer_modal_data
from tvsid.pipeline import identify
from tvsid.tracker import Tracker


def _snapshot(kb):
    """Every frame with its parents, children and own values; and that no memo of a frame
    outside the knowledge base (a trial's) is registered with any of its frames."""
    frames = set(kb)
    for f in kb:
        for deps in f._dependents.values():
            assert {g for g, _ in deps} <= frames, f.name
    return {f.name: (tuple(p.name for p in f.parents), tuple(c.name for c in f._children),
                     repr(sorted((s, repr(f.facet(s, "value"))) for s in f.own_slots())))
            for f in kb}


@pytest.fixture
def counted(monkeypatch):
    """The frames created and deleted, by knowledge base (the gap diagnosis builds an
    effect net of its own, a knowledge base of its own)."""
    calls = []
    for name in ("create", "delete"):
        original = getattr(KnowledgeBase, name)

        def wrapped(self, *a, _original=original, _name=name, **k):
            calls.append((id(self), _name))
            return _original(self, *a, **k)
        monkeypatch.setattr(KnowledgeBase, name, wrapped)
    return calls


def _measurement(truth, seed):
    x = np.asarray(SENSOR_FRACTIONS) * truth.length
    return corrupt(transfer_modal_data(truth, 5, x), 1.0, seed=seed, distribution="normal")


def test_identify_track_and_a_threaded_diagnosis_leave_the_space_as_it_was(counted):
    kb = beam_space()
    kb["cantilever"].get("response")  # memos in place, as a user's space would have them
    before = _snapshot(kb)
    # truths off the prototype's values (modulus +0.8%), by transfer matrices
    proto = replace(kb["cantilever"].get("beam"),
                    youngs_modulus=1.008 * kb["structure"].get("youngs_modulus"))
    # a tip mass off the prototype's, and a root spring the space lacks (the diagnosis
    # runs, threaded)
    mass = _measurement(proto.with_mass(proto.length, 0.083), 1)
    spring = _measurement(proto.with_ends("pinned", "free").with_spring(
        0.0, rotational=40 * proto.EI / proto.length), 2)
    with ThreadPoolExecutor(2) as pool:
        for measured in (mass, spring):
            identify(measured, kb=kb, executor=pool, noise_freq=0.01, noise_shape=0.01)
    assert _snapshot(kb) == before
    tracker = Tracker(noise_freq=0.01, noise_shape=0.01)
    del counted[:]  # the tracker's own space, made
    space = _snapshot(tracker.kb)
    for measured in (mass, mass, spring):
        tracker.step(measured)
    assert _snapshot(tracker.kb) == space
    spaces = {id(kb), id(tracker.kb)}
    assert [c for c in counted if c[0] in spaces] == []  # no transient frame, ever


def test_the_element_matrices_are_keyed_by_every_field_they_may_read():
    # the elements' cache key lists the beam's fields: one added to Beam and left out of
    # it would serve another beam's matrices
    from models.beam import _ELEMENT_FIELDS

    fields_of_beam = {f.name for f in fields(Beam)}
    assert set(_ELEMENT_FIELDS) == fields_of_beam - {"attachments", "left", "right"}


def test_a_changed_beam_mesh_or_layout_is_never_served_a_stale_response():
    cache = ModelCache()
    b = Beam(length=1.2, width=0.019, height=0.0048, youngs_modulus=69e9, density=2710)
    x = np.linspace(0, 1.2, 7)
    first = cache.modal_data(b, 30, 4, x)
    changed = {"stiffer": (b.with_segment(0.0, 1.2, 1.1), 30, x),
               "mass": (b.with_mass(1.2, 0.05), 30, x),
               "mass moved": (b.with_mass(1.1, 0.05), 30, x),
               "mesh": (b, 12, x), "sensors": (b, 30, x[:-1]),
               "tension": (b.with_axial_load(50.0), 30, x),
               "density": (replace(b, density=2800.0), 30, x)}
    for what, (beam, n, at) in changed.items():
        got = cache.modal_data(beam, n, 4, at)
        fresh = fe_modal_data(assemble(beam, n, cache=ModelCache()), 4, at)
        assert np.array_equal(got.frequencies_hz, fresh.frequencies_hz), what
        assert np.array_equal(got.shapes, fresh.shapes), what
        assert not np.array_equal(got.frequencies_hz, first.frequencies_hz) or \
            got.shapes.shape != first.shapes.shape, what
    assert cache.modal_data(b, 30, 4, x) is first  # the same key: the value kept
    # a model space: a changed slot changes the model's beam, so its key
    kb = beam_space()
    r1 = kb["cantilever"].send("respond_at", x, 4)
    kb["structure"].put("youngs_modulus", 1.21 * kb["structure"].get("youngs_modulus"))
    r2 = kb["cantilever"].send("respond_at", x, 4)
    assert np.allclose(r2.frequencies_hz, 1.1 * r1.frequencies_hz, rtol=1e-9)
    assert len(space_cache(kb)) == 2 and space_cache(beam_space()) is not space_cache(kb)
