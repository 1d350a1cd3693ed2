"""The effect library: unmodelled effects that augment a nominal beam model, each with its
parameters, their physical bounds and a fit, held as frames in a discrimination net.

Glossary: an effect maps (nominal Beam, parameter values) to an augmented Beam (and the
beam theory to use); its parameters live in a box of physical bounds
(:meth:`Effect.parameters_on`, stiffnesses and masses in log space), where the diagnosis
fits them (:mod:`gap.diagnose`).

Families (the net's first level) and effects (its second): boundary
(support_flexibility; rotational_restraint of a pinned end; translational_flexibility of a
clamped end), mass (added_mass; rotary_mass, with its rotary inertia; sensor_mass, equal
masses at the sensors), stiffness (stiffness_scale, local_stiffness_loss with its width,
axial_load) and section theory (shear_deformation).  A user's own effect is an
:class:`Effect` added to the library (``diagnose(..., library=EFFECTS + (mine,))``).
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass, replace

from frames import KnowledgeBase
from models.beam import Attachment
from search.stats import Parameter

__all__ = ["EFFECTS", "FAMILIES", "STEEL_DENSITY", "Effect", "block_size", "effect_space",
           "effects_of", "support_flexibility"]


def _tip(beam):
    return 3 * beam.EI / beam.length**3  # N/m: a cantilever's static tip stiffness


def _rot(beam):
    return beam.EI / beam.length  # N m/rad


def _pcr(beam):
    return math.pi**2 * beam.EI / beam.length**2  # N: pinned-pinned Euler load


# the Euler buckling load of each end pair, in pinned-pinned loads (Timoshenko & Gere,
# Theory of Elastic Stability, Table 2-1: effective lengths 2L, 0.699L, 0.5L, L)
_BUCKLING = {frozenset(["clamped", "free"]): 0.25, frozenset(["clamped", "pinned"]): 2.046,
             frozenset(["clamped"]): 4.0, frozenset(["pinned"]): 1.0,
             frozenset(["clamped", "sliding"]): 1.0, frozenset(["pinned", "sliding"]): 0.25}


def _buckling(beam):
    """N: the beam's own Euler load (its end pair's; the pinned-pinned one otherwise)."""
    return _BUCKLING.get(frozenset([beam.left, beam.right]), 1.0) * _pcr(beam)


_NAME = re.compile(r"[a-z][a-z0-9_]*\Z")


@dataclass(frozen=True)
class Effect:
    """One effect of the library, and the public way to add one's own.

    ``name``: a snake_case name (DESIGN.md's vocabulary, or a new one in its style);
    ``family``: its family frame ("boundary", "mass", "stiffness", "section theory" or a
    new one); ``where``: "left" / "right" (an end), "both" or "" (along the beam);
    ``parameters``: names with units, a position along the beam first and named
    ``"position (m)"`` when ``located``; ``bounds(beam)``: their physical (low, high), SI;
    ``log``: per parameter, fitted in log space (a stiffness, a mass: low > 0);
    ``apply(beam, values)``: the nominal Beam grown by the effect (a new Beam: with_mass,
    with_spring, with_segment, with_axial_load, with_ends); ``theory``: "euler" or
    "timoshenko"; ``applies(beam)``: whether it applies to a beam (default: always, or
    when its end can take a spring); ``sensors``: ``apply(beam, values, positions)`` also
    takes the sensor positions of the measurement (sensor mass loading).

    >>> root_crack = Effect("root_crack", "stiffness", "", ("factor on EI",),
    ...                     lambda b: [(0.05, 1.0)], (False,),
    ...                     lambda b, v: b.with_segment(0.0, 0.02 * b.length, v[0]))
    >>> root_crack.label
    'root_crack'
    """

    name: str  # the vocabulary of DESIGN.md
    family: str
    where: str  # "left", "right" (an end) or "" (along the beam / everywhere)
    parameters: tuple  # names with units
    bounds: object  # beam -> [(low, high), ...]
    log: tuple  # per parameter: fitted in log space
    apply: object  # (beam, values) -> Beam
    theory: str = "euler"
    located: bool = False  # the parameters include a position along the beam
    applies: object = None  # beam -> bool; None: the library's rule
    sensors: bool = False  # apply(beam, values, positions): the sensors' positions too

    def __post_init__(self):
        bad = []
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            bad.append(f"name {self.name!r} (expected snake_case, like 'added_mass')")
        if not isinstance(self.family, str) or not self.family:
            bad.append(f"family {self.family!r} (expected a family name)")
        if self.where not in ("", "left", "right", "both"):
            bad.append(f"where {self.where!r} (expected '', 'left', 'right' or 'both')")
        if len(tuple(self.log)) != len(tuple(self.parameters)):
            bad.append(f"log {tuple(self.log)!r} (expected one flag per parameter, "
                       f"{len(tuple(self.parameters))})")
        if not callable(self.apply) or not callable(self.bounds):
            bad.append("apply and bounds (expected callables)")
        if self.theory not in ("euler", "timoshenko"):
            bad.append(f"theory {self.theory!r} (expected 'euler' or 'timoshenko')")
        if self.located and (not self.parameters or self.parameters[0] != "position (m)"):
            bad.append("parameters (a located effect's first is 'position (m)')")
        if bad:
            raise ValueError(f"effect {self.name!r}: bad " + "; bad ".join(bad))

    @property
    def label(self):
        return f"{self.name}@{self.where}" if self.where else self.name

    def parameters_on(self, beam):
        """The effect's parameters on ``beam``: one :class:`search.stats.Parameter` per
        name, its bounds ``bounds(beam)`` checked (finite, low < high, low > 0 where
        fitted in log space); a located effect's first is located."""
        out = [tuple(float(v) for v in b) for b in self.bounds(beam)]
        if len(out) != len(self.parameters):
            raise ValueError(f"effect {self.label}: bounds gave {len(out)} ranges for "
                             f"{len(self.parameters)} parameters")
        box = []
        for i, (name, (lo, hi), lg) in enumerate(zip(self.parameters, out, self.log,
                                                     strict=True)):
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi) or (lg and lo <= 0):
                raise ValueError(f"effect {self.label}: parameter {name!r} has bounds "
                                 f"({lo:g}, {hi:g}); expected finite low < high"
                                 + (", low > 0 (log)" if lg else ""))
            box.append(Parameter(name, lo, hi, log=bool(lg), located=self.located and i == 0))
        return tuple(box)

    def at_sensors(self, positions):
        """A sensor-dependent effect bound to the sensor ``positions`` (m): an ordinary
        Effect."""
        if not self.sensors:
            return self
        return replace(self, apply=functools.partial(_at, self.apply, tuple(
            float(x) for x in positions)), sensors=False)

    def applicable(self, beam):
        if self.applies is not None:
            return bool(self.applies(beam))
        if self.name == "rotational_restraint":
            sides = ("left", "right") if self.where == "both" else (self.where,)
            return all(getattr(beam, s) == "pinned" for s in sides)
        if self.name == "translational_flexibility":
            return getattr(beam, self.where) == "clamped"
        return not self.where or _end_effect(beam, self.where) is not None


def _at(apply, positions, beam, values):
    return apply(beam, values, positions)


def _end_effect(beam, side):
    """How a spring enters at an end: the end's new condition and which spring."""
    kind = getattr(beam, side)
    # a sliding end holds its slope: its flexibility is a rotational spring (a
    # translational one is a free end's spring, not a guided end's)
    return {"clamped": ("pinned", "rotational"), "pinned": ("free", "translational"),
            "free": ("free", "translational"), "sliding": ("free", "rotational")}.get(kind)


def support_flexibility(side):
    """The flexibility of a support at end ``side``: a clamped end made pinned on a
    rotational spring, a pinned or free one free on a translational spring, a sliding one
    free on a rotational spring (:func:`_end_effect`)."""
    def apply(beam, values):
        new_end, spring = _end_effect(beam, side)
        x = 0.0 if side == "left" else beam.length
        b = beam.with_ends(new_end if side == "left" else beam.left,
                           new_end if side == "right" else beam.right)
        kw = {spring: values[0]}
        return b.with_spring(x, **kw)

    def bounds(beam):
        _, spring = _end_effect(beam, side)
        scale = _rot(beam) if spring == "rotational" else _tip(beam)
        return [(1e-3 * scale, 1e5 * scale)]

    return Effect("support_flexibility", "boundary", side, ("stiffness (N/m or N m/rad)",),
                  bounds, (True,), apply)


def _local_loss(beam, values):
    x, factor, width = values
    a, b = max(0.0, x - width / 2), min(beam.length, x + width / 2)
    return beam.with_segment(a, b, stiffness_factor=factor)


STEEL_DENSITY = 7850.0  # kg/m^3: the size of a block of a given mass (rotary_mass)


def block_size(mass):
    """The edge (m) of a steel cube of ``mass`` (kg): what a rotary mass's radius of
    gyration is measured in."""
    return (mass / STEEL_DENSITY) ** (1.0 / 3.0)


def _rotary_mass(beam, values):
    x, m, k = values
    return beam.with_mass(x, m, rotary_inertia=m * (k * block_size(m)) ** 2)


def _sensor_mass(beam, values, positions):
    """Equal masses at the sensors (accelerometers and their cables)."""
    return replace(beam, attachments=beam.attachments + tuple(
        Attachment(x, mass=values[0]) for x in positions))


def _translation(side):
    """A clamped end gaining translational flexibility (it keeps its slope: a sliding end on
    a translational spring)."""
    def apply(beam, values):
        b = beam.with_ends("sliding" if side == "left" else beam.left,
                           "sliding" if side == "right" else beam.right)
        return b.with_spring(0.0 if side == "left" else beam.length, translational=values[0])

    return Effect("translational_flexibility", "boundary", side, ("stiffness (N/m)",),
                  lambda b: [(1e-1 * _tip(b), 1e5 * _tip(b))], (True,), apply)


def _restraint(side):
    """A pinned end gaining rotational restraint (a bolted support): it stays pinned, with
    a rotational spring; ``side="both"``: both pinned ends, alike (one bolted detail used
    twice)."""
    def apply(beam, values):
        ends = (0.0, beam.length) if side == "both" else (
            (0.0,) if side == "left" else (beam.length,))
        for x in ends:
            beam = beam.with_spring(x, rotational=values[0])
        return beam

    return Effect("rotational_restraint", "boundary", side, ("stiffness (N m/rad)",),
                  lambda b: [(1e-3 * _rot(b), 1e3 * _rot(b))], (True,), apply)


EFFECTS = (
    support_flexibility("left"),
    support_flexibility("right"),
    _restraint("left"),
    _restraint("right"),
    _restraint("both"),
    _translation("left"),
    _translation("right"),
    Effect("added_mass", "mass", "", ("position (m)", "mass (kg)"),
           lambda b: [(0.0, b.length), (1e-3 * b.mass, 3.0 * b.mass)], (False, True),
           lambda b, v: b.with_mass(v[0], v[1]), located=True),
    # a mass of some size: its rotary inertia m r^2, the radius of gyration r fitted as a
    # multiple (0.01 to 5) of the size of a steel block of that mass, (m / 7850 kg/m^3)^(1/3):
    # a body's r is a fraction of its size (a cube's 0.41, a 20:1 rod's 2.3), so a gram
    # cannot have a radius of gyration of 0.1 m (which, free, fitted a solid's own shape
    # error at high modes as a 0.6 g "mass" of r = 117 mm on a control beam)
    Effect("rotary_mass", "mass", "", ("position (m)", "mass (kg)",
                                       "radius of gyration / block size"),
           lambda b: [(0.0, b.length), (1e-3 * b.mass, 3.0 * b.mass), (0.01, 5.0)],
           (False, True, True), _rotary_mass, located=True),
    # sensor mass loading: one mass per sensor, alike (1e-4 to 0.1 of the beam's mass)
    Effect("sensor_mass", "mass", "", ("mass per sensor (kg)",),
           lambda b: [(1e-4 * b.mass, 0.1 * b.mass)], (True,), _sensor_mass, sensors=True),
    Effect("stiffness_scale", "stiffness", "", ("factor on EI",),
           lambda b: [(0.5, 2.0)], (False,),
           lambda b, v: b.with_segment(0.0, b.length, stiffness_factor=v[0])),
    # a crack, corrosion, a loose bolt, a soft layer under a clamp: EI reduced over a
    # width (0.02-0.3 L) by a factor from 0.01 to 1, fitted in log space: a factor is a
    # ratio, so 0.02, 0.05 and 0.1 are as far apart as 0.2, 0.5 and 1 (on a linear scale
    # the scan's lowest level, 0.145, left a root 20 times softer to a local minimum)
    Effect("local_stiffness_loss", "stiffness", "",
           ("position (m)", "factor on EI", "width (m)"),
           lambda b: [(0.0, b.length), (0.01, 1.0), (0.02 * b.length, 0.3 * b.length)],
           (False, True, True), _local_loss, located=True),
    # from 0.95 of the beam's own buckling load in compression (a compressed member may
    # carry most of it) to 50 pinned-pinned loads of tension
    Effect("axial_load", "stiffness", "", ("axial load (N, tension +)",),
           lambda b: [(-0.95 * _buckling(b), 50.0 * _pcr(b))], (False,),
           lambda b, v: b.with_axial_load(v[0])),
    Effect("shear_deformation", "section theory", "", (), lambda b: [], (),
           lambda b, v: b, theory="timoshenko"),
)
FAMILIES = ("boundary", "mass", "stiffness", "section theory")


def effect_space(library=EFFECTS):
    """The effect library as a net of frames: a root, one frame per family, one per
    effect (``effect``, ``family`` and ``where`` slots; ``impl`` the Effect itself).  The
    diagnosis takes its candidates from these frames; a user's Effect in ``library`` is a
    frame like the others (under a family frame of its own when its family is new)."""
    kb = KnowledgeBase()
    kb.create("effects", slots={"family": None, "effect": None, "impl": None})
    families = list(dict.fromkeys([*FAMILIES, *(e.family for e in library)]))
    for fam in families:
        kb.create(fam.replace(" ", "_"), ["effects"], slots={"family": fam})
    for e in library:
        if not isinstance(e, Effect):
            raise ValueError(f"the effect library holds {e!r}; expected gap.Effect objects")
        if e.label in kb:
            raise ValueError(f"the effect library has {e.label!r} twice")
        kb.create(e.label, [e.family.replace(" ", "_")],
                  slots={"effect": e.name, "where": e.where or "", "impl": e})
    return kb


def effects_of(kb):
    """The Effects of an effect net's leaf frames, in the order they were made."""
    return [f.get("impl") for f in kb if f.get("impl") is not None]
