"""Packaging: one version source, the MIT license (SPDX, PEP 639), py.typed shipped in the wheel."""

from __future__ import annotations

import email
import importlib.metadata
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import torchrl_elm
from torchrl_elm.cli import main

ROOT = Path(__file__).resolve().parents[1]

# Builds the wheel with the installed setuptools (no network); its deprecation warnings (e.g. for
# a `license = {text = ...}` table) are errors.
BUILD = """
import sys, warnings
from setuptools import build_meta
from setuptools.warnings import SetuptoolsDeprecationWarning
warnings.simplefilter("error", SetuptoolsDeprecationWarning)
print(build_meta.build_wheel(sys.argv[1]))
"""


def test_version_is_the_installed_distribution_version():
    assert torchrl_elm.__version__ == importlib.metadata.version("torchrl_elm")


def test_cli_version_flag_prints_the_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"torchrl-elm {torchrl_elm.__version__}"


def test_the_wheel_ships_py_typed_the_recipes_the_license_and_the_version(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, src / name)
    for package in ("torchrl_elm", "envs"):
        shutil.copytree(ROOT / package, src / package, ignore=shutil.ignore_patterns("__pycache__"))
    out = tmp_path / "dist"
    build = subprocess.run([sys.executable, "-c", BUILD, str(out)], cwd=src, capture_output=True, text=True)
    assert build.returncode == 0, build.stderr[-3000:]
    wheel = out / build.stdout.strip().splitlines()[-1]
    with zipfile.ZipFile(wheel) as zf:
        names = zf.namelist()
        dist_info = next(n.split("/")[0] for n in names if n.endswith(".dist-info/METADATA"))
        metadata = email.message_from_bytes(zf.read(f"{dist_info}/METADATA"))
        license_text = zf.read(f"{dist_info}/licenses/LICENSE").decode()
    assert "torchrl_elm/py.typed" in names
    assert {"torchrl_elm/recipes/maze_helm.yaml", "torchrl_elm/recipes/trunks/digits_c16-32_32px.pt"} <= set(names)
    assert metadata["Version"] == torchrl_elm.__version__
    assert metadata["License-Expression"] == "MIT" and metadata["License-File"] == "LICENSE"
    assert "Copyright (c) 2026 the torchrl_elm authors" in license_text
    assert "sklearn" in metadata.get_all("Provides-Extra")
