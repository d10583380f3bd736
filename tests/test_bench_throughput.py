"""recipes/bench_throughput.py: its solve measurement and tables on tiny sizes (not the timings)."""

from __future__ import annotations

from tests.scripts import load_recipe_script

bench = load_recipe_script("bench_throughput")


def test_a_solve_case_times_the_tracked_update_and_the_old_rebuild():
    row = bench.solve_case(3000, 16, 2)
    assert row["n"] == 3000 and row["features"] == 16 and row["rounds"] == 2
    for key in ("store_seconds", "solve_seconds", "update_seconds", "rebuild_update_seconds", "peak_rss_mb"):
        assert row[key] > 0, key
    assert row["update_seconds"] == row["store_seconds"] + row["solve_seconds"]
    table = bench.solve_table([row])
    assert table.splitlines()[2].startswith("| 16 | 3000 |")


def test_the_loop_table_has_a_row_per_run_and_marks_missing_phases():
    rows = [{"recipe": "maze_helm", "label": "baseline", "num_envs": None, "frames": 8000, "train_seconds": 20.0,
             "fps": 400.0, "seconds": {}},
            {"recipe": "maze_helm", "label": "this", "num_envs": 16, "frames": 8000, "train_seconds": 8.0,
             "fps": 1000.0, "loop_fps": 1500.0,
             "seconds": {"warm_up": 4.0, "collect": 2.0, "store": 0.5, "solve": 1.5, "encode": 1.0}}]
    lines = bench.loop_table(rows).splitlines()
    assert len(lines) == 4
    assert lines[2].startswith("| maze_helm | baseline | 1 | 8000 |") and "| – |" in lines[2]
    assert "| 1500 | 4.00 | 2.00 | 0.50 | 1.50 | 1.00 |" in lines[3]


def test_train_commands_round_the_batch_up_to_a_multiple_of_the_envs():
    cmd = bench._train_command("maze_helm", 8000, 16, "/tmp/x")
    assert "num_envs=16" in cmd and "frames_per_batch=1008" in cmd and "stop_on_solve=false" in cmd
    assert not any(c.startswith("num_envs") for c in bench._train_command("maze_helm", 8000, None, "/tmp/x"))
