"""Writing a file atomically, for every layer: the whole file or nothing, the user's umask."""

import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write"]


def _umask():
    mask = os.umask(0o022)  # the only portable way to read it: set, then restore
    os.umask(mask)
    return mask


def _fsync_folder(folder):
    """The rename itself on disk (POSIX: the folder's entry); where a folder cannot be
    opened for it, the rename stands as the file system keeps it."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path, write, *, error=OSError):
    """Call ``write(tmp)`` on a temporary file beside ``path``, then move it onto ``path``.

    A reader sees the old file or the whole new one, never part; on any failure the
    temporary file is removed and ``path`` is untouched.  The file gets the permissions
    a plain ``open`` would give (0666 less the umask; ``mkstemp`` alone makes 0600); it is
    fsync'ed before the rename.  A symbolic link at ``path`` stays a link: the file it
    points to is replaced.  An OSError becomes ``error`` with a message that names
    ``path`` (not the temporary).
    """
    path = Path(path)
    if path.is_symlink():  # the link stays; the file it points to is the one written
        path = Path(os.path.realpath(path))
    folder = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=path.suffix)
    except OSError as exc:
        raise error(f"{path}: cannot write ({exc.strerror or exc})") from None
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        with open(tmp, "rb") as fh:  # on disk before it takes the name: a crash after the
            os.fsync(fh.fileno())    # rename must not leave the name on an empty file
        os.replace(tmp, path)
        _fsync_folder(folder)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise error(f"{path}: cannot write ({exc.strerror or exc})") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
