"""recipes/difficulty_curve.py: one bench per value of a knob, gathered into a table and a plot."""

from __future__ import annotations

import json

from tests.scripts import load_recipe_script

TINY = ["frames=120", "frames_per_batch=40", "num_envs=1", "init_random_frames=40", "encoder_fit_frames=40",
        "eval_first=null", "eval_interval=80", "eval_episodes=2", "bellman_iterations=2", "image_size=16",
        "model_kwargs.num_features=32"]


def test_a_curve_benches_each_value_and_tabulates_and_plots_it(tmp_path):
    script = load_recipe_script("difficulty_curve")
    out = tmp_path / "curve"
    result = script.curve(["maze_elm"], "env_kwargs.size", ["5", "9"], [0], out, jobs=1, overrides=TINY)
    assert [p["value"] for p in result["points"]] == ["5", "9"]
    for point in result["points"]:
        (row,) = point["rows"]
        assert row["recipe"] == "maze_elm" and row["seeds"] == 1 and row["failed"] == 0
        config = (out / point["value"] / "runs" / "maze_elm" / "s0" / "config.yaml").read_text()
        assert f"size: {point['value']}" in config and "frames: 120" in config
        assert (out / point["value"] / "results.md").is_file()
    table = script.markdown(result)
    assert "| maze_elm | 9 | " in table and "| maze_elm | 5 | " in table
    script.plot(result, tmp_path / "curve.png")
    assert (tmp_path / "curve.png").stat().st_size > 1000
    assert json.loads(json.dumps(result))["knob"] == "env_kwargs.size"
