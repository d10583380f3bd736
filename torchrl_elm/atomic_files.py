"""All-or-nothing file writes and folder swaps: what a crash at any instant cannot half-do.

A file is written to a temporary name in its folder, flushed to disk, then renamed over the
old one (``os.replace`` is atomic on POSIX); a folder is swapped with another in one
``renameat2(RENAME_EXCHANGE)`` call on Linux.

Examples:
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> write_text_atomic(folder / "summary.json", "{}").read_text()
    '{}'
    >>> sorted(p.name for p in folder.iterdir())  # no temporary left behind
    ['summary.json']
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

TEMP_SUFFIX = ".tmp"
"""Temporary files are ``.<name>.<random>.tmp`` beside their target."""

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def fsync_dir(path: str | Path) -> None:
    """Flushes a folder's entries (a rename or a new file in it) to disk; a no-op where unsupported."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_atomic(path: str | Path, write: Callable[[BinaryIO], None]) -> Path:
    """Calls ``write(handle)`` on a temporary file, fsyncs it and renames it to ``path``.

    A crash or an exception at any point leaves ``path`` as it was (the exception also removes
    the temporary). The file gets ordinary permissions (``0o666`` minus the umask). A failure of
    the file system (a full disk, a lost mount) is raised as an ``OSError`` naming ``path``, also
    where ``write`` reported it as something else (``torch.save`` turns a full disk into a
    ``RuntimeError`` about zip positions).

    Args:
        path: the file to (re)place; its folder must exist.
        write: writes the whole content to the binary handle it is given.

    Returns:
        ``path`` as a Path.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=TEMP_SUFFIX)
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600
        os.replace(tmp, path)
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        cause = _os_error_behind(err) if isinstance(err, Exception) else None  # not a Ctrl-C
        if cause is None:
            raise
        raise OSError(cause.errno, f"could not write {path}: {cause.strerror}") from err
    fsync_dir(path.parent)
    return path


def _os_error_behind(err: BaseException) -> OSError | None:
    """The OSError with an errno that ``err`` is or was raised while handling, if any."""
    seen: BaseException | None = err
    while seen is not None:
        if isinstance(seen, OSError) and seen.errno is not None:
            return seen
        seen = seen.__cause__ or seen.__context__
    return None


def write_text_atomic(path: str | Path, text: str) -> Path:
    """:func:`write_atomic` of UTF-8 ``text``."""
    return write_atomic(path, lambda handle: handle.write(text.encode("utf-8")))


def _renameat2() -> Callable[..., int] | None:
    if not sys.platform.startswith("linux"):
        return None
    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    function = getattr(libc, "renameat2", None)
    if function is not None:
        function.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return function


def exchange(a: str | Path, b: str | Path) -> bool:
    """Swaps two existing paths (files or folders) in one atomic step.

    Returns:
        True when swapped; False where the platform or file system cannot (then nothing moved).

    Raises:
        OSError: for any other failure (a missing path, no permission).
    """
    function = _renameat2()
    if function is None:
        return False
    if function(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    errno = ctypes.get_errno()
    if errno in (22, 38, 95):  # EINVAL, ENOSYS, EOPNOTSUPP: the file system cannot exchange
        return False
    raise OSError(errno, os.strerror(errno), str(a), None, str(b))
