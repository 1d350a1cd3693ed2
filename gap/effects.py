"""Unmodelled effects that augment a nominal beam model, each with its parameters, their
physical bounds and a fit (the start of the gap diagnosis' effect library).

An effect maps (nominal Beam, parameter values) to an augmented Beam.  Fitting minimises
a J of the augmented model's response against measured modes over the bounded
parameters (scipy.optimize, in log space for stiffnesses).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from models.beam import assemble, fe_modal_data
from models.exact import exact_modal_data, has_closed_form

__all__ = ["EFFECTS", "Effect", "FitResult", "fit_effect", "response_of"]


@dataclass(frozen=True)
class Effect:
    """One effect: ``apply(beam, value) -> Beam`` for a scalar parameter in [low, high]
    (bounds as multiples of ``scale(beam)``), fitted in log space when ``log``."""

    name: str  # the vocabulary of DESIGN.md
    family: str  # boundary, mass, stiffness, section theory
    parameter: str  # name and unit of the value
    where: str  # "left", "right" or "" (where on the beam it acts)
    low: float
    high: float
    log: bool
    scale: object  # beam -> reference value of the parameter
    apply: object  # (beam, value) -> Beam

    def bounds(self, beam):
        s = self.scale(beam)
        return self.low * s, self.high * s


def _tip_stiffness(beam):
    return 3 * beam.EI / beam.length**3  # N/m: a cantilever's static tip stiffness


def _root_rotational(beam):
    return beam.EI / beam.length  # N m/rad


def _free_end(beam, side):
    return getattr(beam, side) == "free"


EFFECTS = (
    # a spring support at an end the nominal model leaves free
    Effect("support_flexibility", "boundary", "translational spring (N/m)", "right",
           1e-3, 1e4, True, _tip_stiffness,
           lambda b, k: b.with_spring(b.length, translational=k)),
    Effect("support_flexibility", "boundary", "translational spring (N/m)", "left",
           1e-3, 1e4, True, _tip_stiffness,
           lambda b, k: b.with_spring(0.0, translational=k)),
    Effect("stiffness_scale", "stiffness", "factor on EI", "", 0.5, 2.0, False,
           lambda b: 1.0, lambda b, f: b.with_segment(0.0, b.length, stiffness_factor=f)),
)


def response_of(beam, n_modes, positions, n_elements=40):
    """Modal data of a beam: closed form where one exists, FE otherwise."""
    if has_closed_form(beam):
        return exact_modal_data(beam, n_modes, positions)
    return fe_modal_data(assemble(beam, n_elements), n_modes, positions)


@dataclass
class FitResult:
    effect: Effect
    value: float
    J: float
    beam: object

    def to_dict(self):
        return {"effect": self.effect.name, "where": self.effect.where or None,
                "parameter": self.effect.parameter, "value": self.value, "J": self.J}


def fit_effect(effect, beam, measured, objective, *, n_elements=40):
    """Fit one effect's parameter within its bounds; returns a :class:`FitResult`.

    ``objective`` maps ModalData to J (e.g. a :class:`search.ModalObjective`).
    """
    if effect.where and not _free_end(beam, effect.where):
        raise ValueError(f"{effect.name} at the {effect.where} end needs a free end there; "
                         f"the nominal beam's {effect.where} end is {getattr(beam, effect.where)}")
    lo, hi = effect.bounds(beam)
    x = measured.positions

    def J(u):
        value = math.exp(u) if effect.log else u
        return objective(response_of(effect.apply(beam, value), measured.n_modes, x,
                                     n_elements))

    a, b = (math.log(lo), math.log(hi)) if effect.log else (lo, hi)
    # a coarse scan first (J need not be unimodal over decades), then Brent's method
    grid = np.linspace(a, b, 15)
    values = [J(u) for u in grid]
    k = int(np.argmin(values))
    res = minimize_scalar(J, bounds=(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]),
                          method="bounded", options={"xatol": 1e-4 * (b - a)})
    u = res.x if res.fun < values[k] else grid[k]
    value = math.exp(u) if effect.log else float(u)
    return FitResult(effect, value, float(min(res.fun, values[k])), effect.apply(beam, value))
