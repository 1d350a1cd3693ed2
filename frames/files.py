"""Writing a file atomically, for every layer: the whole file or nothing, the user's umask."""

import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write"]


def _umask():
    mask = os.umask(0o022)  # the only portable way to read it: set, then restore
    os.umask(mask)
    return mask


def atomic_write(path, write, *, error=OSError):
    """Call ``write(tmp)`` on a temporary file beside ``path``, then move it onto ``path``.

    A reader sees the old file or the whole new one, never part; on any failure the
    temporary file is removed and ``path`` is untouched.  The file gets the permissions
    a plain ``open`` would give (0666 less the umask; ``mkstemp`` alone makes 0600).  An
    OSError becomes ``error`` with a message that names ``path`` (not the temporary).
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=path.suffix)
    except OSError as exc:
        raise error(f"{path}: cannot write ({exc.strerror or exc})") from None
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise error(f"{path}: cannot write ({exc.strerror or exc})") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
