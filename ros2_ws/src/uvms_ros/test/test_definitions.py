"""DefinitionWatch: a publisher whose definition the reader cannot decode is named once, with the current form."""

from __future__ import annotations

import os
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, KeyValue

from uvms_ros import topics
from uvms_ros.definitions import DefinitionWatch

TOPIC = "uvms/definition_probe"


@pytest.mark.dds
def test_a_publisher_of_another_definition_is_reported_once_and_the_own_type_never() -> None:
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
    context, stranger = rclpy.Context(), rclpy.Context()   # the stranger is a process of its own (participant)
    rclpy.init(context=context)
    rclpy.init(context=stranger)
    try:
        reader = rclpy.create_node("probe_reader", context=context)
        same = rclpy.create_node("same_definition", context=context)
        other = rclpy.create_node("other_definition", context=stranger)
        reader.create_subscription(DiagnosticArray, TOPIC, lambda _m: None, topics.latched_qos())
        same.create_publisher(DiagnosticArray, TOPIC, topics.latched_qos())
        reports: list[str] = []
        watch = DefinitionWatch(reader, TOPIC, "status as diagnostic_msgs/DiagnosticStatus[]",
                                reports.append, period=3600.0)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and len(reader.get_publishers_info_by_topic(TOPIC)) < 1:
            time.sleep(0.05)
        watch.check()
        assert reports == []                       # the suite's own definition is never reported
        # A publisher of another definition under the same topic (here another type: the hash differs).
        other.create_publisher(KeyValue, TOPIC, 10)
        while time.monotonic() < deadline and not reports:
            watch.check()
            time.sleep(0.2)
        watch.check()
        assert len(reports) == 1, reports
        assert "publisher /other_definition" in reports[0]
        assert "status as diagnostic_msgs/DiagnosticStatus[]" in reports[0]
        assert "RIHS01_" in reports[0]
    finally:
        rclpy.shutdown(context=stranger)
        rclpy.shutdown(context=context)
