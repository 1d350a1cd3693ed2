"""The project's benchmarks, each measured against a baseline in the same run, and the
performance report of ``tvsid bench`` (:mod:`tvsid.perf.report`)."""
