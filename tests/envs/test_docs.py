"""The ``Examples:`` blocks of the envs package run as written."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "envs",
    "envs.maze",
    "envs.object_sorting",
    "envs.oracle",
    "envs.rendering",
    "envs.rock_paper_scissors",
    "envs.slide_puzzle",
    "envs.target_reach",
    "envs.torchrl_env",
    "envs.validation",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
