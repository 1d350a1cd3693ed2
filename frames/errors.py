"""The one small error hierarchy of the frame runtime."""

__all__ = [
    "FrameError",
    "SlotMissing",
    "UnknownSelector",
    "UnknownFrame",
    "InheritanceError",
    "RequireError",
    "KnowledgeBaseError",
]


class FrameError(Exception):
    """Base of every error the frame runtime raises."""


class SlotMissing(FrameError, KeyError):
    """No frame in the precedence list has a value, default or demon for the slot."""

    def __init__(self, frame, slot):
        self.frame, self.slot = frame, slot
        super().__init__(f"frame {frame!r} has no slot {slot!r} (no value, default or "
                         f"if_needed demon anywhere in its precedence list)")

    def __str__(self):  # KeyError would quote the message again
        return self.args[0]


class UnknownSelector(FrameError, AttributeError):
    """No method for the selector anywhere in the receiver's precedence list."""

    def __init__(self, frame, selector):
        self.frame, self.selector = frame, selector
        super().__init__(f"frame {frame!r} does not understand message {selector!r}")


class UnknownFrame(FrameError, KeyError):
    """A frame name that the knowledge base does not hold."""

    def __init__(self, name):
        self.name = name
        super().__init__(f"no frame named {name!r} in the knowledge base")

    def __str__(self):
        return self.args[0]


class InheritanceError(FrameError, ValueError):
    """An ISA link that would make a cycle or an inconsistent precedence order."""


class RequireError(FrameError, ValueError):
    """A write refused by a slot's `require` facet."""


class KnowledgeBaseError(FrameError, ValueError):
    """A knowledge-base file or operation that cannot be carried out."""
