"""SIGKILL at each file write of a run: the finished run it replaces is never altered, and
``train --resume`` always finishes the killed run with the summary of an uninterrupted one.

One case per kill point: :mod:`tests.hostile.fault_runner` (a subprocess that forks a child per
kill point) does the killing and reports every point; each is checked here.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.hostile import conftest
from tests.hostile.helpers import REPO

SWEEPS = {"none": 1, "csv": 12}
"""Logger → stride between kill points: every write of the run folder code (``logger=none``),
and every 12th write with the CSV logger (its ~80 extra writes are TorchRL's, inside staging)."""


@pytest.fixture(scope="module", params=list(SWEEPS))
def sweep(request, tmp_path_factory):
    workdir = tmp_path_factory.mktemp(f"faults-{request.param}")
    result = subprocess.run([sys.executable, "-m", "tests.hostile.fault_runner", str(workdir), request.param,
                             str(SWEEPS[request.param])], cwd=REPO, capture_output=True, text=True, timeout=600,
                            env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert result.returncode == 0, result.stderr[-3000:]
    return request.param, json.loads(result.stdout)


def test_every_kill_point(sweep):
    logger, report = sweep
    cases = report["cases"]
    assert report["writes"] >= (30 if logger == "none" else 100) and len(cases) >= 9
    before_start, resumed = 0, 0
    for case in cases:
        where = f"kill at write {case['k']} ({case['op']})"
        assert case["killed"], where
        assert case["after_kill"] in ("intact", "replaced"), where  # never a mixed or half-written folder
        assert case["user_file_kept"], where
        if case["resume_code"] == 0:
            resumed += 1
            assert case["final"] == "matches" and case["left_over"] == [], (where, case)
        else:  # the kill came before the new run had a folder, or after it had fully landed
            assert case["resume_code"] == 2 and "nothing to resume" in case["resume_said"][0], (where, case)
            assert case["final"] in ("F kept", "matches"), where
            # at most the dead run's lock file and half-made staging folder, which the next run removes
            assert all(n == ".run.lock" or n.startswith(".run.partial-") for n in case["left_over"]), (where, case)
            before_start += case["final"] == "F kept"
    assert resumed >= len(cases) // 2
    assert [c["after_kill"] for c in cases].count("replaced") >= 1 and before_start >= 1
    conftest.KILL_POINTS[logger] = len(cases)
