"""Shipped recipes: found by name, listed, trained by ``--env/--model`` alone, their paths relative to themselves."""

from __future__ import annotations

import itertools

import pytest
import yaml

from torchrl_elm.cli import main
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.models import MODELS
from torchrl_elm.recipes import RECIPES, config_file, default_recipe, recipe_path, recipes

# a maze run of a few seconds, whatever the recipe's own budget and network
TINY_RUN = ["--set", "frames=200", "--set", "frames_per_batch=40", "--set", "num_envs=1", "--set",
            "init_random_frames=40", "--set", "encoder_fit_frames=40", "--set", "eval_interval=80", "--set",
            "eval_episodes=2", "--set", "bellman_iterations=2", "--set", "progress=false", "--set", "env_kwargs.size=5",
            "--set", "image_size=16"]
TINY_MAZE = [*TINY_RUN, "--set", "model_kwargs.hidden_sizes=[16]", "--set", "model_kwargs.num_features=32"]


def test_env_and_model_alone_train_their_recipe_and_say_so(tmp_path, capsys):
    out = tmp_path / "maze"
    assert main(["train", "--env", "torchrl_elm/Maze-v0", "--model", "helm", "--out", str(out), *TINY_MAZE]) == 0
    err = capsys.readouterr().err
    assert f"training the recipe maze_helm ({RECIPES / 'maze_helm.yaml'})" in err and "--no-recipe" in err
    resolved = yaml.safe_load((out / "config.yaml").read_text())
    recipe = yaml.safe_load(recipe_path("maze_helm").read_text())
    # the recipe's settings where no flag or --set overrides them, the overrides where they do
    assert all(resolved[k] == recipe[k] for k in ("eval_first", "stop_on_solve", "stop_streak", "eps_frames", "ridge"))
    assert resolved["model_kwargs"]["scale_s"] == 10.0 and resolved["model_kwargs"]["num_features"] == 32
    assert resolved["frames"] == 200 and resolved["num_envs"] == 1


def test_no_recipe_trains_the_bare_defaults(tmp_path, capsys):
    out = tmp_path / "bare"
    assert main(["train", "--no-recipe", "--env", "torchrl_elm/Maze-v0", "--model", "helm", "--out", str(out),
                 *TINY_MAZE]) == 0
    assert "recipe" not in capsys.readouterr().err
    resolved = yaml.safe_load((out / "config.yaml").read_text())
    assert resolved["eval_first"] is None and resolved["stop_on_solve"] is False


def test_a_pair_without_a_recipe_trains_the_defaults_and_names_the_envs_recipes(tmp_path, capsys):
    assert default_recipe("torchrl_elm/Maze-v0", "chelm") is None
    out = tmp_path / "chelm"
    assert main(["train", "--env", "torchrl_elm/Maze-v0", "--model", "chelm", "--out", str(out), *TINY_RUN,
                 "--set", "model_kwargs.helm.hidden_sizes=[16]", "--set", "model_kwargs.helm.num_features=32"]) == 0
    err = capsys.readouterr().err
    assert ("no recipe trains chelm on torchrl_elm/Maze-v0, so this trains the bare defaults; the env's recipes "
            "at its defaults: maze_dqn, maze_elm, maze_helm, maze_kpelm, maze_lrf") in err
    resolved = yaml.safe_load((out / "config.yaml").read_text())
    assert resolved["eval_first"] is None and resolved["stop_on_solve"] is False


def test_an_env_without_recipes_trains_the_defaults_silently(tmp_path, capsys):
    assert main(["train", "--env", "Acrobot-v1", "--model", "elm", "--out", str(tmp_path / "acrobot"),
                 "--set", "frames=100", "--set", "frames_per_batch=50", "--set", "init_random_frames=50",
                 "--set", "encoder_fit_frames=50", "--set", "eval_episodes=1", "--set", "eval_interval=100",
                 "--set", "progress=false", "--set", "env_kwargs.max_episode_steps=20"]) == 0
    assert "recipe" not in capsys.readouterr().err


@pytest.mark.parametrize("argv,message", [
    (["--config", "maze_hlem"], "unknown recipe 'maze_hlem'; known recipes: cartpole_dqn, cartpole_elm"),
    (["--config", "missing/run.yaml"], "config file not found: 'missing/run.yaml'"),
])
def test_bad_recipe_input_is_one_line_exit_2(argv, message, tmp_path, capsys):
    assert main(["train", *argv, "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_recipes_command_lists_every_recipe_and_which_are_the_env_defaults(capsys):
    assert main(["recipes"]) == 0
    lines = capsys.readouterr().out.splitlines()
    names = {line.split()[0] for line in lines[1:-1]}
    assert names == {p.stem for p in RECIPES.glob("*.yaml")}
    assert any(line.startswith("maze_helm ") and "env defaults" in line for line in lines)
    assert any(line.startswith("object_sorting_lrf ") and "sort_by=color" in line for line in lines)
    assert main(["recipes", "--env", "CartPole-v1"]) == 0
    assert {line.split()[0] for line in capsys.readouterr().out.splitlines()[1:-1]} == {"cartpole_elm", "cartpole_dqn"}
    assert main(["recipes", "--env", "Nope-v0"]) == 2
    assert "no recipe trains --env 'Nope-v0'" in capsys.readouterr().err


def test_at_most_one_recipe_claims_each_env_and_model():
    envs = {r.env for r in recipes()}
    for env, model in itertools.product(envs, MODELS):
        default_recipe(env, model)  # raises when two recipes claim the pair
    assert default_recipe("CartPole-v1", "dqn") == "cartpole_dqn"


def test_a_relative_trunk_in_a_config_file_is_relative_to_the_file(tmp_path, monkeypatch):
    folder = tmp_path / "configs"
    folder.mkdir()
    (folder / "mine.yaml").write_text("model: chelm\nmodel_kwargs: {trunk: weights/t.pt}\n")
    monkeypatch.chdir(tmp_path)
    assert load_config(folder / "mine.yaml").model_kwargs["trunk"] == str(folder / "weights" / "t.pt")
    given = load_config(folder / "mine.yaml", ["model_kwargs.trunk=run/dqn"])  # --set stays as typed
    assert given.model_kwargs["trunk"] == "run/dqn"
    shipped = load_config(recipe_path("object_sorting_chelm")).model_kwargs["trunk"]
    assert shipped == str(RECIPES / "trunks" / "digits_c16-32_32px.pt")


def test_names_and_paths_resolve_apart(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert config_file("maze_helm") == RECIPES / "maze_helm.yaml"
    (tmp_path / "maze_helm").write_text("frames: 10\n")  # a file of that name in the cwd wins
    assert str(config_file("maze_helm")) == "maze_helm"
    with pytest.raises(ConfigError, match="unknown recipe 'nope'"):
        config_file("nope")


PROTOCOL = ("env", "env_kwargs", "eval_env_kwargs", "frames", "image_size", "grayscale", "frame_stack", "gamma", "eval_first",
            "eval_interval", "eval_episodes", "eval_fresh_seeds", "stop_on_solve", "stop_streak", "threshold")


def test_each_hard_task_pairs_its_elm_recipes_with_a_dqn_one_on_the_same_protocol(capsys):
    hard = [r for r in recipes() if r.tier == "hard"]
    tasks = {r.name.rsplit("_", 1)[0] for r in hard}
    assert len(tasks) == 6 and not any(r.is_default for r in hard)
    for task in tasks:
        elm, dqn = ([load_config(recipe_path(r.name)) for r in hard if r.name.rsplit("_", 1)[0] == task
                     and (r.model == "dqn") == is_dqn] for is_dqn in (False, True))
        assert len(elm) >= 1 and len(dqn) == 1, task
        for cfg in elm:
            assert {k: getattr(cfg, k) for k in PROTOCOL} == {k: getattr(dqn[0], k) for k in PROTOCOL}, (task, cfg.model)
    assert {r.model for r in hard if r.name.startswith("target_reach_3links_")} == {"kpelm", "chelm", "dqn"}
    assert main(["recipes", "--tier", "hard"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert {line.split()[0] for line in lines[1:-1]} == {r.name for r in hard}
    assert all(" hard " in line for line in lines[1:-1])


def test_a_recipe_scored_at_the_env_defaults_is_tier_default_whatever_it_trains_on(capsys):
    helm, dqn = (next(r for r in recipes() if r.name == f"slide_puzzle_depth10_{m}") for m in ("helm", "dqn"))
    assert helm.env_kwargs == {"min_scramble_depth": 1, "full_depth_probability": 0.5} and helm.tier == dqn.tier == "default"
    assert default_recipe("torchrl_elm/SlidePuzzle-v0", "helm") == "slide_puzzle_depth10_helm"
    assert default_recipe("torchrl_elm/SlidePuzzle-v0", "dqn") == "slide_puzzle_depth10_dqn"
    assert default_recipe("torchrl_elm/SlidePuzzle-v0", "elm") == "slide_puzzle_depth10_elm"  # helm's, one layer
    assert default_recipe("torchrl_elm/SlidePuzzle-v0", "lrf") == "slide_puzzle_depth10_lrf"  # the elm's protocol
    elm_cfg, dqn_cfg = load_config(recipe_path(helm.name)), load_config(recipe_path(dqn.name))
    assert {k: getattr(elm_cfg, k) for k in PROTOCOL} == {k: getattr(dqn_cfg, k) for k in PROTOCOL}
    assert not next(r for r in recipes() if r.name == "slide_puzzle_helm").is_default  # depth 6, scored so
    assert main(["recipes", "--env", "torchrl_elm/SlidePuzzle-v0", "--tier", "default"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("slide_puzzle_depth10_helm "))
    assert "scored at env defaults" in line and "trains on min_scramble_depth=1, full_depth_probability=0.5" in line
