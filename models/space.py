"""The paper's beam model space (Fig. 7) as frames, ClSpring outside it, and the heuristics.

Frames (ISA links from the root down)::

    structure                       common parameters s: the aluminum beam of Fig. 8
    |- cantilever                   v1 = boundary: clamped-free
    |  `- cantilever_tip_mass       v2 = added mass at x = L
    |- supported                    v1 = boundary: pinned-pinned
    |  `- supported_added_mass      v2 = added mass at a location
    |- clamped_supported            v1 = boundary: clamped-pinned
    `- clamped_spring_supported     ClSpring: outside the model space R (in_space = False)

Every model reads its response through the root's if-needed demon ``response`` (closed
form where the beam is uniform with end attachments, FE otherwise), memoized in that
model only.  Units: m, kg, Pa, kg/m^3, Hz.
"""

from __future__ import annotations

import weakref

import numpy as np
from scipy.interpolate import CubicSpline

from frames import KnowledgeBase

from .beam import Beam, assemble, elements_for, fe_modal_data
from .cache import ModelCache
from .exact import exact_modal_data, frequencies, has_closed_form

__all__ = [
    "FIG8",
    "INCH",
    "POUND",
    "PSI",
    "PAPER_BEAM",
    "SENSOR_FRACTIONS",
    "beam_demon",
    "beam_space",
    "fit_tip_mass_alpha",
    "estimate_supported_mass",
    "respond_at",
    "response_demon",
]

INCH = 0.0254  # m, exactly
PSI = 4.4482216152605 / INCH**2  # Pa: one pound-force (exactly 0.45359237 kg x g_n) per in^2
POUND = 0.45359237  # kg, exactly
# the aluminum beam of Fig. 8: L = 47.25 in, b = 0.75 in, h = 0.1875 in.  The paper says
# only "aluminum", in inches: the standard US customary constants of aluminum alloy,
# E = 10.0e6 psi and a weight density of 0.0975 lb/in^3 (e.g. MIL-HDBK-5, 2024/6061;
# converted exactly: 68.948 GPa, 2698.8 kg/m^3), give Fig. 8's three first frequencies
# within 0.02% (SI handbook values, 69 GPa and 2710 kg/m^3, were 0.17% low)
PAPER_BEAM = {"length": 47.25 * INCH, "width": 0.75 * INCH, "height": 0.1875 * INCH,
              "youngs_modulus": 10.0e6 * PSI, "density": 0.0975 * POUND / INCH**3,
              "poisson_ratio": 0.33}
SENSOR_FRACTIONS = (0.0, 0.2381, 0.4286, 0.619, 0.8095, 1.0)  # x / L of Fig. 8
# Fig. 8 as printed: first frequencies (Hz) and first modes at the sensors (None where
# the printed figure is illegible), the tip-mass run, and the 5-DOF mass matrices
# (lb s^2/in; the numbers after each model's name are its added-mass estimate and its
# position x/L: .3936654 lb s^2/in at the tip for the tip-mass run)
FIG8 = {"cantilever": 2.6996, "supported": 7.579, "clamped_supported": 11.841,
        "cantilever_tip_mass": 0.3248,
        "cantilever_shape": (0.0, 0.0888, 0.2598, 0.4853, 0.7385, 1.0),
        "supported_shape": (0.0, 0.6977, 1.0, 0.9548, None, 0.0),
        "clamped_supported_shape": (0.0, None, 0.8633, 1.0, 0.6655, 0.0),
        "cantilever_tip_mass_shape": (0.0, 0.07843, 0.2365, 0.4566, 0.718, 1.0),
        "tip_mass_printed_lb_s2_per_in": 0.3936654,
        "mass_matrix_cantilever": (
            (0.0002888, 0.00002849, -0.00001633, 6.142e-6, -2.054e-6),
            (0.00002849, 0.0002815, 0.00003115, -0.0000151, 6.459e-6),
            (-0.00001633, 0.00003115, 0.0002823, 0.00002513, -0.00001856),
            (6.142e-6, -0.0000151, 0.00002513, 0.0002974, 0.00005039),
            (-2.054e-6, 6.459e-6, -0.00001856, 0.00005039, 0.00008936)),
        "mass_matrix_supported": (
            (0.0003536, 3.91e-6, -8.688e-6, 3.993e-6),
            (3.91e-6, 0.0002907, 0.00002833, -0.00001432),
            (-8.688e-6, 0.00002833, 0.0002832, 0.0000249),
            (3.993e-6, -0.00001432, 0.0000249, 0.0002975))}

MODELS = {
    # name: (parent, own slots)
    "cantilever": ("structure", {"left": "clamped", "right": "free"}),
    "cantilever_tip_mass": ("cantilever", {"added_mass": 0.1, "mass_position_fraction": 1.0}),
    "supported": ("structure", {"left": "pinned", "right": "pinned"}),
    "supported_added_mass": ("supported", {"added_mass": 0.1, "mass_position_fraction": 0.619}),
    "clamped_supported": ("structure", {"left": "clamped", "right": "pinned"}),
    # ClSpring: clamped, the right end on a translational spring of 100 N/m (about five
    # times the cantilever's tip stiffness 3EI/L^3 = 20.5 N/m): between the cantilever and
    # the clamped-supported beam, and in neither
    "clamped_spring_supported": ("structure", {"left": "clamped", "right": "free",
                                               "right_spring": 100.0, "in_space": False}),
}


def beam_demon(frame, slot):
    """if_needed for ``beam``: the receiver's :class:`Beam` from its slots."""
    b = Beam(**{k: frame.get(k) for k in PAPER_BEAM}, left=frame.get("left"),
             right=frame.get("right"))
    mass = frame.get("added_mass")
    if mass:
        b = b.with_mass(frame.get("mass_position_fraction") * b.length, mass)
    if frame.get("right_spring"):
        b = b.with_spring(b.length, translational=frame.get("right_spring"))
    return b


def _response(beam, positions, n, n_elements, name):
    if has_closed_form(beam):
        return exact_modal_data(beam, n, positions, source=f"{name} (closed form)")
    # the mesh the mode count needs, read off the beam without its attachments (one solve
    # per beam and count, cached: a point mass or spring moves a mode's wavenumber by less
    # than a half wave)
    n_elements = elements_for(beam.bare(), n, at_least=n_elements)
    return fe_modal_data(assemble(beam, n_elements), n, positions,
                         source=f"{name} (FE, {n_elements} elements)")


def response_demon(frame, slot):
    """if_needed for ``response``: the model's ModalData at the space's own sensors
    (``sensor_fractions``, ``n_modes`` of the prototype; closed form where one exists, FE
    otherwise), memoized in that model."""
    b = frame.get("beam")
    positions = np.asarray(frame.get("sensor_fractions")) * b.length
    return _response(b, positions, frame.get("n_modes"), frame.get("n_elements"), frame.name)


def space_cache(kb):
    """The :class:`models.cache.ModelCache` of a model space's knowledge base: its models'
    responses, kept while the knowledge base lives (one per space, made on first use, or
    the one given to :func:`beam_space`); keyed by the beam, the positions, the mode
    count, the element count and the model's name."""
    cache = _CACHES.get(kb)
    if cache is None:
        cache = _CACHES.setdefault(kb, ModelCache())
    return cache


_CACHES = weakref.WeakKeyDictionary()  # knowledge base -> its ModelCache


def respond_at(frame, call_next, positions=None, n_modes=None):
    """The ``respond_at`` message: the model's ModalData at ``positions`` (m; default the
    space's own sensors) with ``n_modes`` modes (default the space's): the measurement is
    an argument, never written into the space.  Kept in the space's cache
    (:func:`space_cache`): a model read at the sensors of one measurement is computed
    once."""
    b = frame.get("beam")
    if positions is None:
        positions = np.asarray(frame.get("sensor_fractions")) * b.length
    positions = np.clip(np.asarray(positions, dtype=float), 0.0, b.length)  # round-off
    n = frame.get("n_modes") if n_modes is None else int(n_modes)
    x = tuple(float(v) for v in positions)
    n_elements, name = frame.get("n_elements"), frame.name
    return space_cache(frame.kb).get("response", (b, x, n, n_elements, name), lambda: _response(
        b, np.asarray(x), n, n_elements, name))


def fe_model_method(frame, call_next, n_elements=None):
    """The ``fe_model`` message: (M, K) of the model's FE discretisation, for paramid."""
    fe = assemble(frame.get("beam"), n_elements or frame.get("n_elements"))
    return fe.M, fe.K


def fit_tip_mass_alpha(beam, mass_ratios=(0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0),
                       n_elements=40):
    """Fit alpha of eq. (61), M/m = alpha [(omega_d / omega)^2 - 1], to FE runs.

    ``beam`` gives section and material (its ends and attachments are ignored).  For
    each tip-mass ratio M/m the first FE frequency omega is computed; alpha is the
    least-squares slope through the origin of M/m against (omega_d / omega)^2 - 1.
    Returns (alpha, rms relative misfit of the fitted M/m).  Rayleigh's one-term
    estimate is alpha = 33/140 = 0.236; the exact ratio of the closed-form
    coefficients at small masses, 3 / 1.8751^4 = 0.2427.
    """
    base = beam.bare().with_ends("clamped", "free")
    fe0 = assemble(base, n_elements)
    w_d = fe0.modes(1)[0][0]
    ratios = np.asarray(mass_ratios, dtype=float)
    x = []
    for r in ratios:
        fe = assemble(base.with_mass(base.length, r * base.mass), n_elements)
        w = fe.modes(1)[0][0]
        x.append((w_d / w) ** 2 - 1)
    x = np.asarray(x)
    alpha = float(x @ ratios / (x @ x))
    misfit = float(np.sqrt(np.mean(((alpha * x - ratios) / ratios) ** 2)))
    return alpha, misfit


def alpha_demon(frame, slot):
    """if_needed for ``tip_mass_alpha``: eq. (61)'s alpha fitted from FE runs."""
    return fit_tip_mass_alpha(frame.get("beam"))[0]


def estimate_tip_mass(frame, call_next, measured):
    """The ``estimate_tip_mass`` message: M in kg from the first-frequency shift, eq. (61)."""
    b = frame.get("beam")
    default = frequencies(b.bare(), 1)[0]  # omega_d: the same cantilever without the mass
    ratio = frame.get("tip_mass_alpha") * ((default / measured.frequencies_hz[0]) ** 2 - 1)
    return max(ratio, 0.0) * b.mass


def _features(positions, shapes):
    """Mode-1 peak and (given two modes) mode-2 node positions from shapes at sensors
    (cubic spline)."""
    fine = np.linspace(positions[0], positions[-1], 2001)
    s1 = CubicSpline(positions, shapes[:, 0])(fine)
    peak = fine[np.argmax(abs(s1))]
    if shapes.shape[1] < 2:  # one mode: its peak alone
        return np.array([peak])
    s2 = CubicSpline(positions, shapes[:, 1])(fine)
    inner = slice(int(0.1 * fine.size), int(0.9 * fine.size))
    z = fine[inner][np.argmin(abs(s2[inner]))]
    return np.array([peak, z])


def estimate_supported_mass(beam, measured, *, grid=37, n_elements=40):
    """Mass value (kg) and location (m) on a pinned-pinned beam from the measured shifts:
    of the frequencies, of the mode-1 peak and of the mode-2 node (the heuristic of Fig. 9).

    For each trial position x on a grid, the mass follows from the first-frequency shift
    by Rayleigh's quotient with the unloaded mode sin(pi x / L),
    ``M = (m L / 2) [(f_d / f_1)^2 - 1] / sin^2(pi x / L)``, corrected once by the FE
    model's own shift.  The trial's FE modes are then compared with the measured ones:
    the relative misfit of f_2 and f_3 (which tell how far x is from the antinodes of
    those modes) plus the misfit of the mode-1 peak and mode-2 node positions (which tell
    on which side of mid-span the mass sits, as the paper's node-shift interpolation).
    The best grid point is refined by a parabola through it and its neighbours.
    """
    base = beam.bare().with_ends("pinned", "pinned")
    L = base.length
    fe0 = assemble(base, n_elements)
    f_d = fe0.modes(1)[0][0]
    f_meas = measured.frequencies_hz
    shift = max((f_d / f_meas[0]) ** 2 - 1, 0.0)
    want = _features(measured.positions, measured.shapes) / L
    n_f = min(3, measured.n_modes)
    xs = np.linspace(0.05 * L, 0.95 * L, grid)

    def trial(x):  # on the unloaded beam's nodes (the mass inside an element): one mesh
        mass = 0.5 * base.mass * shift / np.sin(np.pi * x / L) ** 2
        md = fe_modal_data(assemble(base.with_mass(x, mass), nodes=fe0.nodes), n_f,
                           measured.positions)
        got = (f_d / md.frequencies_hz[0]) ** 2 - 1
        if got > 0:  # one secant correction of the Rayleigh mass
            mass *= shift / got
            md = fe_modal_data(assemble(base.with_mass(x, mass), nodes=fe0.nodes), n_f,
                               measured.positions)
        cost = np.sum((md.frequencies_hz[1:] / f_meas[1:n_f] - 1) ** 2)
        cost += np.sum((_features(md.positions, md.shapes[:, :want.size]) / L - want) ** 2)
        return cost, mass

    costs = [trial(x)[0] for x in xs]
    k = int(np.clip(np.argmin(costs), 1, grid - 2))
    c0, c1, c2 = costs[k - 1], costs[k], costs[k + 1]
    denom = c0 - 2 * c1 + c2
    step = 0.5 * (c0 - c2) / denom if denom > 0 else 0.0
    x = float(xs[k] + np.clip(step, -1, 1) * (xs[1] - xs[0]))
    return float(trial(x)[1]), x


def estimate_location(frame, call_next, measured):
    """The ``estimate_mass`` message of supported beams: (mass kg, position m)."""
    return estimate_supported_mass(frame.get("beam"), measured,
                                   n_elements=frame.get("n_elements"))


def beam_space(*, n_modes=5, n_elements=40, beam=None, cache=None):
    """The knowledge base of Fig. 7's beam model space plus ClSpring (outside R).

    ``beam`` overrides the common parameters s (a dict with the keys of PAPER_BEAM);
    ``cache`` (a :class:`models.cache.ModelCache`) holds its models' responses (default:
    one of its own, :func:`space_cache`).

    >>> kb = beam_space()
    >>> round(float(kb["supported"].get("response").frequencies_hz[0]), 3)
    7.578
    >>> kb["cantilever_tip_mass"].explain("youngs_modulus").frame
    'structure'
    """
    kb = KnowledgeBase()
    if cache is not None:
        _CACHES[kb] = cache
    common = dict(PAPER_BEAM if beam is None else beam)
    root = kb.create("structure", slots=common | {
        "sensor_fractions": list(SENSOR_FRACTIONS), "n_modes": n_modes,
        "n_elements": n_elements, "added_mass": 0.0, "mass_position_fraction": 1.0,
        "right_spring": 0.0, "in_space": True,
        # the distinguishing parameters v1, v2 of the discrimination net, in search order
        "net_parameters": [["left", "right"], ["added_mass"]]})
    root.define("beam", if_needed=beam_demon)
    root.define("response", if_needed=response_demon)
    root.define_method("respond_at", respond_at)
    root.define_method("fe_model", fe_model_method)
    for name, (parent, slots) in MODELS.items():
        kb.create(name, parents=[parent], slots=slots)
    # the continuous parameters of the models that have them, with physical bounds: a
    # model is judged at its best fit inside them (search.stats); a mass of zero is the
    # parent model, so a child never fits worse than its parent
    beam_mass = _beam_mass(common)
    kb["cantilever_tip_mass"].put("continuous", [["added_mass", 0.0, 2.0 * beam_mass]])
    kb["supported_added_mass"].put("continuous", [["added_mass", 0.0, 2.0 * beam_mass],
                                                  ["mass_position_fraction", 0.02, 0.98]])
    k_tip = 3 * _ei(common) / common["length"] ** 3  # N/m: the cantilever's tip stiffness
    kb["clamped_spring_supported"].put("continuous",
                                       [["right_spring", 1e-2 * k_tip, 1e3 * k_tip, "log"]])
    kb["cantilever_tip_mass"].define("tip_mass_alpha", if_needed=alpha_demon)
    kb["cantilever_tip_mass"].define_method("estimate_mass", _tip_estimate_pair)
    kb["supported_added_mass"].define_method("estimate_mass", estimate_location)
    return kb


def _beam_mass(common):
    return common["density"] * common["width"] * common["height"] * common["length"]


def _ei(common):
    return common["youngs_modulus"] * common["width"] * common["height"] ** 3 / 12


def _tip_estimate_pair(frame, call_next, measured):
    """The ``estimate_mass`` message of the tip-mass cantilever: (mass kg, position m)."""
    return estimate_tip_mass(frame, None, measured), frame.get("beam").length
