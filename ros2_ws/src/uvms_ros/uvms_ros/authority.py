"""Owned subscriptions: a reader takes a suite topic only from its owner (:mod:`uvms_core.authority`).

Every owned topic has a parameter ``<topic>_owner`` on each node reading it
(``joint_states_owner``, ``task_reference_owner``, ...): the owner's node
name, resolved in the reader's own namespace (``/ns/name`` as given), or
several, comma-separated; the defaults are the suite's nodes
(:data:`DEFAULT_OWNERS`). A relay that republishes an owned topic under its
own node name (a fault injector) must be named as the owner of the reader it
feeds.

:class:`OwnedSubscription` is a subscription whose callback gets only what
:class:`~uvms_core.authority.TopicAuthority` accepts. Per message it asks
``get_publisher_count()`` (a counter in rmw, cheap) and looks the topic's
publishers up in the graph (``get_publishers_info_by_topic``: node name,
namespace, endpoint GID) only when that count changed; the writer's
``publication_sequence_number`` (``MessageInfo``) catches a message of a
writer swapped in between two looks. Messages of a publisher whose node is
not known yet wait (at most :data:`PENDING_LIMIT`, polled every
:data:`POLL_PERIOD` s of wall time) and are delivered in order once it is the
owner's. A second publisher on the topic is an ERROR on ``/diagnostics``
(:data:`FOREIGN_PUBLISHER`, values ``topic``, ``publisher``, ``gid``), once per
publisher; while it is there every message on the topic is discarded (none
can be told apart from the stranger's), so the node holds: the sim does not
step, guidance does not solve (in realtime its staleness holds follow), the
mission does not answer, the bridge forwards nothing. DDS without its security plugins (the PyPI
wheels) authenticates nobody: a stranger can take the owner's node name.
This guards against mistakes and stray publishers, it is not a security
boundary.
"""

from __future__ import annotations

import inspect
import time
from collections import deque
from typing import Any, Callable

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.timer import Timer

from uvms_core.authority import SUCCESSION, Publisher, TopicAuthority, Verdict, resolve_owners
from uvms_ros import topics
from uvms_ros.node_support import DiagnosticsReporter
from uvms_ros.parameters import NodeConfigurationError, declare

FOREIGN_PUBLISHER = "foreign publisher"  # how the ERROR status of a second publisher starts
# The suite's owner of each topic: node names, comma-separated alternatives (the joint states come from
# the sim, or from the bridge on a real vehicle).
DEFAULT_OWNERS = {
    topics.JOINT_STATES: "uvms_sim,uvms_bridge",
    topics.TASK_REFERENCE: "uvms_mission",
    topics.ACTIVE_CHAIN: "uvms_mission",
    topics.OPERATING_STATE: "uvms_mission",
    topics.REFERENCE_JOINT_STATES: "uvms_guidance",
}
PENDING_LIMIT = topics.STREAM_DEPTH  # messages kept while their publisher's node is not known
POLL_PERIOD = 0.02  # s of wall time between graph looks while a publisher is not identified
# rmw's placeholders for an endpoint whose node is not known (yet)
_UNKNOWN_NAMES = ("_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_")


def owner_parameter(topic: str) -> str:
    """The parameter naming the owner of suite topic ``topic`` (``uvms/joint_states`` -> ``joint_states_owner``)."""
    return topic.rsplit("/", 1)[-1] + "_owner"


def declare_owner(node: Node, topic: str) -> frozenset[str]:
    """Declare ``<topic>_owner`` on ``node`` and return the owners' fully qualified names."""
    value = declare(node, owner_parameter(topic), DEFAULT_OWNERS[topic], f"node(s) whose {topic} this node takes: "
                    "a name in this node's namespace, or /ns/name; comma-separated alternatives")
    try:
        return resolve_owners(str(value), node.get_namespace())
    except ValueError as error:
        raise NodeConfigurationError(f"{owner_parameter(topic)}: {error}") from None


def graph_publishers(node: Node, topic: str) -> list[Publisher]:
    """The publishers of the fully qualified ``topic`` in ``node``'s graph."""
    found = []
    for info in node.get_publishers_info_by_topic(topic):
        known = info.node_name not in _UNKNOWN_NAMES and info.node_namespace not in _UNKNOWN_NAMES
        name = (info.node_namespace.rstrip("/") + "/" + info.node_name) if known else None
        found.append(Publisher(bytes(info.endpoint_gid).hex(), name))
    return found


def with_message_info(callback: Callable[[Any, Any], None]) -> Callable[..., None]:
    """``callback(msg, info)`` as a subscription callback for either of rclpy's executors.

    rclpy gives a callback ``MessageInfo`` when its signature takes two
    arguments; its ``SingleThreadedExecutor`` then calls ``callback(msg, info)``,
    while Jazzy's ``EventsExecutor`` calls it with the pair as one argument,
    ``callback((msg, info))``. The wrapper takes both forms and declares the
    two-argument signature rclpy looks for.
    """
    def deliver(*args: Any) -> None:
        msg, info = args if len(args) == 2 else args[0]
        callback(msg, info)

    deliver.__signature__ = inspect.signature(callback)  # type: ignore[attr-defined]
    return deliver


class OwnedSubscription:
    """A subscription of ``node`` on the owned suite topic ``topic`` whose ``callback`` gets the owner's messages only.

    ``owners`` defaults to the node's ``<topic>_owner`` parameter (:func:`declare_owner`). With ``raw``
    the callback gets the serialised message (``bytes``), as a raw rclpy subscription does.
    """

    def __init__(self, node: Node, diagnostics: DiagnosticsReporter, msg_type: Any, topic: str,
                 callback: Callable[[Any], None], qos: QoSProfile, owners: frozenset[str] | None = None,
                 raw: bool = False) -> None:
        self._node = node
        self._diagnostics = diagnostics
        self._callback = callback
        owners = declare_owner(node, topic) if owners is None else owners
        self._subscribe = lambda: node.create_subscription(msg_type, topic, with_message_info(self._on_message), qos,
                                                           raw=raw)
        # A transient_local reader is created again after a second publisher left, so that the owner's kept
        # samples (a latched chain it switched to meanwhile) are delivered again.
        self._kept = qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
        self._held_since_subscribed = False
        self.subscription = self._subscribe()
        self.topic = self.subscription.topic_name
        # Succession (a restarted owner beside its dead predecessor) is judged on streams only.
        self.authority = TopicAuthority(self.topic, owners, succession=None if self._kept else SUCCESSION)
        self._pending: deque[tuple[Any, int]] = deque()
        self._overflow_reported = False
        self._poll: Timer | None = None  # exists only while messages wait or the topic is watched

    def _watch(self) -> None:
        """Poll the graph while messages wait or the policy asks to (:attr:`TopicAuthority.watched`).

        The timer is created and destroyed as needed, not cancelled: a cancelled timer still costs
        rclpy's executors a wake-up now and then. Wall time: under use_sim_time a node timer would
        wait for /clock, which may wait for these messages.
        """
        if self._pending or self.authority.watched:
            if self._poll is None:
                self._poll = self._node.create_timer(POLL_PERIOD, self._poll_graph,
                                                     clock=Clock(clock_type=ClockType.STEADY_TIME))
        elif self._poll is not None:
            self._node.destroy_timer(self._poll)
            self._poll = None

    def _look(self) -> None:
        """Read the topic's publishers from the graph, report the new second publishers, settle what waits."""
        blocked = self.authority.blocked
        self.authority.observe(graph_publishers(self._node, self.topic), time.monotonic())
        self._report()
        if blocked and not self.authority.blocked and self._kept and self._held_since_subscribed:
            self._node.destroy_subscription(self.subscription)
            self.subscription = self._subscribe()
            self.authority.restart_sequence()
            self._held_since_subscribed = False
        if self._pending and (self.authority.clear or self.authority.blocked):
            pending, self._pending = self._pending, deque()
            self._overflow_reported = False
            now = time.monotonic()
            for msg, sequence in pending:  # in order; all dropped when a second publisher is there
                if self.authority.verdict(sequence, now) is Verdict.ACCEPT:
                    self._callback(msg)
            self._report()
        self._watch()

    def _report(self) -> None:
        for foreign in self.authority.reports():
            if foreign.successor:
                self._diagnostics.report(
                    DiagnosticsReporter.WARN, f"successor on {foreign.topic}: {foreign.publisher} ({foreign.reason})",
                    {"topic": foreign.topic, "publisher": foreign.publisher, "gid": foreign.gid})
                continue
            self._diagnostics.report(
                DiagnosticsReporter.ERROR, f"{FOREIGN_PUBLISHER} on {foreign.topic}: {foreign.publisher} "
                f"({foreign.reason}); nothing on the topic is taken while it is there",
                {"topic": foreign.topic, "publisher": foreign.publisher, "gid": foreign.gid})

    def _on_message(self, msg: Any, info: Any) -> None:
        if self.subscription.get_publisher_count() != self.authority.publisher_count:
            self._look()
        sequence = int(info["publication_sequence_number"])
        if self._pending:  # behind the messages that wait, in order
            self._keep(msg, sequence)
            return
        verdict = self.authority.verdict(sequence, time.monotonic())
        if verdict is Verdict.ACCEPT:
            self._callback(msg)
            return
        if verdict is Verdict.PEND:
            self._keep(msg, sequence)
        else:
            self._held_since_subscribed = True
            self._report()  # a sequence that went backwards is reported once
        self._watch()

    def _keep(self, msg: Any, sequence: int) -> None:
        if len(self._pending) >= PENDING_LIMIT:
            self._pending.popleft()
            if not self._overflow_reported:
                self._overflow_reported = True
                self._diagnostics.report(DiagnosticsReporter.WARN, f"more than {PENDING_LIMIT} messages on "
                                         f"{self.topic} wait for their publisher to be named: the oldest dropped")
        self._pending.append((msg, sequence))

    def _poll_graph(self) -> None:
        """While messages wait for their publisher to be named, or the topic is watched: look again."""
        self._look()
