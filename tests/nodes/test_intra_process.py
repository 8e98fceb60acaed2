"""In-process delivery between nodes of one process (``IntraProcessBus``, the suite container's streams)."""

from __future__ import annotations

import subprocess
import sys

import pytest
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from support.ros_env import require_built_workspace, spin_until
from uvms_guidance import topics
from uvms_guidance.intra_process import IntraProcessBus, IntraProcessError
from uvms_guidance.node_support import CountingNode

MESSAGES = 20


def _state(k: int) -> JointState:
    state = JointState(name=["q_m1"], position=[0.1 * k])
    state.header.stamp.sec = k
    return state


def test_routed_messages_reach_the_process_as_objects_and_other_processes_over_dds(ros: None) -> None:
    bus = IntraProcessBus([topics.JOINT_STATES])
    sim = CountingNode("bus_sim", "plant", bus)
    mission = CountingNode("bus_mission", "task", bus)
    outsider = Node("bus_outsider")  # stands for a node of another process: it has no bus
    in_process: list[JointState] = []
    over_dds: list[JointState] = []
    publisher = sim.create_publisher(JointState, topics.JOINT_STATES, topics.stream_qos())
    routed = mission.create_subscription(JointState, topics.JOINT_STATES, in_process.append, topics.live_stream_qos())
    outsider.create_subscription(JointState, topics.JOINT_STATES, over_dds.append, topics.live_stream_qos())
    executor = EventsExecutor()
    for node in (sim, mission, outsider):
        executor.add_node(node)
    bus.start(executor)
    try:
        spin_until(executor, lambda: publisher.get_subscription_count() == 2, 30.0)
        # One DDS reader (the outsider's) and one in-process subscription; the graph knows only the first.
        assert publisher.get_subscription_count() == 2
        assert sim.count_subscribers(topics.JOINT_STATES) == 1
        assert routed.get_publisher_count() == 1
        sent = [_state(k) for k in range(MESSAGES)]
        for message in sent:
            publisher.publish(message)
        assert in_process == []  # delivered by the executor after the publishing callback, never inside publish
        spin_until(executor, lambda: len(in_process) == len(over_dds) == MESSAGES, 30.0)
        assert all(got is message for got, message in zip(in_process, sent, strict=True))  # in order, no copy
        assert [m.header.stamp.sec for m in over_dds] == list(range(MESSAGES))
        assert sim.published[topics.JOINT_STATES] == MESSAGES  # counted once per publish, as before
    finally:
        executor.shutdown()
        for node in (sim, mission, outsider):
            node.destroy_node()


def test_a_remapped_topic_is_routed_under_its_resolved_name(ros: None) -> None:
    bus = IntraProcessBus([topics.JOINT_STATES])
    remap = ["--ros-args", "-r", f"{topics.JOINT_STATES}:=/vehicle2/joint_states"]
    sim = CountingNode("remapped_sim", "plant", bus, cli_args=remap)
    follower = CountingNode("remapped_follower", "task", bus, cli_args=remap)
    stranger = CountingNode("unremapped", "task", bus)
    publisher = sim.create_publisher(JointState, topics.JOINT_STATES, topics.stream_qos())
    heard = follower.create_subscription(JointState, topics.JOINT_STATES, lambda _: None, topics.live_stream_qos())
    not_heard = stranger.create_subscription(JointState, topics.JOINT_STATES, lambda _: None,
                                             topics.live_stream_qos())
    try:
        assert publisher.topic_name == heard.topic_name == "/vehicle2/joint_states"
        assert heard.get_publisher_count() == 1 and not_heard.get_publisher_count() == 0
    finally:
        for node in (sim, follower, stranger):
            node.destroy_node()


def test_a_type_clash_or_a_raw_subscription_on_a_routed_topic_is_refused(ros: None) -> None:
    bus = IntraProcessBus([topics.JOINT_STATES])
    node = CountingNode("refusing", "plant", bus)
    try:
        node.create_publisher(JointState, topics.JOINT_STATES, topics.stream_qos())
        with pytest.raises(IntraProcessError, match="routed in-process as JointState, not String"):
            node.create_subscription(String, topics.JOINT_STATES, lambda _: None, topics.live_stream_qos())
        with pytest.raises(IntraProcessError, match="cannot be subscribed raw"):
            node.create_subscription(JointState, topics.JOINT_STATES, lambda _: None, topics.live_stream_qos(),
                                     raw=True)
    finally:
        node.destroy_node()


FAILING_CALLBACK = """
from sensor_msgs.msg import JointState
from uvms_guidance import topics
from uvms_guidance.intra_process import IntraProcessBus
from uvms_guidance.node_support import CountingNode, run_nodes

bus = IntraProcessBus([topics.JOINT_STATES])

class Publishes(CountingNode):
    def __init__(self):
        super().__init__("publishes", "plant", bus)
        self.publisher = self.create_publisher(JointState, topics.JOINT_STATES, topics.stream_qos())
        self.publisher.publish(JointState())  # before the executor exists: delivered once the bus starts

class Fails(CountingNode):
    def __init__(self):
        super().__init__("fails", "task", bus)
        self.create_subscription(JointState, topics.JOINT_STATES, self.on_state, topics.live_stream_qos())

    def on_state(self, msg):
        raise RuntimeError("callback failed on purpose")

run_nodes([Fails, Publishes], "test_process", (), intra_process=bus)
"""


def test_an_exception_in_a_delivered_callback_ends_the_process_with_its_traceback() -> None:
    require_built_workspace()
    result = subprocess.run([sys.executable, "-c", FAILING_CALLBACK], capture_output=True, text=True, timeout=60)
    assert result.returncode == 1, result.stderr[-2000:]  # not a crash of the executor (a signal)
    assert "RuntimeError: callback failed on purpose" in result.stderr
    assert "in on_state" in result.stderr  # the callback's own frame is in the traceback
