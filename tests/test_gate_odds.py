"""recipes/gate_odds.py: the chance that a multi-seed check passes, from its seeds' start_success reports."""

from __future__ import annotations

import itertools
import json
import math
import sys

import pytest

from tests.scripts import load_recipe_script

script = load_recipe_script("gate_odds")
start_success = load_recipe_script("start_success")


def _report(tmp_path, name, expected, **gate):
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps({"expected_success": expected, **gate}))
    return path


def test_the_passing_count_distribution_is_every_outcome_summed():
    probabilities = [0.9, 0.5, 0.2]
    brute = [0.0] * 4
    for outcome in itertools.product([0, 1], repeat=3):
        brute[sum(outcome)] += math.prod(p if o else 1 - p for p, o in zip(probabilities, outcome, strict=True))
    assert script.passing_count_distribution(probabilities) == pytest.approx(brute)


def test_equal_chances_give_the_binomial():
    exactly = script.passing_count_distribution([0.7] * 5)
    assert exactly == pytest.approx([math.comb(5, k) * 0.7**k * 0.3 ** (5 - k) for k in range(6)])


def test_each_seed_gets_its_gate_chance_and_the_check_its_tail(tmp_path):
    reports = [_report(tmp_path, "s0", 1.0), _report(tmp_path, "s1", 0.9), _report(tmp_path, "s2", 0.5)]
    odds = script.gate_odds(reports, threshold=0.9, eval_episodes=20)
    chances = [start_success.gate_pass_probability(p, 20, 0.9) for p in (1.0, 0.9, 0.5)]
    assert [s["gate_pass_probability"] for s in odds["seeds"]] == [round(c, 4) for c in chances]
    assert odds["p_at_least"]["3"] == pytest.approx(math.prod(chances), abs=1e-4)
    assert odds["p_at_least"]["0"] == 1.0 and odds["expected_passing"] == pytest.approx(sum(chances), abs=1e-3)


def test_a_report_that_records_its_gate_is_read_as_recorded(tmp_path):
    report = _report(tmp_path, "s0", 0.8, threshold=0.5, eval_episodes=4)
    odds = script.gate_odds([report])
    assert odds["seeds"][0]["gate_pass_probability"] == round(start_success.gate_pass_probability(0.8, 4, 0.5), 4)


def test_a_missing_or_contradicted_gate_is_refused_naming_the_report(tmp_path):
    old = _report(tmp_path, "old", 0.9)
    with pytest.raises(ValueError, match=r"old\.json records no threshold; give it with --threshold"):
        script.gate_odds([old], eval_episodes=20)
    new = _report(tmp_path, "new", 0.9, threshold=0.9, eval_episodes=20)
    with pytest.raises(ValueError, match=r"new\.json records eval_episodes=20, but --eval-episodes 100 was given"):
        script.gate_odds([new], threshold=0.9, eval_episodes=100)
    other = tmp_path / "other.json"
    other.write_text("{}")
    with pytest.raises(ValueError, match=r"other\.json is not a start_success.py report"):
        script.gate_odds([other], threshold=0.9, eval_episodes=20)
    with pytest.raises(ValueError, match="no start_success reports given"):
        script.gate_odds([])
    with pytest.raises(ValueError, match=r"a pass probability must be in \[0, 1\], got 1.5"):
        script.passing_count_distribution([1.5])


def test_the_cli_prints_and_writes_the_odds(tmp_path, monkeypatch, capsys):
    reports = [str(_report(tmp_path, f"s{i}", p)) for i, p in enumerate([0.95, 0.85])]
    out = tmp_path / "odds.json"
    monkeypatch.setattr(sys, "argv", ["gate_odds.py", *reports, "--threshold", "0.9", "--eval-episodes", "20",
                                      "--out", str(out)])
    script.main()
    assert json.loads(capsys.readouterr().out) == json.loads(out.read_text())
    assert set(json.loads(out.read_text())["p_at_least"]) == {"0", "1", "2"}
