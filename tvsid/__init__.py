"""tvsid: identification of time-varying structural dynamic systems (application layer)."""

__version__ = "0.1.0"
