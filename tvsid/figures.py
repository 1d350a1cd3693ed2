"""Pictures, written like every other output: each a ``matplotlib.figure.Figure`` of its
own (pyplot's global backend is never switched, so a notebook keeps its inline plots) and
saved whole or not at all."""

from pathlib import Path

from frames.files import atomic_write

from .errors import UsageError

__all__ = ["new_figure", "save_figure"]


def new_figure(**options):
    """A Figure not registered with pyplot (``options`` as for Figure: figsize, ...)."""
    from matplotlib.figure import Figure

    return Figure(**options)


def save_figure(fig, path, *, dpi=120):
    """Write ``fig`` to ``path`` atomically (its suffix names the format); the path."""
    path = Path(path)
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=path.suffix[1:]),
                 error=UsageError)
    return path
