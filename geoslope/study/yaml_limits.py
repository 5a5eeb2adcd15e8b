"""YAML with its aliases limited: an alias bomb or a self-referencing anchor is refused
while composing, before anything expands it."""

from __future__ import annotations

from typing import Any

import yaml

__all__ = ["LimitedLoader", "YAMLLimitError", "MAX_NODES", "MAX_DEPTH", "safe_load",
           "compose"]

MAX_NODES = 100_000
"""Nodes a study may hold with every alias expanded (a large study holds a few thousand)."""
MAX_DEPTH = 64
"""Nesting depth of mappings and lists a study may have (a study nests fewer than 10)."""


class YAMLLimitError(yaml.composer.ComposerError):
    """The YAML expands past `MAX_NODES` nodes or `MAX_DEPTH` levels, or an anchor refers
    to itself; ``problem`` says which, ``problem_mark`` where."""


class LimitedLoader(yaml.SafeLoader):
    """`yaml.SafeLoader` that counts the nodes of the document with each alias expanded
    (the size of the anchored node, once per reference) and the nesting depth as it
    composes, and refuses an alias to an anchor still being composed."""

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._expanded = 0
        self._depth = 0
        self._open: set[str] = set()
        self._sizes: dict[int, int] = {}

    def _size(self, node: yaml.Node) -> int:
        """Nodes in `node` with its aliases expanded (memoised: shared nodes once)."""
        if id(node) not in self._sizes:
            kids = node.value if isinstance(node, yaml.SequenceNode) else \
                [n for pair in node.value for n in pair] if isinstance(node, yaml.MappingNode) \
                else []
            self._sizes[id(node)] = 1 + sum(self._size(k) for k in kids)
        return self._sizes[id(node)]

    def _count(self, n: int, mark) -> None:
        self._expanded += n
        if self._expanded > MAX_NODES:
            raise YAMLLimitError(None, None, "the aliases expand the YAML to more than "
                                 f"{MAX_NODES:,} nodes (an alias bomb?); write the values "
                                 "out", mark)

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            if event.anchor in self._open:
                raise YAMLLimitError(None, None, f"the alias *{event.anchor} refers to its own "
                                     f"anchor &{event.anchor} (a recursive structure)",
                                     event.start_mark)
            node = super().compose_node(parent, index)
            self._count(self._size(node), event.start_mark)
            return node
        anchor = getattr(event, "anchor", None)
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise YAMLLimitError(None, None, f"nested more than {MAX_DEPTH} levels deep",
                                 event.start_mark)
        if anchor:
            self._open.add(anchor)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
            self._open.discard(anchor)
        self._count(1, event.start_mark)
        return node


def safe_load(text: str) -> Any:
    """`yaml.safe_load` within the limits (`YAMLLimitError`)."""
    return yaml.load(text, Loader=LimitedLoader)  # noqa: S506 - a SafeLoader


def compose(text: str) -> yaml.Node | None:
    """`yaml.compose` within the limits (`YAMLLimitError`)."""
    return yaml.compose(text, Loader=LimitedLoader)
