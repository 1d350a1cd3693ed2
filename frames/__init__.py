"""Frame runtime: prototype frames with slots, facets, demons, active values, C3 inheritance,
standard method combination, and a knowledge base with memory accounting.  Pure Python.

>>> from frames import KnowledgeBase
>>> kb = KnowledgeBase()
>>> _ = kb.create("spring_mass", slots={"k": 100.0, "m": 1.0})
>>> _ = kb.create("heavy", parents=["spring_mass"], slots={"m": 2.0})
>>> kb["heavy"].get("k") / kb["heavy"].get("m")
50.0
"""

from .errors import (
    FrameError,
    InheritanceError,
    KnowledgeBaseError,
    RequireError,
    SlotMissing,
    UnknownFrame,
    UnknownSelector,
)
from .frame import (
    FACETS,
    NOTHING,
    QUALIFIERS,
    ActiveValue,
    Explanation,
    Frame,
    Trial,
    c3_linearization,
    explain,
    send,
    send_all,
)
from .kb import KnowledgeBase, dotted_name, resolve_dotted

__all__ = [
    "FACETS", "NOTHING", "QUALIFIERS", "ActiveValue", "Explanation", "Frame",
    "FrameError", "InheritanceError", "KnowledgeBase", "KnowledgeBaseError",
    "RequireError", "SlotMissing", "Trial", "UnknownFrame", "UnknownSelector",
    "c3_linearization", "dotted_name", "explain", "resolve_dotted", "send", "send_all",
]
