"""The paper's one-degree-of-freedom spring-mass model space (Figs. 2, 3 and 5b) as frames.

Glossary: k in N/m (each spring), m in kg, omega in rad/s, f in Hz, x0 in m, v0 in m/s.
Free vibration ``x(t) = A cos(omega t + gamma)`` (eqs. 12-13) with ``omega**2 = S k / m``
for ``S`` springs in parallel.
"""

import math

from frames import KnowledgeBase

__all__ = ["M1", "M4", "K", "SPRING_MASS_LAYOUT", "omega_demon", "respond", "spring_mass_space"]

M1, M4, K = 1.0, 2.0, 100.0  # kg, kg, N/m: the values of the paper's appendix

# name, parent, own slot values: the tree of Fig. 3, v1 = springs (Sp), v2 = mass (xi)
SPRING_MASS_LAYOUT = (
    ("spring_mass", None, {"k": K, "x0": 0.01, "v0": 0.0, "mass": M1, "springs": 1}),
    ("one_spring", "spring_mass", {"springs": 1}),
    ("two_springs", "spring_mass", {"springs": 2}),
    ("one_spring_m1", "one_spring", {}),  # "default mass": inherits m1 (Fig. 5b)
    ("one_spring_m4", "one_spring", {"mass": M4}),
)


def omega_demon(frame, slot):
    """if_needed for ``omega`` (rad/s): eq. (12) with the receiver's springs, k and mass."""
    return math.sqrt(frame.get("springs") * frame.get("k") / frame.get("mass"))


def respond(frame, call_next, t=0.0):
    """The ``response`` message: the model's free vibration (eq. 13) at time ``t`` (s)."""
    omega, x0, v0 = frame.get("omega"), frame.get("x0"), frame.get("v0")
    amplitude = math.hypot(x0, v0 / omega)
    phase = math.atan2(-v0 / omega, x0)
    return {"model": frame.name, "omega_rad_s": omega, "frequency_hz": omega / (2 * math.pi),
            "amplitude_m": amplitude, "phase_rad": phase,
            "x_m": amplitude * math.cos(omega * t + phase)}


def _positive(value):
    return isinstance(value, int | float) and value > 0


def spring_mass_space():
    """The Fig. 3 search tree as a knowledge base; the response lives with the models.

    >>> kb = spring_mass_space()
    >>> round(kb["one_spring_m4"].get("omega") ** 2, 6)  # k / m4
    50.0
    >>> kb["one_spring_m1"].explain("mass").frame  # inherited from the first model
    'spring_mass'
    """
    kb = KnowledgeBase()
    for name, parent, slots in SPRING_MASS_LAYOUT:
        kb.create(name, [parent] if parent else [], slots=slots)
    root = kb["spring_mass"]
    root.define("mass", require=_positive)
    root.define("k", require=_positive)
    root.define("omega", if_needed=omega_demon)
    root.define_method("response", respond)
    return kb
