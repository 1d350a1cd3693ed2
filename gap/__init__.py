"""Sim-to-real gap diagnosis: where a nominal beam model misses the measured modes
(per mode and along the beam), which unmodelled effect of the library causes it (fitted
on training modes, scored on held-out ones), and how far the gap shrinks once added.

A user's own effect is a :class:`Effect`, a frame of the effect net like the library's:
``diagnose(nominal, measured, library=EFFECTS + (mine,))``."""

from .diagnose import Diagnosis, DiagnosisError, diagnose
from .effects import EFFECTS, FAMILIES, Effect, effect_space, effects_of
from .localize import gap_terms, residual_forces

__all__ = ["EFFECTS", "FAMILIES", "Diagnosis", "DiagnosisError", "Effect", "diagnose",
           "effect_space", "effects_of", "gap_terms", "residual_forces"]
