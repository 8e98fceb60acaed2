"""The suite container's shared clock: mission and guidance follow the sim's ticks without a /clock subscription."""

from __future__ import annotations

import time

import pytest
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.time_source import CLOCK_TOPIC

from support.ros_env import REPO
from uvms_mission.recorder_node import LATCHED_TOPICS, SUITE_TOPIC_TYPES, message_class, suite_qos
from uvms_ros.node_support import NodeConfigurationError

SCENARIO = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.1.1.yaml"
STEP_NS = 10_000_000
TICKS_SEEN = 5


def _clock_subscriptions(node: Node) -> int:
    return sum(1 for subscription in node.subscriptions if subscription.topic_name == CLOCK_TOPIC)


def test_mission_and_guidance_run_on_the_sims_ticks(ros: None) -> None:
    from uvms_bringup.suite_container import node_makers, share_sim_clock
    mission, guidance, sim = [make() for make in node_makers(str(SCENARIO), view=False)]
    assert _clock_subscriptions(mission) == _clock_subscriptions(guidance) == 1  # rclpy's own, before sharing
    share_sim_clock([mission, guidance, sim])
    assert _clock_subscriptions(mission) == _clock_subscriptions(guidance) == 0
    # The recorder's place in the run (the sim waits for three subscribers): every suite topic, raw.
    listener = Node("clock_listener")
    clocks: list[int] = []
    for topic, type_name in SUITE_TOPIC_TYPES.items():
        def record(data: bytes, topic: str = topic) -> None:
            if topic == CLOCK_TOPIC:
                clocks.append(len(clocks) * STEP_NS)  # /clock = t_k arrives once per tick, k = 0, 1, ...
        listener.create_subscription(message_class(type_name), topic, record, suite_qos(topic in LATCHED_TOPICS),
                                     raw=True)
    executor = EventsExecutor()
    for node in (mission, guidance, sim, listener):
        executor.add_node(node)
    deadline = time.monotonic() + 60.0
    try:
        while len(clocks) < TICKS_SEEN and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        # The lockstep started (the followed clocks counted as /clock subscribers) and ran.
        assert len(clocks) >= TICKS_SEEN
        now = {node.get_name(): node.get_clock().now().nanoseconds for node in (mission, guidance)}
        # Both read the tick last published: the listener's last /clock, or the next one already out.
        assert now["uvms_mission"] == now["uvms_guidance"]
        assert now["uvms_mission"] in (clocks[-1], clocks[-1] + STEP_NS)
    finally:
        executor.shutdown()
        for node in (mission, guidance, sim, listener):
            node.destroy_node()


def test_a_process_without_one_sim_is_refused(ros: None) -> None:
    from uvms_bringup.suite_container import share_sim_clock
    lone = Node("lone")
    try:
        with pytest.raises(NodeConfigurationError, match="found 0 sims"):
            share_sim_clock([lone])
    finally:
        lone.destroy_node()
