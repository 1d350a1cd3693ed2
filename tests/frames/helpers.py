"""Importable demons and methods for the frame tests (saved by dotted name)."""

CALLS = []  # reset by each test that reads it


def omega_squared(frame, slot):
    """if_needed: k/m of the receiver."""
    CALLS.append((frame.name, slot))
    return frame.get("k") / frame.get("m")


def positive(value):
    return value > 0


def record_added(frame, slot, new, old):
    CALLS.append(("added", frame.name, slot, new, old))


def double(frame, slot, inner):
    return 2 * inner


def describe(frame, call_next):
    return f"model {frame.name}"
