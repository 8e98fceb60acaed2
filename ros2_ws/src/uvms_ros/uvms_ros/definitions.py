"""Publishers whose message definition is not the reader's: named once each, with the current form.

Two builds of a message package with different fields share a type name, so
DDS matches them, but the reader cannot decode what the other side sends
(the bytes do not fit its fields) and the messages vanish without a trace.
The graph tells them apart: each endpoint carries the type hash of its
definition (``RIHS01_...``, the hash of the fields). :class:`DefinitionWatch`
compares, once per ``period``, the hash of every publisher on a topic with
the hash of the node's own subscription there and reports each publisher
with another definition once, naming the definition this suite expects.
The graph learns a publisher's node name after its endpoint, so a report
waits up to :data:`NAME_WAIT_CHECKS` checks for the name.
"""

from __future__ import annotations

from typing import Callable

from rclpy.node import Node

CHECK_PERIOD = 1.0   # s between graph checks
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"   # the graph's name of an endpoint whose node is not yet known
NAME_WAIT_CHECKS = 3                   # checks a publisher's node name may stay unknown before it is reported so


class DefinitionWatch:
    """Report publishers on ``topic`` whose type hash differs from ``node``'s subscription on it."""

    def __init__(self, node: Node, topic: str, expected: str, report: Callable[[str], None],
                 period: float = CHECK_PERIOD) -> None:
        self._node = node
        self._topic = node.resolve_topic_name(topic)
        self._expected = expected
        self._report = report
        self._reported: set[tuple[int, ...]] = set()
        self._nameless: dict[tuple[int, ...], int] = {}   # gid → checks that found its node name unknown
        node.create_timer(period, self.check)

    def _own_hashes(self) -> set[str]:
        name, namespace = self._node.get_name(), self._node.get_namespace()
        return {str(info.topic_type_hash) for info in self._node.get_subscriptions_info_by_topic(self._topic)
                if info.node_name == name and info.node_namespace == namespace}

    def check(self) -> None:
        """Report every not yet reported publisher with another definition (a no-op while none)."""
        own = self._own_hashes()
        if not own:
            return
        for info in self._node.get_publishers_info_by_topic(self._topic):
            gid = tuple(info.endpoint_gid)
            if str(info.topic_type_hash) in own or gid in self._reported:
                continue
            if info.node_name == UNKNOWN_NODE and self._nameless.get(gid, 0) < NAME_WAIT_CHECKS:
                self._nameless[gid] = self._nameless.get(gid, 0) + 1
                continue
            self._reported.add(gid)
            publisher = f"{info.node_namespace.rstrip('/')}/{info.node_name}"
            self._report(f"{self._topic}: publisher {publisher} sends another definition of {info.topic_type} "
                         f"(type hash {info.topic_type_hash}); its messages cannot be read. This suite expects "
                         f"{self._expected}: rebuild the publisher against the current uvms_msgs")
