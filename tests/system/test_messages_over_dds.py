"""Every uvms_msgs message crosses DDS between two processes unchanged."""

from __future__ import annotations

import time

import pytest
import rclpy

from support.message_samples import message_class, sample
from support.ros_env import REPO, python_command, require_built_workspace, start

MESSAGES = (
    "uvms_msgs/msg/ActiveChain",
    "uvms_msgs/msg/OperatingState",
    "uvms_msgs/msg/SystemOperatingState",
    "uvms_msgs/msg/GuidanceStatus",
    "uvms_msgs/msg/TaskReference",
    "uvms_msgs/msg/Environment",
)
COUNT = 3


def test_sample_fills_every_field_differently_per_seed() -> None:
    """The generator itself: no field left at its default, seeds differ."""
    require_built_workspace()
    for type_name in MESSAGES:
        msg_class = message_class(type_name)
        first, second, default = sample(msg_class, 1), sample(msg_class, 2), msg_class()
        for name in msg_class.get_fields_and_field_types():
            assert getattr(first, name) != getattr(default, name), f"{type_name}.{name} left at default"
            assert getattr(first, name) != getattr(second, name), f"{type_name}.{name} ignores the seed"


@pytest.mark.dds
@pytest.mark.parametrize("type_name", MESSAGES)
def test_round_trip_between_processes(type_name: str) -> None:
    require_built_workspace()
    msg_class = message_class(type_name)
    topic = "/test/" + type_name.split("/")[-1].lower()
    received: list = []
    rclpy.init()
    node = rclpy.create_node("message_round_trip_receiver")
    node.create_subscription(msg_class, topic, received.append, 10)
    publisher = start(python_command("-m", "support.message_samples", type_name, topic, str(COUNT)), cwd=REPO / "tests")
    try:
        deadline = time.monotonic() + 30.0
        while len(received) < COUNT and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        output, _ = publisher.communicate(timeout=30)
    assert publisher.returncode == 0, output
    assert len(received) == COUNT, f"received {len(received)} of {COUNT} {type_name}"
    for seed, message in enumerate(received, start=1):
        expected = sample(msg_class, seed)
        for name in msg_class.get_fields_and_field_types():
            assert getattr(message, name) == getattr(expected, name), f"{type_name}.{name} differs (seed {seed})"
