"""The one way susp writes a file: atomically.

Every writer of the project (job files, results.nc, jamming.nc, predictions,
figures, checkpoints, failure records, snapshots trimmed on resume, the
benchmark tables) goes through :func:`atomic_path` or :func:`atomic_paths`:

* the new content goes to a temporary file ``.tmp-<name>.<random>`` in the
  target's own folder (so the final rename stays on one file system and is
  atomic on POSIX);
* it is flushed to disk (``fsync``), given the mode a plain ``open()`` would
  give it, and renamed over the target with :func:`os.replace`; the folder
  entry is then flushed too;
* if the writer raises (or is interrupted), the temporary file is removed and
  the target is untouched: a reader sees the old file or the new one, never
  a half-written one.  A writer killed outright leaves at most a ``.tmp-*``
  file; the campaign runner removes such leftovers
  (:func:`susp_cli.sweep.storage.remove_stale_temporaries`).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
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


def _temp_beside(path: Path) -> Path:
    """An empty temporary file in the folder of ``path`` (created, so its name is ours)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f"{TMP_PREFIX}{path.name}.", dir=path.parent)
    os.close(fd)
    return Path(tmp)


def _fsync_file(path: Path) -> None:
    with open(path, "rb+") as fh:
        os.fsync(fh.fileno())


def _remove(paths: Iterable[Path]) -> None:
    for tmp in paths:
        with contextlib.suppress(OSError):
            os.unlink(tmp)


@contextlib.contextmanager
def atomic_paths(targets: Iterable[str | Path]) -> Iterator[list[Path]]:
    """Yield one temporary path per target; on success move them all into place.

    The body writes each output to its temporary path (a file that exists and
    is empty: open it for writing, or let a library overwrite it).  When the
    body returns, every temporary file is flushed to disk and given the usual
    mode before any target is replaced, so a failure in any writer leaves
    every target as it was; the temporaries are removed on any failure.
    """
    targets = [Path(t) for t in targets]
    if len({t.absolute() for t in targets}) != len(targets):
        raise ValueError("atomic_paths: the same target twice")
    temps: list[Path] = []
    try:
        for target in targets:
            temps.append(_temp_beside(target))
        yield list(temps)
        mode = default_file_mode()
        for tmp in temps:
            _fsync_file(tmp)
            os.chmod(tmp, mode)
        for tmp, target in zip(temps, targets):
            os.replace(tmp, target)
        for folder in {t.parent for t in targets}:
            fsync_dir(folder)
    except BaseException:
        _remove(temps)
        raise


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path in the folder of ``path``; on success rename it over ``path``.

    See :func:`atomic_paths` (this is its one-file case).
    """
    with atomic_paths([path]) as (tmp,):
        yield tmp


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
