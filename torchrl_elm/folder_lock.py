"""An exclusive, non-blocking lock on a run folder that dies with the process holding it.

``fcntl.flock`` locks are released by the kernel when their holder exits, however it exits
(SIGKILL included), so a lock file left behind by a dead process never blocks the next run.
The file holds the holder's pid, for the message a second run gets.

Examples:
    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / ".run.lock"
    >>> with FolderLock(path):
    ...     try:
    ...         FolderLock(path).acquire()
    ...     except RunFolderError as err:
    ...         print("busy:", "held by another process (pid" in str(err))
    busy: True
    >>> path.exists()  # removed on release
    False
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from torchrl_elm.errors import RunFolderError


class FolderLock:
    """``flock`` on ``path`` (created if absent, removed on release).

    Args:
        path: the lock file.
        what: how the locked thing is named in the error of a second holder.
    """

    def __init__(self, path: str | Path, what: str | None = None) -> None:
        self.path = Path(path)
        self.what = what or f"run folder lock {str(self.path)!r}"
        self._fd: int | None = None

    def acquire(self) -> FolderLock:
        """Takes the lock or raises RunFolderError naming the holder's pid."""
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                raise RunFolderError(f"{self.what} is held by another process (pid {holder}): "
                                     "wait for that run to end or choose another --out") from None
            # A holder that released in between may have removed the file: lock the current one.
            try:
                current = os.stat(self.path).st_ino
            except FileNotFoundError:
                current = None
            if current == os.fstat(fd).st_ino:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd
        return self

    def release(self) -> None:
        """Removes the lock file and drops the lock; a no-op when not held."""
        if self._fd is None:
            return
        self.path.unlink(missing_ok=True)
        os.close(self._fd)
        self._fd = None

    @property
    def held(self) -> bool:
        return self._fd is not None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
