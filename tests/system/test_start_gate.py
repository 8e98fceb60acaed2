"""StartGate: stream messages wait for their subscribers, then go out in order; the gate stays open."""

from __future__ import annotations

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Int32

from support.ros_env import spin_until
from uvms_ros import topics
from uvms_ros.node_support import StartGate

pytestmark = pytest.mark.dds
TOPIC = "/test/start_gate"


def test_messages_wait_for_the_expected_subscriptions_and_arrive_in_order(ros: None) -> None:
    publishing = rclpy.create_node("gate_publisher")
    listening = rclpy.create_node("gate_listener")
    executor = SingleThreadedExecutor()
    executor.add_node(publishing)
    executor.add_node(listening)
    publisher = publishing.create_publisher(Int32, TOPIC, topics.stream_qos())
    gate = StartGate(publishing, [(publisher, 2)])
    received: dict[str, list[int]] = {"first": [], "second": []}
    for value in range(5):
        gate.publish(publisher, Int32(data=value))
    listening.create_subscription(Int32, TOPIC, lambda m: received["first"].append(m.data), topics.live_stream_qos())
    # One of two subscriptions matched: the gate stays closed and nothing is sent.
    assert spin_until(executor, lambda: publisher.get_subscription_count() == 1)
    spin_until(executor, lambda: bool(received["first"]), timeout=0.5)
    assert not gate.is_open and received["first"] == []
    assert gate.missing() == [f"{TOPIC}: 1/2"]
    listening.create_subscription(Int32, TOPIC, lambda m: received["second"].append(m.data), topics.live_stream_qos())
    assert spin_until(executor, lambda: len(received["first"]) == 5 and len(received["second"]) == 5)
    assert gate.is_open and received == {"first": [0, 1, 2, 3, 4], "second": [0, 1, 2, 3, 4]}
    # Open for good: a new message goes out at once, whatever the subscriptions do afterwards.
    gate.publish(publisher, Int32(data=5))
    assert spin_until(executor, lambda: received["first"][-1:] == [5])
    executor.shutdown()
    publishing.destroy_node()
    listening.destroy_node()


def test_a_gate_without_expected_subscriptions_is_open_from_the_start(ros: None) -> None:
    node = rclpy.create_node("gate_open")
    publisher = node.create_publisher(Int32, TOPIC, topics.stream_qos())
    gate = StartGate(node, [(publisher, 0)])
    assert gate.is_open and gate.missing() == []
    node.destroy_node()
