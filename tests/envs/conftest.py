"""Shared fixtures of the environment tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.envs.helpers import write_image_folder


@pytest.fixture
def rps_dir(tmp_path: Path) -> Path:
    return write_image_folder(tmp_path / "rps", ("rock", "paper", "scissors"))


@pytest.fixture
def objects_dir(tmp_path: Path) -> Path:
    return write_image_folder(tmp_path / "objects", ("apple", "bolt", "cup", "duck"))
