"""When a run evaluates, whether it has solved its task, and when it stops."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class EvalSchedule:
    """Greedy evaluations every ``interval`` frames (and at the end of the budget).

    With ``first``, the evaluations start on a geometric grid: ``first``, ``2·first``, ``4·first``
    … while below ``interval``, then every multiple of ``interval`` (250, 500, 1000, 2000, 4000 …
    for ``first=250, interval=2000``), so a fast learner is not held back by a coarse schedule.

    The first evaluation at or above ``threshold`` gives the time to threshold (frames and
    training seconds); a ``stop_on_solve`` run stops after ``stop_streak`` consecutive passes.

    Examples:
        >>> schedule = EvalSchedule(interval=1000, total_frames=5000, threshold=0.9, stop_streak=2)
        >>> schedule.due(999), schedule.due(1000)
        (False, True)
        >>> schedule.record(1000, seconds=2.0, score=0.95), schedule.record(2000, seconds=4.0, score=1.0)
        (False, True)
        >>> schedule.solve_frames, schedule.solve_seconds, schedule.evaluations
        (1000, 2.0, 2)
        >>> grid = EvalSchedule(interval=2000, total_frames=9000, first=250)
        >>> points = []
        >>> while grid.next_eval < 9000:
        ...     points.append(grid.next_eval)
        ...     _ = grid.record(grid.next_eval, seconds=0.0, score=0.0)
        >>> points
        [250, 500, 1000, 2000, 4000, 6000, 8000]
    """

    interval: int
    total_frames: int
    threshold: float | None = None
    stop_on_solve: bool = True
    stop_streak: int = 1
    first: int | None = None
    next_eval: int = 0
    streak: int = 0
    solve_frames: int | None = None
    solve_seconds: float | None = None
    evaluations: int = 0

    def __post_init__(self) -> None:
        self.next_eval = self.next_eval or self.first or self.interval

    def _after(self, point: int) -> int:
        if 2 * point < self.interval:
            return 2 * point
        return (point // self.interval + 1) * self.interval

    def due(self, frames: int) -> bool:
        """Whether an evaluation is due after ``frames`` frames."""
        return frames >= self.next_eval or frames >= self.total_frames

    def record(self, frames: int, *, seconds: float, score: float) -> bool:
        """Books an evaluation's mean return; returns whether the run should stop."""
        self.evaluations += 1
        while self.next_eval <= frames:
            self.next_eval = self._after(self.next_eval)
        solved = self.threshold is not None and score >= self.threshold
        self.streak = self.streak + 1 if solved else 0
        if solved and self.solve_frames is None:
            self.solve_frames, self.solve_seconds = frames, seconds
        return self.stop_on_solve and self.streak >= self.stop_streak
