"""The hostile-input suite: counts its cases per category and prints them after the run."""

from __future__ import annotations

from collections import Counter

import pytest

CATEGORIES = {
    "test_config_values": "config values",
    "test_config_files": "config files and --set parsing",
    "test_paths": "paths, permissions and run-folder safety",
    "test_checkpoints": "checkpoints and weight files",
    "test_env_kwargs": "env ids, env kwargs and image folders",
    "test_library_calls": "library calls and numerics",
    "test_media": "W&B and video logging",
    "test_signals": "signals and pipes",
    "test_concurrency": "concurrent runs and locks",
    "test_resume": "resume equals an uninterrupted run",
    "test_kill_at_every_write": "SIGKILL at every file write",
}

_counts: Counter = Counter()
KILL_POINTS: Counter = Counter()
"""Kill points checked per logger by ``test_kill_at_every_write`` (each a case of its own)."""


def pytest_collection_modifyitems(items) -> None:
    for item in items:
        module = getattr(item, "module", None)  # doctest items have none
        name = module.__name__.rsplit(".", 1)[-1] if module is not None else ""
        if name in CATEGORIES:
            _counts[name] += 1


@pytest.hookimpl(trylast=True)
def pytest_terminal_summary(terminalreporter) -> None:
    if not _counts:
        return
    terminalreporter.section("hostile-input suite")
    for module, name in CATEGORIES.items():
        if _counts[module]:
            terminalreporter.write_line(f"{_counts[module]:4d}  {name}")
    for logger, points in sorted(KILL_POINTS.items()):
        terminalreporter.write_line(f"{points:4d}  kill points checked (logger={logger})")
    total = sum(_counts.values()) - _counts["test_kill_at_every_write"] + sum(KILL_POINTS.values())
    terminalreporter.write_line(f"{total:4d}  distinct cases in all (each kill point counted as one)")
