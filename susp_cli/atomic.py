"""Atomic file writes shared by every layer that writes results.

A writer gets a temporary file in the target's folder (so the final rename
is atomic on POSIX file systems); it is flushed to disk, given the mode a
plain ``open()`` would give it, and renamed over the target.  A killed
writer leaves at most a ``.tmp-*`` file, never a half-written target; the
campaign runner removes such leftovers.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

TMP_PREFIX = ".tmp-"


def fsync_dir(folder: Path) -> None:
    """Flush a folder's entries (the rename) to disk, where the OS allows it."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def default_file_mode() -> int:
    """0666 less the umask: mkstemp makes private (0600) files, outputs should not be."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path in the folder of ``path``; on success rename it over ``path``.

    The temporary file is flushed to disk before the rename (so a crash after
    the rename never exposes an empty file) and removed if the body raises.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f"{TMP_PREFIX}{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, default_file_mode())
        os.replace(tmp, path)
        fsync_dir(path.parent)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
