"""Atomic checkpoints: all-or-nothing writes, ordinary permissions, clear errors."""

from __future__ import annotations

import errno
import os

import pytest
import torch

from torchrl_elm.checkpoint import load_checkpoint, save_checkpoint

PAYLOAD = {"config": {"seed": 1}, "loss": {"w": torch.ones(2)}, "exploration": {}}


def test_round_trip_into_a_run_folder(tmp_path):
    path = save_checkpoint(tmp_path, PAYLOAD)
    assert path == tmp_path / "checkpoint.pt"
    assert torch.equal(load_checkpoint(tmp_path)["loss"]["w"], torch.ones(2))
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask
    assert [p.name for p in tmp_path.iterdir()] == ["checkpoint.pt"]  # no temporary left behind


def test_a_failed_write_keeps_the_previous_checkpoint(tmp_path):
    save_checkpoint(tmp_path, PAYLOAD)

    class Unpicklable:
        def __reduce__(self):
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        save_checkpoint(tmp_path, {**PAYLOAD, "config": Unpicklable()})
    assert load_checkpoint(tmp_path)["config"] == {"seed": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["checkpoint.pt"]


def test_missing_or_foreign_files_are_clear_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="no checkpoint at"):
        load_checkpoint(tmp_path / "nope")
    torch.save({"weights": 1}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="not a torchrl_elm checkpoint"):
        load_checkpoint(tmp_path / "other.pt")


def test_a_full_disk_is_an_os_error_naming_the_checkpoint(tmp_path, monkeypatch):
    save_checkpoint(tmp_path, PAYLOAD)

    def full_disk_save(payload, handle):  # what torch.save raises when the disk fills mid-write
        try:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        except OSError:
            raise RuntimeError("[enforce fail at inline_container.cc:672] . unexpected pos 4779648 vs 4779544")  # noqa: B904 (as torch.save: implicit chaining)

    monkeypatch.setattr(torch, "save", full_disk_save)
    with pytest.raises(OSError, match=r"could not write .*checkpoint\.pt: No space left on device") as caught:
        save_checkpoint(tmp_path, {**PAYLOAD, "config": {"seed": 2}})
    assert caught.value.errno == errno.ENOSPC
    monkeypatch.undo()
    assert load_checkpoint(tmp_path)["config"] == {"seed": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["checkpoint.pt"]
