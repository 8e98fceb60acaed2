"""Live Foxglove server: the suite's topics over the Foxglove WebSocket protocol, with no ROS tool installed.

A Foxglove app on the topside laptop opens ``ws://<host>:<port>`` (*Open
connection* → *Foxglove WebSocket*) and sees the run as it happens: the 3D
scene (``/uvms/scene_markers``), joint states, references, guidance status,
operating states and diagnostics, with the layout ``config/foxglove_layout.json``
the bags use. The server is the ``foxglove-sdk`` package's.

Each recorded suite topic (``topics``, default the recorder's list) is one
channel: the ROS 2 CDR payload as DDS delivered it (the subscription is raw,
nothing is decoded here), with the full ``ros2msg`` definition of its type as
schema, the same a bag of the run holds; each message is logged with its
receive time on this node's clock. A client that subscribes to a latched
topic (active chain, operating state, environment, robot description) gets
its latest sample at once.

Parameters: ``topics``; ``host`` (default ``127.0.0.1``, this machine only;
``0.0.0.0`` serves every interface: the topside network, where anybody who
reaches the port reads the run); ``port`` (default 8765; 0 takes a free one);
the port in use is logged and reported on ``/diagnostics``.
"""

from __future__ import annotations

import threading
from typing import Any

import foxglove
from rclpy.qos import QoSProfile

from uvms_mission.bag import message_definition
from uvms_mission.recorder_node import LATCHED_TOPICS, SUITE_TOPIC_TYPES, SUITE_TOPICS, message_class, suite_qos
from uvms_ros.node_support import CountingNode, DiagnosticsReporter, run_node
from uvms_ros.parameters import Bounds, NodeConfigurationError, declare

PORT_BOUNDS = Bounds("0 (a free port) to 65535", low=0, high=65535)


class LiveSubscriptions(foxglove.ServerListener):
    """The latest sample of every latched channel, sent again to each client that subscribes to it."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._latest: dict[int, tuple[foxglove.Channel, bytes, int]] = {}   # channel id → (channel, data, time)

    def keep(self, channel: foxglove.Channel, data: bytes, log_time: int) -> None:
        """Keep ``data`` as the latest sample of the latched ``channel``."""
        with self._lock:
            self._latest[channel.id()] = (channel, data, log_time)

    def on_subscribe(self, client: Any, channel: Any) -> None:
        """A client subscribed to ``channel``: send the latest sample of a latched channel again."""
        with self._lock:
            latest = self._latest.get(channel.id)
        if latest is not None:
            kept, data, log_time = latest
            kept.log(data, log_time=log_time)


class LiveServerNode(CountingNode):
    """Raw subscriptions to the suite's topics, each logged on a channel of a Foxglove WebSocket server."""

    def __init__(self, cli_args: list[str] | None = None) -> None:
        """``cli_args``: this node's own ROS arguments (:class:`~uvms_ros.node_support.CountingNode`)."""
        super().__init__("uvms_live_server", "live server", cli_args=cli_args)
        requested = list(declare(self, "topics", SUITE_TOPICS, "suite topics to serve (relative ones in this "
                                 "node's namespace)"))
        host = str(declare(self, "host", "127.0.0.1", "address to serve on: 127.0.0.1 this machine only, "
                           "0.0.0.0 every interface"))
        port = int(declare(self, "port", 8765, "TCP port of the WebSocket server (0: a free one)", PORT_BOUNDS))
        unknown = [topic for topic in requested if topic not in SUITE_TOPIC_TYPES]
        if unknown:
            raise NodeConfigurationError(f"topics: {unknown} are not suite topics (known: {sorted(SUITE_TOPIC_TYPES)})")
        self._listener = LiveSubscriptions()
        try:
            self._server = foxglove.start_server(name="uvms", host=host, port=port, server_listener=self._listener)
        except RuntimeError as error:   # the SDK's FoxgloveError: an address it cannot resolve, a port in use
            raise NodeConfigurationError(f"cannot serve on {host}:{port}: {error}") from None
        self.port = self._server.port
        for topic in requested:
            self._serve(topic, SUITE_TOPIC_TYPES[topic], suite_qos(topic in LATCHED_TOPICS), topic in LATCHED_TOPICS)
        address = f"ws://{host}:{self.port}"
        self.get_logger().info(f"Foxglove WebSocket server on {address}: {len(requested)} topics")
        self.diagnostics.report(DiagnosticsReporter.OK, f"serving on {address}", {"port": str(self.port)})

    def _serve(self, topic: str, type_name: str, qos: QoSProfile, latched: bool) -> None:
        """One channel of ``topic`` (fully qualified, as the bag names it) fed by a raw subscription."""
        schema = foxglove.Schema(name=type_name, encoding="ros2msg", data=message_definition(type_name).encode())
        channel = foxglove.Channel(self.resolve_topic_name(topic), message_encoding="cdr", schema=schema)

        def forward(data: bytes) -> None:
            log_time = self.get_clock().now().nanoseconds
            channel.log(data, log_time=log_time)
            if latched:
                self._listener.keep(channel, data, log_time)

        self.create_subscription(message_class(type_name), topic, forward, qos, raw=True)

    def destroy_node(self) -> None:
        """Stop the server, then the node."""
        self._server.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_mission live_server_node``."""
    run_node(LiveServerNode, "uvms_live_server", (NodeConfigurationError,), args)
