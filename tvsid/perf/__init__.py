"""The project's benchmarks, each measured against a baseline in the same run, and the
performance report of ``tvsid bench`` (:mod:`tvsid.perf.report`).

DESIGN.md puts the benchmarks in ``benchmarks/``; that folder is not installed, so their
code lives here, where the installed ``tvsid bench`` can run it, and ``benchmarks/*.py``
stay as the scripts DESIGN.md names (each calls the ``main`` of its module here).
"""
