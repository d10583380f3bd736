"""YAML for config files and ``--set`` values: safe types only, no aliases, bounded size and depth.

``yaml.safe_load`` builds only plain Python types, but it expands aliases: a few hundred bytes of
nested ``*alias`` references (a "billion laughs" document) take minutes and gigabytes to load.
Configs never need aliases, so :func:`load_yaml` refuses them, together with documents over
:data:`MAX_BYTES` or nested deeper than :data:`MAX_DEPTH`.

Examples:
    >>> load_yaml("ridge: 1e-2\\nmodel_kwargs: {num_features: 64}")
    {'ridge': '1e-2', 'model_kwargs': {'num_features': 64}}
    >>> try:
    ...     load_yaml("a: &x [1]\\nb: *x")
    ... except yaml.YAMLError as err:
    ...     print(err.problem)
    YAML aliases (*x) are not allowed
"""

from __future__ import annotations

from typing import Any

import yaml
from yaml.composer import ComposerError

MAX_BYTES = 1 << 20
"""Largest YAML document accepted (a config is a few hundred bytes)."""

MAX_DEPTH = 32
"""Deepest nesting of mappings and lists accepted."""


class _LimitedLoader(yaml.SafeLoader):
    """PyYAML's pure-Python SafeLoader, refusing aliases and deep nesting while it composes."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise ComposerError(None, None, f"YAML aliases (*{event.anchor}) are not allowed", event.start_mark)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise ComposerError(None, None, f"YAML nested deeper than {MAX_DEPTH} levels", self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def load_yaml(text: str) -> Any:
    """Parses one YAML document into plain Python values.

    Args:
        text: the document.

    Returns:
        The parsed value (None for an empty document).

    Raises:
        yaml.YAMLError: for invalid YAML, aliases, nesting deeper than :data:`MAX_DEPTH`, or a
            document longer than :data:`MAX_BYTES`.
    """
    if len(text.encode("utf-8", "surrogatepass")) > MAX_BYTES:
        raise yaml.YAMLError(f"YAML document longer than {MAX_BYTES} bytes")
    loader = _LimitedLoader(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()
