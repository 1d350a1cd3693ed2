"""tvsid: identification of time-varying structural dynamic systems (application layer).

The public entry points, for Jupyter and scripts:

- ``tvsid.identify(measured, space="beam", ...)``: model ID (best-first search over the
  model space), the gap diagnosis when the structure lies outside it, and parameter ID;
- ``tvsid.identify_model(measured, ...)``: the model identification alone;
- ``tvsid.Tracker(space="beam", journal=..., ...)``: a structure followed through time,
  ``tracker.step(measured)`` per epoch; ``tvsid.track_files(files, read=...)`` over files;
- ``tvsid.diagnose(nominal_beam, measured, ...)``: the sim-to-real gap of a nominal model.

They are imported on first use, so ``import tvsid`` (and the command line) stays light.
"""

__version__ = "0.1.0"

__all__ = ["Tracker", "__version__", "diagnose", "identify", "identify_model", "track_files"]

_WHERE = {"identify": ".pipeline", "identify_model": ".modelid", "Tracker": ".tracker",
          "track_files": ".tracker"}


def __getattr__(name):
    if name == "diagnose":
        from gap import diagnose

        return diagnose
    if name in _WHERE:
        from importlib import import_module

        return getattr(import_module(_WHERE[name], __name__), name)
    raise AttributeError(f"module 'tvsid' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
