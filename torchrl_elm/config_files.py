"""Reading a config file: safe bounded YAML, ``extends`` chains, paths relative to the file.

A config file may start from another one: ``extends: maze_helm`` (a file ``maze_helm.yaml``
beside it, else the shipped recipe of that name) or ``extends: ../base.yaml`` (a path relative
to the file). The file's keys then replace the base's — whole values: a mapping such as
``env_kwargs`` or ``model_kwargs`` given in the file replaces the base's, it is not merged — so
a variant names exactly what it changes. A relative ``model_kwargs.trunk`` is relative to the
file that names it (a shipped recipe finds its shipped trunk wherever the package is installed).

Examples:
    >>> from torchrl_elm.recipes import recipe_path
    >>> data = read_config_file(recipe_path("maze_unseen7_helm"))
    >>> data["model"], data["env_kwargs"], "extends" in data
    ('helm', {'new_maze_each_episode': True}, False)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from torchrl_elm.errors import ConfigError
from torchrl_elm.safe_yaml import MAX_BYTES, load_yaml

MAX_CHAIN = 8
"""The longest ``extends`` chain (a longer one is almost certainly a mistake)."""


def read_config_file(path: str | Path) -> dict[str, Any]:
    """The settings ``path`` holds, its ``extends`` chain applied, its relative paths resolved.

    Raises:
        ConfigError: a missing, unreadable, oversized, non-UTF-8 or invalid YAML file, one that
            is not a mapping, an ``extends`` that names nothing, or a cycle of ``extends``.
    """
    return _read(Path(path), chain=())


def _read(file: Path, chain: tuple[Path, ...]) -> dict[str, Any]:
    if not file.is_file():
        raise ConfigError(f"config file not found: {str(file)!r}")
    if file.resolve() in chain:
        names = " -> ".join(str(p) for p in (*chain, file.resolve()))
        raise ConfigError(f"config files extend each other in a cycle: {names}")
    if len(chain) >= MAX_CHAIN:
        raise ConfigError(f"config file {str(file)!r} extends a chain longer than {MAX_CHAIN} files")
    data = _read_yaml_file(file) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"config file {str(file)!r} must hold a mapping, got {type(data).__name__}")
    data = _paths_relative_to(file.parent, data)
    base = data.pop("extends", None)
    if base is None:
        return data
    if not isinstance(base, str) or not base:
        raise ConfigError(f"extends in {str(file)!r} must name a config file or recipe, got {base!r}")
    return {**_read(_base_file(file, base), chain=(*chain, file.resolve())), **data}


def _base_file(file: Path, name: str) -> Path:
    """What ``extends: name`` in ``file`` names: a path relative to it, ``NAME.yaml`` beside it, or a recipe."""
    if "/" in name or name.endswith((".yaml", ".yml")):
        base = file.parent / name
        if not base.is_file():
            raise ConfigError(f"extends in {str(file)!r} names {name!r}, but {str(base)!r} is not a file")
        return base
    beside = file.parent / f"{name}.yaml"
    if beside.is_file():
        return beside
    from torchrl_elm.recipes import recipe_path  # here: the recipes module reads configs too

    return recipe_path(name)


def _paths_relative_to(folder: Path, data: dict[str, Any]) -> dict[str, Any]:
    """``data`` with a relative ``model_kwargs.trunk`` resolved against ``folder``."""
    kwargs = data.get("model_kwargs")
    trunk = kwargs.get("trunk") if isinstance(kwargs, dict) else None
    if not isinstance(trunk, str) or Path(trunk).is_absolute():
        return data
    return {**data, "model_kwargs": {**kwargs, "trunk": str(folder.resolve() / trunk)}}


def yaml_problem(err: yaml.YAMLError) -> str:
    """A YAML error as one line: what is wrong and where."""
    problem = getattr(err, "problem", None) or str(err)
    mark = getattr(err, "problem_mark", None)
    return f"{problem} (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else problem


def _read_yaml_file(file: Path) -> Any:
    """The YAML in ``file``, or a ConfigError saying why it cannot be read."""
    try:
        if file.stat().st_size > MAX_BYTES:
            raise ConfigError(f"config file {str(file)!r} is larger than {MAX_BYTES} bytes")
        text = file.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(f"config file {str(file)!r} is not UTF-8 text") from err
    except OSError as err:
        raise ConfigError(f"cannot read config file {str(file)!r}: {err.strerror}") from err
    try:
        return load_yaml(text)
    except yaml.YAMLError as err:
        raise ConfigError(f"config file {str(file)!r} is not valid YAML: {yaml_problem(err)}") from err
