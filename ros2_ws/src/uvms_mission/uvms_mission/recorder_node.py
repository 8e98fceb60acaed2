"""Recorder node: writes the suite's topics to a rosbag2-compatible MCAP bag.

Subscribes raw (serialised CDR, never deserialised) to every topic of the
``topics`` parameter and appends each message, stamped with the node's clock
at reception (sim time under ``use_sim_time``), to the bag folder ``output``
(see :mod:`uvms_mission.bag`). Topics whose type the suite fixes are
subscribed at start with the suite's QoS: streams transient_local, so that
samples written before this reader matched on its side are fetched from the
writers' history instead of being missed (:mod:`uvms_ros.topics`). Any
other topic (or one mapped with the ``topic_types`` parameter) is subscribed
once the graph shows a publisher, with a QoS adapted to the publishers'
offers as rosbag2 does. A publisher that appears later with an offer the
subscription cannot match (a volatile or best-effort writer on a suite
stream, a stranger's) gets a second subscription of its own, with a QoS
adapted to the unmatched offers (volatile), and a warning naming it; the first
subscription stays as it is, so none of the suite's messages is lost. The
second subscription also receives copies of what the first records: they
are dropped by their payload (:mod:`uvms_mission.copy_filter`), and its own
messages are written once
the first subscription had :data:`COPY_HOLD` s to receive them. Each
channel records the QoS its publishers offer. At Ctrl-C (SIGINT or SIGTERM) the recorder first
takes what is still on its way, until no message came for 0.5 s (at most
10 s; a second Ctrl-C stops at once), then closes the bag cleanly; a killed
recorder leaves every flushed chunk readable. A bag that cannot be written
on (a full disk, a folder turned read-only) stops the recording with one
FATAL line and exit code 1; the file reads up to its last complete chunk.
"""

from __future__ import annotations

import importlib
import time
from pathlib import Path
from typing import Callable

import rclpy.logging
from rclpy.clock import Clock, ClockType
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSCompatibility,
    QoSProfile,
    ReliabilityPolicy,
    qos_check_compatible,
)
from rclpy.subscription import Subscription
from rclpy.topic_endpoint_info import TopicEndpointInfo

from uvms_core.errors import UvmsError
from uvms_mission.bag import (
    DEFAULT_CHUNK_SIZE,
    BagError,
    BagOutputError,
    QosProfileRecord,
    UnknownMessageTypeError,
    create_bag,
    default_bag_name,
    message_definition,
)
from uvms_mission.copy_filter import CopyFilter
from uvms_ros import topics
from uvms_ros.node_support import StopRequest, run_node
from uvms_ros.parameters import POSITIVE, declare

SUITE_TOPICS = [
    topics.CLOCK,
    topics.DIAGNOSTICS,
    topics.JOINT_STATES,
    topics.TASK_REFERENCE,
    topics.REFERENCE_JOINT_STATES,
    topics.ACTIVE_CHAIN,
    topics.OPERATING_STATE,
    topics.GUIDANCE_STATUS,
    topics.ENVIRONMENT,
    topics.SCENE_MARKERS,
    topics.ROBOT_DESCRIPTION,
    topics.SERVO_TWIST,
]
# Types the suite fixes; the other suite topics are typed from the graph.
SUITE_TOPIC_TYPES = {
    topics.CLOCK: "rosgraph_msgs/msg/Clock",
    topics.DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    topics.JOINT_STATES: "sensor_msgs/msg/JointState",
    topics.TASK_REFERENCE: "uvms_msgs/msg/TaskReference",
    topics.REFERENCE_JOINT_STATES: "sensor_msgs/msg/JointState",
    topics.ACTIVE_CHAIN: "uvms_msgs/msg/ActiveChain",
    topics.OPERATING_STATE: "uvms_msgs/msg/OperatingState",
    topics.GUIDANCE_STATUS: "uvms_msgs/msg/GuidanceStatus",
    topics.ENVIRONMENT: "uvms_msgs/msg/Environment",
    topics.SCENE_MARKERS: "visualization_msgs/msg/MarkerArray",
    topics.ROBOT_DESCRIPTION: "std_msgs/msg/String",
    topics.SERVO_TWIST: "geometry_msgs/msg/TwistStamped",
}
LATCHED_TOPICS = frozenset({topics.ACTIVE_CHAIN, topics.OPERATING_STATE, topics.ENVIRONMENT, topics.ROBOT_DESCRIPTION})
# The recorder's subscriptions keep every sample until its callback has taken it
# (KEEP_ALL), so a recorder that falls behind under load loses nothing while the
# publishers' own history still holds the sample.
RECORD_HISTORY = HistoryPolicy.KEEP_ALL
EXIT_OUTPUT_FAILED = 1  # the bag could not be written on (a full disk, say): recording stopped
GRAPH_POLL_PERIOD = 0.5  # s (wall time) between graph look-ups (waiting topics, offers, incompatible publishers)
COPY_HOLD = 2.0  # s (wall time) a second subscription's message waits for the first's copy before it is written


class RecorderConfigurationError(UvmsError, ValueError):
    """A parameter of the recorder is invalid."""


def message_class(type_name: str) -> type:
    """The Python class of ``pkg/msg/Type``; :class:`UnknownMessageTypeError` when it is not installed."""
    package, _kind, name = type_name.split("/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError):
        raise UnknownMessageTypeError(f"message type {type_name} is not installed (no Python module)") from None


def qos_record(endpoint: TopicEndpointInfo) -> QosProfileRecord:
    """The QoS a publisher offers, in the form rosbag2 records it."""
    profile = endpoint.qos_profile
    return QosProfileRecord(
        history=profile.history.name.lower(),
        depth=profile.depth,
        reliability=profile.reliability.name.lower(),
        durability=profile.durability.name.lower(),
        deadline_ns=profile.deadline.nanoseconds,
        lifespan_ns=profile.lifespan.nanoseconds,
        liveliness=profile.liveliness.name.lower(),
        liveliness_lease_duration_ns=profile.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions,
    )


def adapted_qos(publishers: list[TopicEndpointInfo]) -> QoSProfile:
    """A subscription QoS every publisher is compatible with, as rosbag2 adapts it.

    Reliable when every publisher is reliable, transient_local (receives latched
    messages) when every publisher is transient_local.
    """
    offered = [endpoint.qos_profile for endpoint in publishers]
    reliable = all(profile.reliability == ReliabilityPolicy.RELIABLE for profile in offered)
    latched = all(profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for profile in offered)
    return QoSProfile(
        history=RECORD_HISTORY,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def describe_qos(profile: QoSProfile) -> str:
    """``reliable, volatile``: the two policies that decide whether a publisher and a subscription match."""
    return f"{profile.reliability.name.lower()}, {profile.durability.name.lower()}"


def suite_qos(latched: bool) -> QoSProfile:
    """The QoS the suite publishes a latched topic or a stream with, with the recorder's :data:`RECORD_HISTORY`."""
    profile = topics.latched_qos() if latched else topics.stream_qos()
    profile.history = RECORD_HISTORY
    return profile


def parse_topic_types(entries: list[str]) -> dict[str, str]:
    """``["/topic=pkg/msg/Type", ...]`` → {topic: type}."""
    mapping = {}
    for entry in entries:
        topic, separator, type_name = entry.partition("=")
        if not separator or not topic.strip() or type_name.strip().count("/") != 2:
            raise RecorderConfigurationError(f"topic_types entry '{entry}' is not '/topic=pkg/msg/Type'")
        mapping[topic.strip()] = type_name.strip()
    return mapping


class RecorderNode(Node):
    """Raw subscriptions to the recorded topics, feeding a :class:`uvms_mission.bag.BagWriter`."""

    def __init__(self) -> None:
        super().__init__("uvms_recorder")
        self.exit_code: int | None = None  # set when the bag output fails: the end of the recording
        requested = list(declare(self, "topics", SUITE_TOPICS, "topics to record (suite topics of a fixed type "
                                 "subscribed at start, the others once a publisher appears)"))
        output = str(declare(self, "output", "", "bag folder (metadata.yaml + <folder>_0.mcap); empty: "
                             "runs/<UTC timestamp>")) or str(Path("runs") / default_bag_name())
        chunk_size = int(declare(self, "chunk_size", DEFAULT_CHUNK_SIZE, "bytes of messages per MCAP chunk, "
                                 "positive: a killed recorder loses at most the open chunk"))
        compression = str(declare(self, "compression", "zstd", "chunk compression: zstd | lz4 | none"))
        flush_period = float(declare(self, "flush_period", 1.0, "s of wall time between forced chunk flushes, "
                                     "bounding what a kill loses on slow topics", POSITIVE))
        # Typed without a default (a params file cannot hold an empty list): unset means none.
        extra_types = parse_topic_types(declare(self, "topic_types", Parameter.Type.STRING_ARRAY, "'/topic=pkg/msg/"
                                                "Type' entries: topics to subscribe before a publisher appears "
                                                "(unset: none)") or [])
        if not requested:
            raise RecorderConfigurationError("topics must list at least one topic")
        resolved = list(dict.fromkeys(self._resolve(topic) for topic in requested))
        known_types = {self._resolve(topic): type_name
                       for topic, type_name in {**SUITE_TOPIC_TYPES, **extra_types}.items()}
        subscribe_now = {topic: known_types[topic] for topic in resolved if topic in known_types}
        for type_name in set(subscribe_now.values()):
            message_class(type_name)
            message_definition(type_name)
        self._bag = create_bag(output, chunk_size, compression, as_received=True)  # DDS payloads, exact
        self._last_message = time.monotonic()
        self._types: dict[str, str] = {}
        self._recorded: dict[str, tuple[Subscription, QoSProfile]] = {}
        self._second: dict[str, tuple[Subscription, QoSProfile]] = {}  # for offers the first cannot match
        self._copies: dict[str, CopyFilter[tuple[bytes, int]]] = {}
        self._offered: dict[str, list[QosProfileRecord]] = {}
        self._waiting = [topic for topic in resolved if topic not in subscribe_now]
        latched = {self._resolve(topic) for topic in LATCHED_TOPICS}
        for topic, type_name in subscribe_now.items():
            self._subscribe(topic, type_name, suite_qos(topic in latched))
        # Wall-time timers: under use_sim_time a node timer follows /clock, which may stall or never start.
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(GRAPH_POLL_PERIOD, self._poll_graph, clock=wall)
        self.create_timer(flush_period, lambda: self._to_bag(self._bag.flush), clock=wall)
        self.get_logger().info(
            f"recording {len(resolved)} topics to {output} (chunks of {chunk_size} B, {compression})"
        )

    def _resolve(self, topic: str) -> str:
        """The fully qualified name of ``topic`` after remapping."""
        try:
            return self.resolve_topic_name(topic)
        except _rclpy.RCLError as error:
            raise RecorderConfigurationError(f"invalid topic name '{topic}': {error}") from None

    def _subscribe(self, topic: str, type_name: str, qos: QoSProfile) -> None:
        subscription = self.create_subscription(
            message_class(type_name), topic, lambda data: self._on_message(topic, data), qos, raw=True
        )
        self._recorded[topic] = (subscription, qos)
        self._types[topic] = type_name

    def _adapt(self, topic: str, publishers: list[TopicEndpointInfo]) -> None:
        """Give the publishers of ``topic`` whose offer neither subscription serves a second subscription of
        their own, in place of an earlier second one: :func:`adapted_qos` of every offer the first cannot
        match, volatile (a writer's kept history would repeat samples the first recorded)."""
        first = self._recorded[topic][1]
        served_by = [first, *([self._second[topic][1]] if topic in self._second else [])]
        refused = [endpoint for endpoint in publishers
                   if all(qos_check_compatible(endpoint.qos_profile, qos)[0] == QoSCompatibility.ERROR
                          for qos in served_by)]
        if not refused:
            return
        adapted = adapted_qos([endpoint for endpoint in publishers
                               if qos_check_compatible(endpoint.qos_profile, first)[0] == QoSCompatibility.ERROR])
        adapted.durability = DurabilityPolicy.VOLATILE
        offers = ", ".join(f"{endpoint.node_namespace.rstrip('/')}/{endpoint.node_name} "
                           f"({describe_qos(endpoint.qos_profile)})" for endpoint in refused)
        self.get_logger().warning(
            f"{topic}: the subscription ({describe_qos(first)}) does not match the offer of {offers}; "
            f"recording it with a second subscription ({describe_qos(adapted)}) of its own, the first kept as it is")
        if topic in self._second:
            self.destroy_subscription(self._second[topic][0])
        self._copies.setdefault(topic, CopyFilter(COPY_HOLD))
        subscription = self.create_subscription(
            message_class(self._types[topic]), topic, lambda data: self._on_second(topic, data),
            adapted, raw=True)
        self._second[topic] = (subscription, adapted)

    def _poll_graph(self) -> None:
        """Write the second subscriptions' own messages, adapt subscriptions to new offers, note the offers
        on silent topics, subscribe to waiting topics."""
        now = time.monotonic()
        for topic, copies in self._copies.items():
            for data, stamp in copies.expired(now):
                self._write(topic, data, stamp)
        for topic in list(self._recorded):
            publishers = self.get_publishers_info_by_topic(topic)
            if not self._bag.has_topic(topic):
                self._offered[topic] = [qos_record(endpoint) for endpoint in publishers]
            self._adapt(topic, publishers)
        if not self._waiting:
            return
        graph = dict(self.get_topic_names_and_types())
        for topic in [topic for topic in self._waiting if topic in graph]:
            type_name = graph[topic][0]
            if len(graph[topic]) > 1:
                self.get_logger().warning(f"{topic} has several types {graph[topic]}: recording {type_name}")
            try:
                message_definition(type_name)
                self._subscribe(topic, type_name, adapted_qos(self.get_publishers_info_by_topic(topic)))
            except UnknownMessageTypeError as error:
                self.get_logger().error(f"not recording {topic}: {error}")
            self._waiting.remove(topic)

    def _offered_qos(self, topic: str) -> list[QosProfileRecord]:
        return [qos_record(endpoint) for endpoint in self.get_publishers_info_by_topic(topic)]

    def idle_for(self) -> float:
        """Seconds of wall time since the last message was received (since start if none)."""
        return time.monotonic() - self._last_message

    def _on_message(self, topic: str, data: bytes) -> None:
        self._last_message = time.monotonic()
        if topic in self._copies:
            self._copies[topic].first(data, self._last_message)
        self._write(topic, data, self.get_clock().now().nanoseconds)

    def _on_second(self, topic: str, data: bytes) -> None:
        self._last_message = time.monotonic()
        self._copies[topic].second(data, (data, self.get_clock().now().nanoseconds), self._last_message)

    def _write(self, topic: str, data: bytes, stamp: int) -> None:
        if not self._bag.has_topic(topic):
            self._bag.add_topic(topic, self._types[topic], self._offered_qos(topic))
        self._to_bag(lambda: self._bag.write(topic, data, stamp))

    def _to_bag(self, write: Callable[[], None]) -> None:
        """``write()`` to the bag; when the output fails (a full disk, say), a one-line FATAL and the end of
        the recording (exit code :data:`EXIT_OUTPUT_FAILED`; the bag reads up to its last complete chunk)."""
        if self.exit_code is not None:
            return
        try:
            write()
        except BagOutputError as error:
            self.get_logger().fatal(f"recording stopped: {error} (the bag reads up to its last complete chunk; "
                                    f"python -m uvms_mission.bag recover {self._bag.path.parent})")
            self.exit_code = EXIT_OUTPUT_FAILED

    def destroy_node(self) -> None:
        """Close the bag (silent topics listed with their last seen offers), then destroy the node.

        The graph is not asked here: after a forced stop the context is already shut down. The second
        subscriptions' messages still waiting are written first (the recorder drained its readers before).
        """
        for topic, copies in self._copies.items():
            for data, stamp in copies.drain():
                if not self._bag.has_topic(topic):
                    self._bag.add_topic(topic, self._types[topic], self._offered.get(topic, []))
                self._to_bag(lambda: self._bag.write(topic, data, stamp))
        for topic, type_name in self._types.items():
            if not self._bag.has_topic(topic):
                self._bag.add_topic(topic, type_name, self._offered.get(topic, []))
        # Logged after the node is gone: its rosout publisher dies with the context at Ctrl-C.
        logger = rclpy.logging.get_logger(self.get_name())
        super().destroy_node()
        try:
            self._bag.close()
        except BagError as error:
            logger.error(f"closing the bag failed: {error}")
            return
        counts = self._bag.topic_counts()
        logger.info(f"bag {self._bag.path.parent} closed: {sum(counts.values())} messages {counts}")


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_mission recorder_node``."""
    run_node(RecorderNode, "uvms_recorder", (RecorderConfigurationError, BagError), args, stop=StopRequest(quiet=0.5))
