"""Wall-clock bookkeeping of a run: training time that can pause, and where it goes."""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from torch import nn


@dataclass
class Stopwatch:
    """Training wall time that can be paused (evaluation episodes are not training time).

    Examples:
        >>> clock = Stopwatch()
        >>> clock.start(); clock.pause()
        >>> clock.seconds >= 0.0
        True
    """

    elapsed: float = 0.0
    _start: float | None = field(default=None, repr=False)

    def start(self) -> None:
        self._start = time.perf_counter()

    def pause(self) -> None:
        if self._start is not None:
            self.elapsed += time.perf_counter() - self._start
            self._start = None

    @property
    def seconds(self) -> float:
        running = 0.0 if self._start is None else time.perf_counter() - self._start
        return self.elapsed + running


class PhaseTimes:
    """Seconds spent per named phase of the loop, and in a module's forward passes.

    Args:
        seconds: the phases' seconds so far (a resumed run continues the interrupted one's).

    Examples:
        >>> times = PhaseTimes({"warm_up": 1.5})
        >>> with times.phase("solve"):
        ...     pass
        >>> sorted(times.as_dict())
        ['solve', 'warm_up']
    """

    def __init__(self, seconds: dict[str, float] | None = None) -> None:
        self._seconds: dict[str, float] = defaultdict(float, seconds or {})
        self._timed: list[tuple[nn.Module, str]] = []
        self._hooks: list = []

    @contextmanager
    def phase(self, name: str) -> Iterator[None]:
        tic = time.perf_counter()
        try:
            yield
        finally:
            self._seconds[name] += time.perf_counter() - tic

    def time_forward(self, module: nn.Module, name: str) -> None:
        """Adds the time of every forward pass of ``module`` to phase ``name`` (it overlaps others)."""
        self._timed.append((module, name))
        self._hook(module, name)

    def _hook(self, module: nn.Module, name: str) -> None:
        starts: list[float] = []

        def stop(*_) -> None:
            self._seconds[name] += time.perf_counter() - starts.pop()

        self._hooks += [module.register_forward_pre_hook(lambda *_: starts.append(time.perf_counter())),
                        module.register_forward_hook(stop)]

    @contextmanager
    def untimed(self) -> Iterator[None]:
        """The timed modules without their timing hooks for the block: a module is then picklable
        (a collector worker process gets a copy of the policy)."""
        for handle in self._hooks:
            handle.remove()
        self._hooks = []
        try:
            yield
        finally:
            for module, name in self._timed:
                self._hook(module, name)

    def as_dict(self) -> dict[str, float]:
        return dict(self._seconds)
