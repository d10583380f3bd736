"""``extends`` in a config file: a variant names only what it changes; bad chains are one-line errors."""

from __future__ import annotations

import pytest

from torchrl_elm.cli import main
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.recipes import RECIPES, recipe_path


def test_a_file_extending_a_recipe_replaces_whole_values(tmp_path):
    (tmp_path / "mine.yaml").write_text("extends: target_reach_lrf\nenv_kwargs: {links: 3}\nframes: 500\n")
    base, mine = load_config(recipe_path("target_reach_lrf")), load_config(tmp_path / "mine.yaml")
    assert mine.env_kwargs == {"links": 3}  # the base's joint_steps, num_targets... are not merged in
    assert mine.frames == 500 and mine.model_kwargs == base.model_kwargs and mine.gamma == base.gamma
    overridden = load_config(tmp_path / "mine.yaml", ["ridge=0.5", "model_kwargs.num_maps=4"])
    assert overridden.ridge == 0.5 and overridden.model_kwargs["num_maps"] == 4


def test_a_chain_resolves_paths_relative_to_the_file_that_names_them(tmp_path):
    (tmp_path / "base").mkdir()
    (tmp_path / "base" / "trunk.yaml").write_text("model: chelm\nmodel_kwargs: {trunk: weights/t.pt}\nframes: 7\n")
    (tmp_path / "middle.yaml").write_text("extends: base/trunk.yaml\nseed: 3\n")
    (tmp_path / "top.yaml").write_text("extends: middle\nframes: 9\n")  # NAME.yaml beside the file
    cfg = load_config(tmp_path / "top.yaml")
    assert cfg.model_kwargs["trunk"] == str(tmp_path.resolve() / "base" / "weights" / "t.pt")
    assert (cfg.seed, cfg.frames, cfg.model) == (3, 9, "chelm")


def test_a_shipped_variant_is_its_base_with_its_changes():
    variant, base = load_config(recipe_path("maze_unseen11_helm")), load_config(recipe_path("maze_helm"))
    changed = {k for k, v in variant.to_dict().items() if v != base.to_dict()[k]}
    assert changed == {"env_kwargs", "tags", "frames", "eval_interval", "image_size"}
    assert "extends" not in (RECIPES / "maze_helm.yaml").read_text()


@pytest.mark.parametrize("files,message", [
    ({"a.yaml": "extends: b\n", "b.yaml": "extends: a.yaml\n"}, "config files extend each other in a cycle"),
    ({"a.yaml": "extends: nope/base.yaml\n"}, "names 'nope/base.yaml', but"),
    ({"a.yaml": "extends: maze_hlem\n"}, "unknown recipe 'maze_hlem'; known recipes:"),
    ({"a.yaml": "extends: [maze_helm]\n"}, "must name a config file or recipe, got ['maze_helm']"),
    ({"a.yaml": "extends: maze_helm\nfrmaes: 3\n"}, "unknown config key 'frmaes'"),
])
def test_bad_extends_is_one_line_exit_2(files, message, tmp_path, capsys):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    with pytest.raises(ConfigError, match="."):
        load_config(tmp_path / "a.yaml")
    assert main(["train", "--config", str(tmp_path / "a.yaml"), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not (tmp_path / "run").exists()
