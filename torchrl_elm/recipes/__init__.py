"""The recipes shipped with the package: tuned ``TrainConfig`` files, found by name.

A recipe is ``torchrl_elm/recipes/<task>_<model>.yaml``. Names resolve wherever the package is
installed (``torchrl-elm train --config maze_helm``, ``Agent("maze_helm")``), and
``torchrl-elm recipes`` lists them. A recipe scored on its env at the env's own default settings
(no ``env_kwargs``, or training-only ones that ``eval_env_kwargs`` sets back to the defaults for
its evaluations) is **the recipe of its (env, model) pair**: ``torchrl-elm train --env E --model M``
without ``--config`` trains it (:func:`default_recipe`). Recipes that make their env easier
(sorting by colour, fixed targets) must be asked for by name.

Each recipe belongs to a **tier** (:attr:`RecipeInfo.tier`): ``"default"`` (the env at its own
settings), ``"hard"`` (tagged ``hard``: unseen mazes, 3 links, depth 20, 6 classes, a patterned
opponent) or ``"easy"`` (an easier variant). ``torchrl-elm recipes --tier hard`` lists a tier and
``torchrl-elm bench --tier hard`` runs it.

Relative paths inside a config file (``model_kwargs.trunk``) are relative to that file, so the
CH-ELM recipes find the digits-pretrained trunk shipped in ``trunks/``.

Examples:
    >>> recipe_path("maze_helm").name
    'maze_helm.yaml'
    >>> default_recipe("torchrl_elm/Maze-v0", "helm")
    'maze_helm'
    >>> default_recipe("torchrl_elm/Maze-v0", "chelm") is None  # the bare defaults learn it
    True
    >>> default_recipe("torchrl_elm/TargetReach-v0", "lrf")  # any target; target_reach_lrf fixes 4
    'target_reach_any_lrf'
    >>> default_recipe("torchrl_elm/TargetReach-v0", "kpelm")  # any target, the env's default
    'target_reach_any_kpelm'
    >>> default_recipe("torchrl_elm/ObjectSorting-v0", "lrf")  # by shape, the env's default
    'object_sorting_shape_lrf'
    >>> [r.name for r in recipes() if r.tier == "hard" and r.model == "dqn"][:2]
    ['maze_unseen11_dqn', 'maze_unseen7_dqn']
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

from torchrl_elm.config_files import read_config_file
from torchrl_elm.env_specs import at_env_defaults, scored_env_kwargs
from torchrl_elm.errors import ConfigError

RECIPES = Path(__file__).resolve().parent
"""The folder of the shipped recipes' YAML files."""

TIERS = ("easy", "default", "hard")
"""The recipes' difficulty tiers (:attr:`RecipeInfo.tier`)."""


class UnknownRecipe(ConfigError):
    """A recipe name that is not shipped (the message lists the known ones)."""


@dataclass(frozen=True)
class RecipeInfo:
    """What ``torchrl-elm recipes`` shows of one recipe.

    Args:
        name: the file stem, ``<task>_<model>``.
        env: the Gymnasium id it trains.
        model: its ``model`` field.
        env_kwargs: its difficulty knobs (empty: the env's own defaults).
        frames: its frame budget.
        tags: its ``tags`` field (``hard`` marks tier "hard").
        eval_env_kwargs: what its evaluations change of ``env_kwargs``.
    """

    name: str
    env: str
    model: str
    env_kwargs: dict[str, Any]
    frames: int | None
    tags: tuple[str, ...] = ()
    eval_env_kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def scored_env_kwargs(self) -> dict[str, Any]:
        """The env settings its evaluations score (``env_kwargs`` updated by ``eval_env_kwargs``)."""
        return scored_env_kwargs(self.env_kwargs, self.eval_env_kwargs)

    @property
    def is_default(self) -> bool:
        """Trained by ``--env ENV --model MODEL`` without ``--config``: scored on the env at its defaults."""
        return at_env_defaults(self.env, self.scored_env_kwargs)

    @property
    def tier(self) -> str:
        """``"hard"`` (tagged so), ``"default"`` (the env at its own settings) or ``"easy"``."""
        return "hard" if "hard" in self.tags else "default" if self.is_default else "easy"


def config_file(source: str | Path) -> Path:
    """The YAML file ``source`` names: a path (it has a ``/``, ends in ``.yaml``/``.yml`` or is a
    file) or a shipped recipe's name.

    Examples:
        >>> config_file("cartpole_elm") == RECIPES / "cartpole_elm.yaml"
        True
        >>> config_file("my_run.yaml")
        PosixPath('my_run.yaml')
    """
    text = str(source)
    if isinstance(source, Path) or "/" in text or text.endswith((".yaml", ".yml")) or Path(text).is_file():
        return Path(source)
    return recipe_path(text)


def recipe_path(name: str) -> Path:
    """The YAML file of the recipe ``name``.

    Raises:
        UnknownRecipe: for a name that is not shipped, listing the known ones.
    """
    path = RECIPES / f"{name}.yaml"
    if "/" in name or not path.is_file():
        raise UnknownRecipe(f"unknown recipe {name!r}; known recipes: {', '.join(r.name for r in recipes())}")
    return path


@cache
def recipes() -> tuple[RecipeInfo, ...]:
    """Every shipped recipe, by name."""
    found = []
    for path in sorted(RECIPES.glob("*.yaml")):
        data = read_config_file(path)
        found.append(RecipeInfo(path.stem, str(data.get("env", "torchrl_elm/Maze-v0")), str(data.get("model", "helm")),
                                dict(data.get("env_kwargs") or {}), data.get("frames"),
                                tuple(data.get("tags") or ()), dict(data.get("eval_env_kwargs") or {})))
    return tuple(found)


def default_recipe(env: str, model: str) -> str | None:
    """The name of the recipe that trains ``model`` on ``env`` at the env's default settings, if any."""
    matches = [r.name for r in _scored_at_env_defaults(env) if r.model == model]
    if len(matches) > 1:  # a shipped-recipe invariant, checked by the tests
        raise RuntimeError(f"recipes {matches} all claim ({env}, {model})")
    return matches[0] if matches else None


def env_default_recipes(env: str) -> list[str]:
    """The names of the recipes that train ``env`` at its default settings, one per model.

    Example:
        >>> env_default_recipes("torchrl_elm/TargetReach-v0")  # doctest: +NORMALIZE_WHITESPACE
        ['target_reach_any_chelm', 'target_reach_any_dqn', 'target_reach_any_elm',
         'target_reach_any_helm', 'target_reach_any_kpelm', 'target_reach_any_lrf']
    """
    return [r.name for r in _scored_at_env_defaults(env)]


def _scored_at_env_defaults(env: str) -> list[RecipeInfo]:
    """The tier-"default" recipes of ``env``."""
    return [r for r in recipes() if r.env == env and r.tier == "default"]
