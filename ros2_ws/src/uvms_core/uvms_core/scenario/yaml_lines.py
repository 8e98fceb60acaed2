"""Scenario YAML read safely, with duplicate keys refused, the document's expanded size and depth
bounded (:data:`~.limits.MAX_YAML_NODES`, :data:`~.limits.MAX_YAML_DEPTH`), and every key path's
line recorded."""

from __future__ import annotations

from typing import Any

import yaml

from .errors import KeyPath
from .limits import MAX_YAML_DEPTH, MAX_YAML_NODES


class YamlLimitError(yaml.MarkedYAMLError):
    """A YAML document beyond :data:`~.limits.MAX_YAML_NODES` nodes or :data:`~.limits.MAX_YAML_DEPTH` levels."""


class _UniqueKeyLoader(yaml.SafeLoader):
    """Safe YAML loader that refuses duplicate mapping keys (PyYAML keeps the last silently) and
    documents that expand beyond the node and depth limits.

    Composing counts every node's expanded size: 1 plus its children's, where an
    alias counts its anchor's whole subtree again each time it is used, which is
    what construction, the line index and validation then walk. The count stops
    at the first node past :data:`~.limits.MAX_YAML_NODES`, while the tree is
    still the size of the text (aliases share their anchor's node), so an alias
    bomb costs no more than its own bytes. A recursive alias is refused.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._sizes: dict[int, int] = {}  # id of a composed node → its expanded node count
        self._depth = 0

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            anchored = self.anchors.get(event.anchor)
            if anchored is not None and id(anchored) not in self._sizes:
                raise YamlLimitError(None, None, f"alias *{event.anchor} refers to a node that contains it "
                                     "(recursive)", event.start_mark)
            return super().compose_node(parent, index)
        self._depth += 1
        if self._depth > MAX_YAML_DEPTH:
            raise YamlLimitError(None, None, f"nested deeper than {MAX_YAML_DEPTH} levels (MAX_YAML_DEPTH)",
                                 self.peek_event().start_mark)
        node = super().compose_node(parent, index)
        self._depth -= 1
        if isinstance(node, yaml.MappingNode):
            size = 1 + sum(self._sizes[id(key)] + self._sizes[id(value)] for key, value in node.value)
        elif isinstance(node, yaml.SequenceNode):
            size = 1 + sum(self._sizes[id(item)] for item in node.value)
        else:
            size = 1
        if size > MAX_YAML_NODES:
            raise YamlLimitError(None, None, f"the document expands to more than {MAX_YAML_NODES} YAML nodes "
                                 "(MAX_YAML_NODES; an alias counts its anchor's nodes each time it is used)",
                                 node.start_mark)
        self._sizes[id(node)] = size
        return node


def load_bounded(text: str) -> tuple[Any, yaml.Node | None]:
    """``(data, node)``: the document of ``text`` constructed from its composed tree, composed once
    within the limits (:class:`_UniqueKeyLoader`); ``yaml.YAMLError`` when it is not valid YAML."""
    loader = _UniqueKeyLoader(text)
    try:
        node = loader.get_single_node()
        return (None if node is None else loader.construct_document(node)), node
    finally:
        loader.dispose()


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (first at line {seen[key]})", key_node.start_mark
            )
        seen[key] = key_node.start_mark.line + 1
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _line_index(node: yaml.Node, path: KeyPath = (), index: dict[KeyPath, int] | None = None) -> dict[KeyPath, int]:
    """Map every key path of a composed YAML tree to its 1-based line."""
    index = {} if index is None else index
    index[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            child = (*path, key_node.value)
            _line_index(value_node, child, index)
            index[child] = key_node.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _line_index(item, (*path, i), index)
    return index
