"""SIGINT / SIGTERM as a request to stop at the next safe point, instead of an exception anywhere.

Inside :func:`stop_requests` the first SIGINT (Ctrl-C) or SIGTERM only records itself; the
training loop checks :attr:`StopRequest.signum` between batches, checkpoints and exits. A
second signal raises ``KeyboardInterrupt`` at once (the last checkpoint stays). Outside the
main thread signals cannot be caught, and nothing changes.

Examples:
    >>> import os, signal
    >>> with stop_requests() as stop:
    ...     os.kill(os.getpid(), signal.SIGTERM)
    ...     stop.signum == signal.SIGTERM
    True
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

SIGNALS = (signal.SIGINT, signal.SIGTERM)


@dataclass
class StopRequest:
    """The first stop signal received, or None."""

    signum: int | None = None


@contextmanager
def stop_requests() -> Iterator[StopRequest]:
    """Defers SIGINT and SIGTERM to the returned request while the block runs."""
    request = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield request
        return

    def handler(signum: int, frame) -> None:
        if request.signum is not None:
            raise KeyboardInterrupt
        request.signum = signum

    previous = {sig: signal.signal(sig, handler) for sig in SIGNALS}
    try:
        yield request
    finally:
        for sig, old in previous.items():
            signal.signal(sig, signal.SIG_DFL if old is None else old)  # None: a handler set outside Python
