"""Sim-to-real gap diagnosis: the effect library (so far: support flexibility and a
stiffness scale, fitted to measured modes) that grows a model the space lacks."""

from .effects import EFFECTS, Effect, FitResult, fit_effect, response_of

__all__ = ["EFFECTS", "Effect", "FitResult", "fit_effect", "response_of"]
