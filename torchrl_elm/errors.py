"""What can go wrong in a run, as exception types the CLI maps to its exit codes.

Bad input (exit code 2) is :class:`ConfigError`, :class:`RunFolderError`,
:class:`CheckpointError` and the other ``ValueError`` / ``TypeError`` / ``FileNotFoundError``
raised before a run starts. Once a run has started, a failure is not the user's input:
:class:`TrainingFailed` (exit code 1; :class:`NumericalFailure` when the solve diverged), and a
signal is :class:`TrainingInterrupted` (exit code 128 + the signal number). Both name the
folder that ``torchrl-elm train --resume`` continues from. In a data-parallel run, a rank that
died ends the others with :class:`CollectiveFailed` (exit code 1).

Examples:
    >>> err = NumericalFailure("the solve diverged", frames=1200, checkpoint_frames=800, resume_dir="runs/r1")
    >>> isinstance(err, TrainingFailed), err.frames
    (True, 1200)
"""

from __future__ import annotations

import signal


class ConfigError(ValueError):
    """A configuration value or key is invalid (the CLI prints it as one line, exit code 2);
    importable from :mod:`torchrl_elm.config` too, where the configs are built."""


class RunFolderError(ValueError):
    """The output folder cannot take a run: a file, not writable, busy, or nothing to resume there."""


class CheckpointError(ValueError):
    """A file is not a readable torchrl_elm checkpoint (truncated, corrupt, or something else)."""


class TrainingFailed(RuntimeError):
    """A run that had started failed for a reason that is not its input (a bug, a full disk, …).

    Args:
        message: what failed.
        frames: environment frames trained when it failed.
        checkpoint_frames: frames of the last checkpoint kept, or None when there is none.
        resume_dir: the folder to pass to ``train --resume`` (the run's ``--out``), or None.
    """

    def __init__(self, message: str, *, frames: int, checkpoint_frames: int | None = None,
                 resume_dir: str | None = None) -> None:
        super().__init__(message)
        self.frames = frames
        self.checkpoint_frames = checkpoint_frames
        self.resume_dir = resume_dir


class NumericalFailure(TrainingFailed):
    """The closed-form solve (or DQN's loss) diverged or overflowed (the message names the setting to change)."""


class CollectiveFailed(Exception):
    """A ``torch.distributed`` collective of a data-parallel run timed out or lost a rank (exit code 1).

    Another rank probably died or stalled for longer than ``dist_timeout_s``; the message names
    the collective, and the other ranks' logs say why.
    """


class TrainingInterrupted(Exception):
    """SIGINT or SIGTERM stopped a run, after checkpointing it when it could.

    Args:
        signum: the signal received.
        checkpoint_frames: frames of the last checkpoint kept, or None when there is none.
        resume_dir: the folder to pass to ``train --resume`` (the run's ``--out``), or None.
    """

    def __init__(self, signum: int, *, checkpoint_frames: int | None, resume_dir: str | None) -> None:
        self.signum = signum
        self.checkpoint_frames = checkpoint_frames
        self.resume_dir = resume_dir
        super().__init__(f"{signal.Signals(signum).name} received")


def resume_hint(err: TrainingFailed | TrainingInterrupted) -> str:
    """What was kept of a stopped run and how to continue it, as one clause.

    Examples:
        >>> resume_hint(TrainingInterrupted(2, checkpoint_frames=800, resume_dir="runs/r1"))
        'checkpoint at 800 frames kept: continue with torchrl-elm train --resume runs/r1'
    """
    if err.resume_dir is None:
        return "nothing was kept"
    kept = (f"checkpoint at {err.checkpoint_frames} frames kept" if err.checkpoint_frames is not None
            else "no checkpoint yet")
    return f"{kept}: continue with torchrl-elm train --resume {err.resume_dir}"


def one_line(err: BaseException) -> str:
    """``"Type: message"`` of ``err`` on one line (for messages that quote an underlying error)."""
    return " ".join(f"{type(err).__name__}: {err}".split())
