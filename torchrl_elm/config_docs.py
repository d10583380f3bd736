"""The documentation of every :class:`~torchrl_elm.config.TrainConfig` field, read from its source.

Each field of ``TrainConfig`` is followed by a ``\"\"\"docstring\"\"\"`` (the CleanRL style: one line
per field). Python keeps no such strings at run time, so :func:`field_docs` reads them from the
class's source with :mod:`ast`; :func:`fields_help` formats them, with each field's type and
default, for ``torchrl-elm train --help``.

Examples:
    >>> field_docs()["seed"]
    "Seed of the env, the encoder's random weights and exploration."
    >>> print(fields_help().splitlines()[1])
      env: str = 'torchrl_elm/Maze-v0'
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import itertools
import textwrap
from typing import Any, Literal, get_args, get_origin, get_type_hints

from torchrl_elm.config import TrainConfig


def field_docs(cls: type = TrainConfig) -> dict[str, str]:
    """``{field name: its docstring, whitespace collapsed}`` of a dataclass documented field by field."""
    (node,) = ast.parse(textwrap.dedent(inspect.getsource(cls))).body
    docs: dict[str, str] = {}
    for stmt, following in itertools.pairwise(node.body):
        if (isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name)
                and isinstance(following, ast.Expr) and isinstance(following.value, ast.Constant)
                and isinstance(following.value.value, str)):
            docs[stmt.target.id] = " ".join(following.value.value.split())
    return docs


def _default(f: dataclasses.Field) -> Any:
    return f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default


def _type_name(f: dataclasses.Field, hint: Any) -> str:
    if get_origin(hint) is Literal:  # the choices, not the alias's name
        return " | ".join(repr(choice) for choice in get_args(hint))
    return str(f.type)


def fields_help(width: int = 96) -> str:
    """Every ``TrainConfig`` field as ``name: type = default`` and its wrapped docstring.

    Args:
        width: the line width the docstrings are wrapped to.
    """
    docs, hints = field_docs(), get_type_hints(TrainConfig)
    lines = ["config fields (set any with --set KEY=VALUE or in a --config YAML file):"]
    for f in dataclasses.fields(TrainConfig):
        lines.append(f"  {f.name}: {_type_name(f, hints[f.name])} = {_default(f)!r}")
        lines += textwrap.wrap(docs.get(f.name, "").replace("``", ""), width, initial_indent=" " * 6,
                               subsequent_indent=" " * 6, break_on_hyphens=False)
    return "\n".join(lines)
