"""Message-side bounds over DDS: an /uvms/environment message with a million obstacles is refused by its
length, each refusal is one bounded status on /diagnostics, and 30 of them leave the mission's log small."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import rclpy

from support.ros_env import REPO, installed_node_command, require_built_workspace
from uvms_ros import topics
from uvms_ros.log_limits import MAX_LOG_CHARS, MAX_STATUS_CHARS

SCENARIO = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.1.1-obstacle.yaml"  # one obstacle: pillar
OBSTACLES = 1_000_000
MESSAGES = 30
# Bytes the mission may log for the whole test: its start-up lines and at most one line of MAX_LOG_CHARS
# (plus the logger's prefix) per refusal. 30 unbounded WARN lines of this message were 286 MB.
LOG_BOUND = 2_000 + MESSAGES * (MAX_LOG_CHARS + 200)


@pytest.mark.dds
def test_a_million_obstacles_are_refused_by_length_and_the_log_stays_small(tmp_path: Path) -> None:
    require_built_workspace()
    import subprocess

    from diagnostic_msgs.msg import DiagnosticArray
    from uvms_msgs.msg import ActiveChain, Environment, TaskReference

    log = tmp_path / "mission.log"
    with log.open("w") as output:
        mission = subprocess.Popen(installed_node_command("uvms_mission", "mission_node", "mission.yaml",
                                                          f"scenario:={SCENARIO}"),
                                   stdout=output, stderr=subprocess.STDOUT)
    rclpy.init()
    node = rclpy.create_node("environment_flood")
    refusals: list[str] = []
    # Only this flood's refusals count: another test session's nodes may share the domain.
    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, lambda msg: refusals.extend(
        s.message for s in msg.status if f"obstacle_names has {OBSTACLES}" in s.message), topics.stream_qos())
    # The mission's start gate opens once guidance's subscriptions are matched: these stand in for them.
    node.create_subscription(TaskReference, topics.TASK_REFERENCE, lambda msg: None, topics.stream_qos())
    node.create_subscription(ActiveChain, topics.ACTIVE_CHAIN, lambda msg: None, topics.latched_qos())
    publisher = node.create_publisher(Environment, topics.ENVIRONMENT, topics.latched_qos())
    flood = Environment(obstacle_names=[f"o{i}" for i in range(OBSTACLES)])
    try:
        deadline = time.monotonic() + 30
        while publisher.get_subscription_count() < 1 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        assert publisher.get_subscription_count() == 1, "the mission never subscribed to the environment"
        for sent in range(1, MESSAGES + 1):
            publisher.publish(flood)
            deadline = time.monotonic() + 30
            while len(refusals) < sent and time.monotonic() < deadline and mission.poll() is None:
                rclpy.spin_once(node, timeout_sec=0.1)
        assert mission.poll() is None, log.read_text()[-2000:]
    finally:
        mission.terminate()
        mission.wait(timeout=20)
        node.destroy_node()
        rclpy.shutdown()
    assert len(refusals) == MESSAGES, refusals
    assert all(r == f"{topics.ENVIRONMENT} refused: obstacle_names has {OBSTACLES} entries, more than 1 "
               "(the scenario's obstacles)" for r in refusals), refusals[0]
    assert all(len(r) <= MAX_STATUS_CHARS for r in refusals)
    text = log.read_text()
    assert log.stat().st_size < LOG_BOUND, f"{log.stat().st_size} bytes of log:\n{text[:3000]}"
    assert text.count("environment refused") <= MESSAGES
    assert all(len(line) <= MAX_LOG_CHARS + 200 for line in text.splitlines()), max(map(len, text.splitlines()))
