"""What a benchmark runs: recipes resolved from names or a task × models, seeds, run order.

A recipe is ``<configs>/<name>.yaml`` (the shipped recipes by default), a ``TrainConfig`` file
named ``<task>_<model>``. The plan runs every recipe for every seed, **interleaved**: seed 0 of
every recipe, then seed 1, … so that a model and its baseline see the same machine load.

Examples:
    >>> parse_seeds("0-2,7")
    [0, 1, 2, 7]
    >>> split_name("rock_paper_scissors_lrf", "lrf")
    'rock_paper_scissors'
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from torchrl_elm.config import ConfigError
from torchrl_elm.config_files import read_config_file
from torchrl_elm.recipes import RECIPES

DEFAULT_CONFIGS = RECIPES
"""Where recipe names resolve: the recipes shipped in the package (:mod:`torchrl_elm.recipes`)."""

_SEED_ITEM = re.compile(r"^(\d+)(?:-(\d+))?$")


@dataclass(frozen=True)
class Recipe:
    """One recipe of a benchmark.

    Args:
        name: the file stem, ``<task>_<model>``.
        config: the YAML file.
        task: the name without its ``_<model>`` suffix (the whole name when it has none).
        model: the config's ``model`` field.
        trunk: ``model_kwargs.trunk`` when it names a weights file or a DQN run (CH-ELM), else
            None; relative to the recipe's folder, as ``load_config`` reads it.
    """

    name: str
    config: Path
    task: str
    model: str
    trunk: str | None = None


def parse_seeds(spec: str) -> list[int]:
    """Seeds from ``"0-4"``, ``"0,3,5"`` or ``"0-2,7"`` (ranges inclusive), in the order given.

    Raises:
        ConfigError: for anything else, a reversed range or a repeated seed, naming ``spec``.

    Examples:
        >>> parse_seeds("3")
        [3]
    """
    seeds: list[int] = []
    for item in spec.split(","):
        match = _SEED_ITEM.match(item.strip())
        if match is None:
            raise ConfigError(f"--seeds must be like 0-4 or 0,2,5 (non-negative integers), got {spec!r}")
        low = int(match.group(1))
        high = int(match.group(2)) if match.group(2) is not None else low
        if high < low:
            raise ConfigError(f"--seeds range {item.strip()!r} runs backwards in {spec!r}: write {high}-{low}")
        seeds += range(low, high + 1)
    repeated = sorted({s for s in seeds if seeds.count(s) > 1})
    if repeated:
        raise ConfigError(f"--seeds {spec!r} repeats seed(s) {repeated}")
    return seeds


def split_name(name: str, model: str) -> str:
    """The task part of a recipe name ``<task>_<model>`` (the whole name without that suffix)."""
    suffix = f"_{model}"
    return name[: -len(suffix)] if name.endswith(suffix) and len(name) > len(suffix) else name


def available(configs: Path) -> list[str]:
    """The recipe names in ``configs``, sorted."""
    return sorted(p.stem for p in Path(configs).glob("*.yaml"))


def load_recipe(name: str, configs: Path = DEFAULT_CONFIGS) -> Recipe:
    """The recipe ``configs/<name>.yaml``.

    Raises:
        ConfigError: when there is no such file (listing the recipes there), or it is not a
            mapping with a ``model``.
    """
    path = Path(configs) / f"{name}.yaml"
    if not path.is_file():
        raise ConfigError(f"unknown recipe {name!r}: no {path}; recipes there: {', '.join(available(configs)) or 'none'}")
    data = read_config_file(path)  # its extends chain applied, a relative trunk resolved
    if not isinstance(data.get("model"), str):
        raise ConfigError(f"recipe {str(path)!r} must be a mapping with a model: field")
    trunk = (data.get("model_kwargs") or {}).get("trunk")
    model = data["model"]
    return Recipe(name, path, split_name(name, model), model, trunk if isinstance(trunk, str) else None)


def task_recipes(task: str, models: Sequence[str], configs: Path = DEFAULT_CONFIGS) -> list[Recipe]:
    """The recipes ``<task>_<model>`` for every model.

    Raises:
        ConfigError: naming an unknown task (no ``<task>_*`` recipe), a model that no recipe
            uses, or a missing ``<task>_<model>``, with what exists.

    Examples:
        >>> [r.name for r in task_recipes("maze", ["elm", "helm"])]  # doctest: +SKIP
        ['maze_elm', 'maze_helm']
    """
    names = available(configs)
    of_task = [n for n in names if n.rsplit("_", 1)[0] == task]
    if not of_task:
        tasks = sorted({n.rsplit("_", 1)[0] for n in names})
        raise ConfigError(f"unknown task {task!r}: no {task}_*.yaml in {configs}; tasks: {', '.join(tasks)}")
    recipes = []
    for model in models:
        if not any(n.endswith(f"_{model}") for n in names):
            known = sorted({n.rsplit("_", 1)[-1] for n in names})
            raise ConfigError(f"unknown model {model!r}: no *_{model}.yaml in {configs}; models: {', '.join(known)}")
        if f"{task}_{model}" not in names:
            raise ConfigError(f"no recipe {task}_{model}.yaml in {configs}; recipes of {task}: {', '.join(of_task)}")
        recipes.append(load_recipe(f"{task}_{model}", configs))
    return recipes


def parse_list(spec: str, what: str) -> list[str]:
    """A comma-separated list (``"elm,helm"``) without empty or repeated items.

    Raises:
        ConfigError: naming ``spec`` and ``what`` it lists.

    Examples:
        >>> parse_list("elm, dqn", "--models")
        ['elm', 'dqn']
    """
    items = [s.strip() for s in spec.split(",")]
    if not all(items):
        raise ConfigError(f"{what} must be comma-separated names, got {spec!r}")
    if len(set(items)) != len(items):
        raise ConfigError(f"{what} {spec!r} names an item twice")
    return items


def interleave(recipes: Sequence[Recipe], seeds: Sequence[int]) -> list[tuple[Recipe, int]]:
    """Every (recipe, seed), seed-major: seed 0 of every recipe, then seed 1, …

    Examples:
        >>> a, b = Recipe("t_a", Path("a"), "t", "a"), Recipe("t_b", Path("b"), "t", "b")
        >>> [(r.model, s) for r, s in interleave([a, b], [0, 1])]
        [('a', 0), ('b', 0), ('a', 1), ('b', 1)]
    """
    return [(recipe, seed) for seed in seeds for recipe in recipes]
