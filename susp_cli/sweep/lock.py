"""One runner per output folder: a lock file holding the owner's pid and host.

Semantics (documented in docs/cluster.md):

* The lock is ``<output>/susp-run.lock``, an exclusive ``flock`` on that
  file plus a JSON record ``{pid, host, started, spec}`` in it.  A second
  ``susp run`` on the same folder refuses with a message naming the owner;
  the two never share work.
* The kernel drops a ``flock`` when its process dies, however it dies
  (SIGKILL included), so a lock left by a dead runner is simply taken over
  by the next one: no manual clean-up.
* Where the file system does not support ``flock`` (some network file
  systems), the record alone decides: a lock whose pid is dead on this same
  host is stale and taken over; a lock from another host is respected (we
  cannot tell whether that process lives) and the message says how to remove
  it by hand.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import socket
import time
from pathlib import Path

from susp_cli.errors import InputError

LOCK_NAME = "susp-run.lock"

try:  # POSIX; on other systems only the pid record is used
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None


class LockedError(InputError):
    """Another runner holds the output folder."""


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _inode(path: Path) -> int | None:
    try:
        return os.stat(path).st_ino
    except OSError:
        return None


def _describe(record: dict | None, path: Path) -> str:
    if not record:
        return f"another `susp run` holds {path}"
    return (f"another `susp run` (pid {record.get('pid')} on host {record.get('host')}, started "
            f"{record.get('started')}) is running on {path.parent}")


class RunLock:
    """Exclusive lock of a campaign folder; use as a context manager."""

    def __init__(self, folder: str | Path, spec_name: str = ""):
        self.path = Path(folder) / LOCK_NAME
        self.spec_name = spec_name
        self._fd: int | None = None
        self.took_over: dict | None = None  # the stale record we replaced, if any

    def _read(self) -> dict | None:
        try:
            return json.loads(self.path.read_text() or "null")
        except (OSError, ValueError):
            return None

    def acquire(self) -> "RunLock":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(100):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                locked = fcntl is not None and self._flock(fd)
                # The owner unlinks the file on release: if we locked an unlinked file, retry.
                if locked and os.fstat(fd).st_ino != _inode(self.path):
                    os.close(fd)
                    continue
            except BaseException:
                os.close(fd)
                raise
            break
        try:
            previous = self._read()
            if locked:
                # We hold the kernel lock: any record in the file is from a dead runner.
                self.took_over = previous or None
            else:
                # No flock support: decide from the record.
                if previous and not self._stale(previous):
                    raise LockedError(self._refusal(previous))
                self.took_over = previous or None
            record = {"pid": os.getpid(), "host": socket.gethostname(),
                      "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "spec": self.spec_name}
            os.ftruncate(fd, 0)
            os.pwrite(fd, json.dumps(record).encode(), 0)
            os.fsync(fd)
        except BaseException:
            os.close(fd)
            raise
        self._fd = fd
        return self

    def _flock(self, fd: int) -> bool:
        """True if we got the flock, False if flock is unsupported; raise if someone holds it."""
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            raise LockedError(self._refusal(self._read())) from None
        except OSError as exc:
            if exc.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL, errno.ENOSYS):
                return False
            raise

    def _stale(self, record: dict) -> bool:
        return record.get("host") == socket.gethostname() and not _pid_alive(int(record.get("pid", -1)))

    def _refusal(self, record: dict | None) -> str:
        return (f"{_describe(record, self.path)}: only one runner may work on a folder. Wait for it to "
                f"finish, stop it (Ctrl-C), or use another --output. If no such process exists any more, "
                f"delete {self.path}")

    def release(self) -> None:
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            os.ftruncate(self._fd, 0)
        with contextlib.suppress(OSError):
            self.path.unlink()
        os.close(self._fd)  # closing drops the flock
        self._fd = None

    def __enter__(self) -> "RunLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
