"""The paper's one-degree-of-freedom spring-mass model space (Figs. 2, 3 and 5b) as frames.

Glossary: k in N/m (each spring), m in kg, omega in rad/s, f in Hz, x0 in m, v0 in m/s.
Free vibration ``x(t) = A cos(omega t + gamma)`` (eqs. 12-13) with ``omega**2 = S k / m``
for ``S`` springs in parallel.
"""

import math

from frames import KnowledgeBase

__all__ = ["A1_LAYOUT", "K", "M1", "M4", "SPRING_MASS_LAYOUT", "appendix_space",
           "chain_matrices", "omega_demon", "respond", "spring_mass_space"]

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


# Fig. A1: the appendix's two-level space.  Level 1 discriminates on the sum of the spring
# constants, level 2 on omega^2 = sum(k) / m (eq. A2: J = (sum k) p_k + d(omega^2) q_k).
A1_LAYOUT = (
    ("a1_root", None, {}),
    ("a1_one_spring", "a1_root", {"springs": [100.0], "mass": M1}),
    ("a1_two_springs", "a1_root", {"springs": [100.0, 100.0], "mass": M4}),
    ("a1_one_spring_m1", "a1_one_spring", {"mass": M1}),  # omega^2 = 100
    ("a1_one_spring_m4", "a1_one_spring", {"mass": M4}),  # omega^2 = 50
    ("a1_two_springs_m4", "a1_two_springs", {"mass": M4}),  # omega^2 = 100, as m1 and k
    ("a1_two_springs_w150", "a1_two_springs", {"mass": 200.0 / 150.0}),  # omega^2 = 150
)


def sum_k_demon(frame, slot):
    """if_needed for ``sum_k``: the sum of the receiver's spring constants, N/m."""
    return float(sum(frame.get("springs")))


def omega2_demon(frame, slot):
    """if_needed for ``omega2``: sum(k) / m, rad^2/s^2."""
    return frame.get("sum_k") / frame.get("mass")


def appendix_space():
    """The spring-mass space of the appendix's Fig. A1 as frames.

    >>> kb = appendix_space()
    >>> [kb[n].get("omega2") for n in ("a1_one_spring_m1", "a1_two_springs_m4")]
    [100.0, 100.0]
    """
    kb = KnowledgeBase()
    for name, parent, slots in A1_LAYOUT:
        kb.create(name, [parent] if parent else [], slots=slots)
    kb["a1_root"].define("sum_k", if_needed=sum_k_demon)
    kb["a1_root"].define("omega2", if_needed=omega2_demon)
    return kb


def chain_matrices(n, mass=1.0, stiffness=100.0, *, right="free"):
    """(K, M) of a chain of ``n`` equal masses (kg) joined by equal springs (N/m), the
    first spring to ground; ``right="fixed"`` adds a last spring to ground.

    The fixed-free chain has omega_j = 2 sqrt(k/m) sin((2j - 1) pi / (2 (2n + 1))).
    """
    import numpy as np

    if n < 1:
        raise ValueError(f"a chain needs at least one mass, got n={n}")
    if right not in ("free", "fixed"):
        raise ValueError(f"right must be 'free' or 'fixed', got {right!r}")
    K = np.zeros((n, n))
    for i in range(n):
        K[i, i] += stiffness
        if i > 0:
            K[i - 1, i - 1] += stiffness
            K[i - 1, i] -= stiffness
            K[i, i - 1] -= stiffness
    if right == "fixed":
        K[n - 1, n - 1] += stiffness
    return K, mass * np.eye(n)
