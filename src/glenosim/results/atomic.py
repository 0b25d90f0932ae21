"""Atomic file writes: a file is either absent, its old version, or complete, never truncated.

The text goes to a temporary file in the destination's own folder (so the final rename stays on one file
system), is flushed and ``fsync``-ed, and then replaces the destination with :func:`os.replace`, which is atomic
on POSIX and Windows.  If the writer raises, the temporary file is removed and the destination is untouched.
Every glenosim writer goes through :func:`atomic_write`.
"""

import contextlib
import os
import tempfile
from pathlib import Path

# The process umask, read once at import, so that written files get the permissions a plain open() would give
# (tempfile.mkstemp creates files readable by the owner only).
_UMASK = os.umask(0o022)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_write(path, *, encoding="utf-8", newline=""):
    """Context manager yielding a text file object whose content replaces ``path`` atomically on success.

    ``newline=""`` writes line endings exactly as given (``"\\n"``).  On an exception inside the block the
    destination keeps its previous content (or stays absent) and no temporary file is left behind.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding=encoding, newline=newline) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp_name, 0o666 & ~_UMASK)
        os.replace(tmp_name, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        raise
    _fsync_folder(folder)


def atomic_write_text(path, text, *, encoding="utf-8"):
    """Write the string ``text`` to ``path`` atomically (see :func:`atomic_write`)."""
    with atomic_write(path, encoding=encoding) as handle:
        handle.write(text)


def _fsync_folder(folder):
    """Make the rename itself durable where the platform allows opening a folder (POSIX)."""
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
