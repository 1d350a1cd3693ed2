"""Measured data and its files: modal data in UFF (datasets 15 + 55) and JSON, the beam
spec (TOML), FRFs in UFF (58/58b) and their modal extraction (LSCF/LSFD).  One UFF layer
(:mod:`models.measured.uff`) serves both UFF readers."""
