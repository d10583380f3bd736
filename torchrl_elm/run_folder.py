"""The run folder of one training run, which no crash, kill or second run can leave half-written.

For ``--out P/NAME`` a run works in a staging folder beside its target and replaces the target
only once it is complete, in one atomic folder swap:

* ``P/NAME/``: the last finished run — ``config.yaml``, ``checkpoint.pt``, ``summary.json``,
  ``logs/`` (and ``wandb/``). Nothing writes into it; it is replaced whole.
* ``P/.NAME.partial/``: the run in progress, with the same files and the periodic
  checkpoints; an interrupted or killed run stays here, and ``train --resume P/NAME``
  continues it. A new run into ``P/NAME`` starts a fresh one. A data-parallel run's periodic
  checkpoint is one shard per rank, ``checkpoint-FRAMES.rankR.pt``, each written by its rank
  (so the folder must be on a filesystem all ranks share), and ``ranks.json``, its world size
  and the frames of its last checkpoint of which every rank's shard exists.
* ``P/.NAME.lock``: held (``flock``) while a run uses ``NAME``, so a second run gets a clear
  error; a lock left by a dead process does not block.
* ``P/.NAME.commit``: exists only while a finished run replaces ``NAME``; the next run (or
  ``--resume``) completes a replacement that a crash interrupted.

Files in ``P/NAME`` that a run does not write itself (a video from ``eval --video``, earlier W&B
runs under ``wandb/``, a log the caller writes there) are carried over into the new run folder as
hard links, so a file still open for writing goes on growing there.

Examples:
    >>> import tempfile
    >>> from torchrl_elm.config import load_config
    >>> out = Path(tempfile.mkdtemp()) / "run"
    >>> with RunFolder(out).open(load_config(out=str(out), logger="none")) as run:
    ...     _ = run.finish({"config": {}, "loss": {}, "exploration": {}}, {"frames": 0})
    >>> sorted(p.name for p in out.iterdir()), sorted(p.name for p in out.parent.iterdir())
    (['checkpoint.pt', 'config.yaml', 'summary.json'], ['run'])
"""

from __future__ import annotations

import glob
import json
import logging
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from torchrl.record.loggers import Logger

from torchrl_elm.atomic_files import TEMP_SUFFIX, exchange, fsync_dir, write_text_atomic
from torchrl_elm.checkpoint import CHECKPOINT_NAME, load_checkpoint, save_checkpoint
from torchrl_elm.config import TrainConfig, load_config, save_config
from torchrl_elm.distributed import gather_objects, rank, world_size
from torchrl_elm.errors import RunFolderError
from torchrl_elm.folder_lock import FolderLock
from torchrl_elm.loggers import close_logger, make_logger

log = logging.getLogger(__name__)

CONFIG_NAME = "config.yaml"
SUMMARY_NAME = "summary.json"
MANIFEST_NAME = "ranks.json"
"""A data-parallel run's world size and last complete checkpoint, in its staging folder (never in ``--out``)."""
RUN_ENTRIES = frozenset({CONFIG_NAME, CHECKPOINT_NAME, SUMMARY_NAME, "logs"})
"""What a run writes and replaces; anything else in a run folder is carried over."""

_UNCOMPARED = ("progress", "out")
"""Config fields a resumed run may change."""


def _inode(path: Path) -> int | None:
    try:
        return os.stat(path).st_ino
    except OSError:
        return None


def _copy(src: Path, dst: Path) -> None:
    """Hard-links (or copies) ``src`` to a new ``dst``, never following symlinks."""
    if src.is_symlink():
        os.symlink(os.readlink(src), dst)
        return
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _merge(src: Path, dst: Path) -> None:
    """Adds what ``src`` holds and ``dst`` lacks to ``dst``; ``src`` is left as it is."""
    if src.is_dir() and not src.is_symlink():
        if not dst.exists():
            shutil.copytree(src, dst, symlinks=True, copy_function=lambda a, b: _copy(Path(a), Path(b)))
        elif dst.is_dir():
            for child in src.iterdir():
                _merge(child, dst / child.name)
    elif not dst.exists() and not dst.is_symlink():
        _copy(src, dst)


class RunFolder:
    """Where a run writes (:attr:`path`, the staging folder) and how it lands in ``--out``.

    Use it in three steps: :meth:`check` (no side effects; call it before anything slow),
    :meth:`open` (locks, cleans up after crashed runs, prepares the staging folder and the logger),
    then :meth:`checkpoint` any number of times and :meth:`finish` once; leaving the ``with``
    block without :meth:`finish` keeps the unfinished run for ``--resume``.

    Args:
        target: the run folder (``--out``).
    """

    def __init__(self, target: str | Path) -> None:
        self.target = Path(target)
        self.folder = Path(os.path.realpath(self.target))  # a symlinked --out: the folder it points to
        self.name, self.parent = self.folder.name, self.folder.parent
        self.partial = self.parent / f".{self.name}.partial"
        self.journal = self.parent / f".{self.name}.commit"
        self.old = self.parent / f".{self.name}.old"
        self._lock = FolderLock(self.parent / f".{self.name}.lock", what=f"run folder {str(self.target)!r}")
        self.logger: Logger | None = None
        self.resume_payload: dict[str, Any] | None = None
        self.finished_summary: dict[str, Any] | None = None

    @property
    def path(self) -> Path:
        """The staging folder the run writes into."""
        return self.partial

    def shard(self, rank: int, frames: int) -> Path:
        """Rank ``rank``'s shard of a data-parallel run's checkpoint at ``frames``, in the staging folder."""
        return self.partial / f"checkpoint-{frames}.rank{rank}.pt"

    def manifest(self) -> dict[str, Any] | None:
        """The unfinished data-parallel run's ``{"world_size", "frames"}`` (frames None before its first
        complete checkpoint), or None for a run of one process."""
        path = self.partial / MANIFEST_NAME
        return json.loads(path.read_text()) if path.is_file() else None

    # ------------------------------------------------------------------ before anything is touched
    def check(self, *, resume: bool = False) -> None:
        """Raises RunFolderError if the run could not land in the target; writes nothing.

        Rejected: a target that is a file, or lies under one; a target or parent without write
        permission; an existing folder that holds subfolders but no run (a home or a repository:
        training would replace it; loose files, such as a log the caller writes there, are
        carried over); with ``resume``, a target without an unfinished run.
        """
        target = self.target
        if not self.name or self.folder == self.folder.parent:
            raise RunFolderError(f"--out {str(target)!r} is not a folder name")
        if target.exists() and not target.is_dir():
            raise RunFolderError(f"--out {str(target)!r} is a file, not a folder")
        ancestor = self.parent
        while not ancestor.exists():
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            raise RunFolderError(f"--out {str(target)!r} cannot be created: {str(ancestor)!r} is a file")
        for folder in ([target, self.parent] if target.is_dir() else [ancestor]):
            if not os.access(folder, os.W_OK | os.X_OK):
                raise RunFolderError(f"--out {str(target)!r} is not writable: no write permission on {str(folder)!r}")
        if self.folder.is_dir() and not resume:
            entries = list(self.folder.iterdir())
            folders = sorted(p.name for p in entries if p.is_dir())
            if folders and not {p.name for p in entries} & RUN_ENTRIES:  # a home, a repository: not a run's
                shown = ", ".join(folders[:3]) + (", ..." if len(folders) > 3 else "")
                raise RunFolderError(f"--out {str(target)!r} holds folders but no run ({shown}): a run replaces "
                                     "its folder, so choose a new one, or an empty one")
        if resume and not self.partial.is_dir() and not self.journal.exists():
            finished = (target / SUMMARY_NAME).is_file()
            raise RunFolderError(f"nothing to resume in {str(target)!r}: " + (
                "its run is finished" if finished else f"no unfinished run ({self.partial.name} is absent)"))

    def saved_config(self) -> TrainConfig:
        """The config of the unfinished run (for ``--resume``).

        A run stopped while replacing the target has its config in the target already.
        """
        self.check(resume=True)
        source = self.partial if (self.partial / CONFIG_NAME).is_file() else self.folder
        return load_config(source / CONFIG_NAME, out=str(self.target))

    # ------------------------------------------------------------------ the run
    def open(self, cfg: TrainConfig, *, resume: bool = False) -> RunFolder:
        """Locks the target, completes or clears what crashed runs left, prepares :attr:`path`.

        A new run discards an unfinished one; ``resume`` reopens it, loading its last checkpoint
        into :attr:`resume_payload` (None when it was killed before its first one), or, when the
        run had finished and only its replacement of the target was left to complete, sets
        :attr:`finished_summary`.
        """
        self.check(resume=resume)
        try:
            self.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise RunFolderError(f"--out {str(self.target)!r} cannot be created: {err.strerror}") from err
        self._lock.acquire()
        try:
            self._recover()
            if resume:
                self._reopen(cfg)
            else:
                self._start(cfg)
            payload = self.resume_payload or {}
            if "summary" not in payload and self.finished_summary is None:  # a finished run logs nothing more
                step = payload.get("frames", 0) if resume else None
                self.logger = make_logger(cfg, self.path, name=self.name, resume_step=step)
        except BaseException:
            self._lock.release()
            raise
        return self

    def reopen_finished(self, cfg: TrainConfig, *, step: int) -> RunFolder:
        """Reopens the finished run in the target to train it further (``cfg.frames`` is the new budget).

        Like :meth:`open`, but the staging folder starts with copies (not links: the logger
        appends to them) of the finished run's logs, and the logger goes on after ``step``.

        Raises:
            RunFolderError: when the target holds no finished run.
        """
        if not (self.folder / SUMMARY_NAME).is_file():
            raise RunFolderError(f"no finished run in {str(self.target)!r} to train further")
        self._lock.acquire()
        try:
            self._recover()
            self._start(cfg, logs=self.folder / "logs")
            self.logger = make_logger(cfg, self.path, name=self.name, resume_step=step)
        except BaseException:
            self._lock.release()
            raise
        return self

    def _start(self, cfg: TrainConfig, *, logs: Path | None = None) -> None:
        if self.partial.exists():
            log.warning("discarding the unfinished run in %s (train --resume would have continued it)", self.partial)
            shutil.rmtree(self.partial)
        staging = Path(tempfile.mkdtemp(dir=self.parent, prefix=f".{self.name}.partial-", suffix=TEMP_SUFFIX))
        if logs is not None and logs.is_dir():
            shutil.copytree(logs, staging / "logs", symlinks=True)
        save_config(cfg, staging / CONFIG_NAME)
        if world_size() > 1:  # a resume of the folder needs as many ranks
            self._write_manifest(staging, frames=None)
        os.rename(staging, self.partial)  # a .partial folder always holds its config
        fsync_dir(self.parent)

    def _reopen(self, cfg: TrainConfig) -> None:
        if not self.partial.is_dir():  # _recover completed its replacement of the target
            self.finished_summary = json.loads((self.folder / SUMMARY_NAME).read_text())
            return
        saved = load_config(self.partial / CONFIG_NAME, out=cfg.out).to_dict()
        asked = cfg.to_dict()
        changed = [k for k in asked if k not in _UNCOMPARED and asked[k] != saved.get(k)]
        if changed:
            key = changed[0]
            raise RunFolderError(f"the unfinished run in {str(self.target)!r} has {key}={saved.get(key)!r}, "
                                 f"not {asked[key]!r}: resume it with its own config")
        for stale in self.partial.glob(f".*{TEMP_SUFFIX}"):
            stale.unlink()
        if (self.partial / CHECKPOINT_NAME).is_file():  # a data-parallel run has one only while it finishes
            self.resume_payload = load_checkpoint(self.partial)
        elif (frames := (self.manifest() or {}).get("frames")) is not None:  # rank 0's shard
            self.resume_payload = load_checkpoint(self.shard(0, frames))

    def checkpoint(self, payload: dict[str, Any]) -> Path:
        """Writes ``checkpoint.pt`` of the unfinished run (atomically).

        Data-parallel, every rank calls it at once (the others through :func:`save_shard`): rank 0
        writes its shard, then, once all ranks have, the manifest naming their step, and removes
        the shards of every other step.
        """
        if world_size() == 1:
            return save_checkpoint(self.path, payload)
        path, frames = save_shard(self, payload), payload["frames"]
        self._write_manifest(self.partial, frames=frames)
        kept = {self.shard(r, frames) for r in range(world_size())}
        for stale in self._shards():
            if stale not in kept:
                stale.unlink()
        return path

    def _shards(self) -> list[Path]:
        return list(self.partial.glob("checkpoint-*.rank*.pt"))

    @staticmethod
    def _write_manifest(folder: Path, *, frames: int | None) -> None:
        write_text_atomic(folder / MANIFEST_NAME, json.dumps({"world_size": world_size(), "frames": frames}))

    def finish(self, checkpoint: dict[str, Any], summary: dict[str, Any]) -> Path:
        """Closes the logger, writes the final checkpoint and summary, and replaces the target.

        Returns the target folder.
        """
        self._close_logger()
        save_checkpoint(self.path, checkpoint)
        write_text_atomic(self.path / SUMMARY_NAME, json.dumps(summary, indent=2, allow_nan=False))
        for resume_file in [*self._shards(), *self.path.glob(MANIFEST_NAME)]:  # a finished run is not resumed
            resume_file.unlink()
        self._commit()
        self.close()
        return self.target

    def close(self) -> None:
        """Closes the logger and releases the lock; an unfinished run stays in :attr:`path`."""
        self._close_logger()
        self._lock.release()

    def _close_logger(self) -> None:
        try:
            close_logger(self.logger)
        except Exception as err:  # logging never fails a run
            log.warning("closing the %s logger failed: %s", type(self.logger).__name__, err)
        self.logger = None

    @property
    def resume_dir(self) -> str | None:
        """The unfinished run's folder, where it exists."""
        return str(self.partial) if self.partial.is_dir() else None

    def __enter__(self) -> RunFolder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ replacing the target
    def _commit(self) -> None:
        if self.folder.is_dir():
            for entry in self.folder.iterdir():
                if entry.name not in RUN_ENTRIES and not entry.name.endswith(TEMP_SUFFIX):
                    _merge(entry, self.path / entry.name)
        fsync_dir(self.path)
        write_text_atomic(self.journal, json.dumps({"inode": _inode(self.path)}))
        self._swap()
        self._clean_up_commit()

    def _swap(self) -> None:
        if not self.folder.exists():
            os.rename(self.path, self.folder)
        elif not exchange(self.path, self.folder):  # no atomic exchange here: two renames
            os.rename(self.folder, self.old)
            os.rename(self.path, self.folder)
        fsync_dir(self.parent)

    def _clean_up_commit(self) -> None:
        for folder in (self.partial, self.old):  # after the swap .partial holds the replaced run
            shutil.rmtree(folder, ignore_errors=True)
        self.journal.unlink(missing_ok=True)
        fsync_dir(self.parent)

    def _recover(self) -> None:
        """Completes a replacement a crash interrupted; removes half-made staging folders."""
        if self.journal.exists():
            try:
                inode = json.loads(self.journal.read_text())["inode"]
            except (OSError, ValueError, KeyError, TypeError):
                inode = None
            if inode is not None and _inode(self.folder) != inode and _inode(self.partial) == inode:
                log.warning("completing the replacement of %s that a crash interrupted", self.target)
                self._swap()
            if inode is not None and _inode(self.folder) == inode:
                self._clean_up_commit()
            else:
                self.journal.unlink(missing_ok=True)
        name = glob.escape(self.name)
        for stale in self.parent.glob(f".{name}.partial-*{TEMP_SUFFIX}"):
            shutil.rmtree(stale, ignore_errors=True)
        for stale in self.parent.glob(f"..{name}.commit.*{TEMP_SUFFIX}"):  # write_text_atomic's temporaries
            stale.unlink(missing_ok=True)
        if self.old.exists() and self.folder.exists():
            shutil.rmtree(self.old, ignore_errors=True)


def save_shard(folder: RunFolder, payload: dict[str, Any]) -> Path:
    """Writes this rank's shard of a data-parallel checkpoint (atomically) and waits for every rank's.

    Every rank calls it at the same batch; a rank that could not write raises its error, and the
    others a RuntimeError naming it, so none waits for a shard that will not come.
    """
    path = folder.shard(rank(), payload["frames"])
    try:
        save_checkpoint(path, payload)
        error = None
    except Exception as err:
        error = err
    failed = [r for r, bad in enumerate(gather_objects(error is not None, "checkpoint-shard check")) if bad]
    if error is not None:
        raise error
    if failed:
        raise RuntimeError(f"rank {failed[0]} could not write its checkpoint shard into {str(folder.partial)!r}")
    return path
