"""The recorder executable over DDS: clean stop, latched topics, SIGKILL, bad parameters."""

from __future__ import annotations

import signal
import subprocess
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import pytest
import rclpy
import yaml
from mcap.reader import make_reader
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from support.message_samples import message_class, sample
from support.ros_env import INSTALL, REPO, python_command, require_built_workspace, start, wait_until
from uvms_mission import bag
from uvms_ros import topics

RECORDER = INSTALL / "uvms_mission" / "lib" / "uvms_mission" / "recorder_node"
TYPE_NAME = "uvms_msgs/msg/ActiveChain"
EXIT_BAD_CONFIGURATION = 2
RECORDED_JOINT_STATES = topics.qualified(topics.JOINT_STATES, "")  # the bag's name of a root-namespace run


def start_recorder(output: Path, *parameters: str) -> subprocess.Popen[str]:
    command = [str(RECORDER), "--ros-args", "-p", f"output:={output}"]
    for parameter in parameters:
        command += ["-p", parameter]
    return start(command)


def start_publisher(topic: str, count: int) -> subprocess.Popen[str]:
    """support.message_samples: waits for a subscriber, then publishes seeds 1..count at about 20 Hz."""
    return start(python_command("-m", "support.message_samples", TYPE_NAME, topic, str(count)), cwd=REPO / "tests")


def stop(process: subprocess.Popen[str], signal_number: int = signal.SIGINT, timeout: float = 20.0) -> str:
    if process.poll() is None:
        process.send_signal(signal_number)
    output, _ = process.communicate(timeout=timeout)
    return output


def recorded_count(folder: Path) -> int:
    """Messages metadata.yaml reports (rewritten at every flushed chunk)."""
    try:
        metadata = yaml.safe_load((folder / "metadata.yaml").read_text())
    except (OSError, yaml.YAMLError):
        return 0
    return metadata["rosbag2_bagfile_information"]["message_count"]


@contextmanager
def rclpy_node(name: str) -> Iterator[Node]:
    """A node of this test process, with rclpy initialised around it."""
    rclpy.init()
    node = rclpy.create_node(name)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def samples(messages: list[bag.BagMessage]) -> list:
    return [deserialize_message(message.data, message_class(message.type_name)) for message in messages]


@pytest.mark.dds
def test_sigint_leaves_a_complete_bag(tmp_path: Path) -> None:
    require_built_workspace()
    folder, topic, count = tmp_path / "sigint", "/test/recorder_sigint", 30
    recorder = start_recorder(folder, f"topics:=[{topic}]")
    try:
        publisher = start_publisher(topic, count)
        published_output, _ = publisher.communicate(timeout=60)
        assert publisher.returncode == 0, published_output
    finally:
        output = stop(recorder)
    assert recorder.returncode == 0, output
    assert "closed: 30 messages" in output
    messages = list(bag.read_messages(folder))
    assert samples(messages) == [sample(message_class(TYPE_NAME), seed) for seed in range(1, count + 1)]
    assert all(m.topic == topic and m.type_name == TYPE_NAME for m in messages)
    assert [m.log_time for m in messages] == sorted(m.log_time for m in messages)
    with open(folder / "sigint_0.mcap", "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and summary.statistics.message_count == count
    [channel] = summary.channels.values()
    [offered] = yaml.safe_load(channel.metadata["offered_qos_profiles"])
    assert (offered["reliability"], offered["durability"]) == ("reliable", "volatile")
    metadata = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["message_count"] == count
    assert metadata["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"] == [offered]


@pytest.mark.dds
def test_sigint_takes_what_is_still_on_its_way(tmp_path: Path) -> None:
    """A burst published just before Ctrl-C is recorded whole: the recorder drains before it closes."""
    require_built_workspace()
    folder, count = tmp_path / "burst", 800
    recorder = start_recorder(folder)  # the suite's topics, /uvms/joint_states among them
    with rclpy_node("burst_publisher") as node:
        publisher = node.create_publisher(JointState, topics.JOINT_STATES, topics.stream_qos())
        assert wait_until(lambda: publisher.get_subscription_count() > 0, 20.0), "the recorder never subscribed"
        time.sleep(0.5)
        for k in range(count):
            message = JointState(name=["q"], position=[float(k)])
            message.header.stamp.nanosec = k
            publisher.publish(message)
        recorder.send_signal(signal.SIGINT)  # while the burst is still on its way
        publisher.wait_for_all_acked(Duration(seconds=10.0))
        output = stop(recorder)
    assert recorder.returncode == 0, output
    recorded = [m for m in bag.read_messages(folder) if m.topic == RECORDED_JOINT_STATES]
    assert [int(m.position[0]) for m in samples(recorded)] == list(range(count))


def publish_joint_states(publisher, first: int, count: int) -> None:
    """JointState messages numbered ``first``, ``first + 1``, ... in ``position[0]``."""
    for k in range(first, first + count):
        publisher.publish(JointState(name=["q"], position=[float(k)]))


def recorded_numbers(folder: Path, topic: str) -> list[int]:
    return [int(m.position[0]) for m in samples([m for m in bag.read_messages(folder) if m.topic == topic])]


@pytest.mark.dds
def test_a_stream_written_before_the_recorder_matched_is_recorded_whole(tmp_path: Path) -> None:
    """The suite writes streams transient_local and the recorder reads them so: what a writer sent
    before the recorder's reader matched it (the start race of volatile readers) is fetched from
    the writer's history."""
    require_built_workspace()
    folder, early, late = tmp_path / "late", 50, 10
    with rclpy_node("early_publisher") as node:
        publisher = node.create_publisher(JointState, topics.JOINT_STATES, topics.stream_qos())
        publish_joint_states(publisher, 0, early)  # no reader anywhere yet
        recorder = start_recorder(folder, f"topics:=[{topics.JOINT_STATES}]")
        try:
            assert wait_until(lambda: recorded_count(folder) >= early, 30.0, poll=0.1), "the kept samples never came"
            publish_joint_states(publisher, early, late)
            publisher.wait_for_all_acked(Duration(seconds=10.0))
        finally:
            output = stop(recorder)
    assert recorder.returncode == 0, output
    assert recorded_numbers(folder, RECORDED_JOINT_STATES) == list(range(early + late))
    [offered] = yaml.safe_load(bag.bag_info(folder).topics[0].offered_qos_profiles)
    assert (offered["reliability"], offered["durability"]) == ("reliable", "transient_local")


@pytest.mark.dds
def test_a_volatile_publisher_on_a_suite_stream_gets_a_second_subscription(tmp_path: Path) -> None:
    """A volatile writer cannot serve the recorder's transient_local reader: the recorder says so and
    records it with a second, volatile subscription of its own, the first one kept. A suite writer
    (transient_local) on the topic, which both subscriptions receive, is recorded once per message."""
    require_built_workspace()
    folder, count = tmp_path / "second", 20
    with rclpy_node("volatile_publisher") as node:
        recorder = start_recorder(folder, f"topics:=[{topics.JOINT_STATES}]")
        try:
            suite = node.create_publisher(JointState, topics.JOINT_STATES, topics.stream_qos())
            assert wait_until(lambda: suite.get_subscription_count() > 0, 30.0), "the recorder never matched"
            publish_joint_states(suite, 0, count)
            volatile = node.create_publisher(JointState, topics.JOINT_STATES, topics.live_stream_qos())
            assert wait_until(lambda: volatile.get_subscription_count() > 0, 30.0), "no second subscription"
            assert wait_until(lambda: suite.get_subscription_count() == 2, 10.0), "the first subscription went"
            subscriptions = node.get_subscriptions_info_by_topic("/" + topics.JOINT_STATES)
            publish_joint_states(volatile, count, count)
            publish_joint_states(suite, 2 * count, count)
            for publisher in (suite, volatile):
                publisher.wait_for_all_acked(Duration(seconds=10.0))
        finally:
            output = stop(recorder)
    assert recorder.returncode == 0, output
    assert sorted((s.qos_profile.reliability.name, s.qos_profile.durability.name) for s in subscriptions) == [
        ("RELIABLE", "TRANSIENT_LOCAL"), ("RELIABLE", "VOLATILE")]
    # The node's name may not be in the graph yet when the recorder sees the offer: not asserted.
    assert ("(reliable, volatile); recording it with a second subscription (reliable, volatile) of its own, "
            "the first kept as it is") in output, output
    assert sorted(recorded_numbers(folder, RECORDED_JOINT_STATES)) == list(range(3 * count))


@pytest.mark.dds
def test_latched_topic_published_before_the_recorder_starts(tmp_path: Path) -> None:
    require_built_workspace()
    folder = tmp_path / "latched"
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    with rclpy_node("latched_publisher") as node:
        publisher = node.create_publisher(message_class(TYPE_NAME), "/uvms/active_chain", latched)
        publisher.publish(sample(message_class(TYPE_NAME), 7))
        recorder = start_recorder(folder, "topics:=[/uvms/active_chain, /uvms/environment]")
        try:
            assert wait_until(lambda: publisher.get_subscription_count() > 0, 20.0)
            time.sleep(1.0)
        finally:
            output = stop(recorder)
    assert recorder.returncode == 0, output
    assert samples(list(bag.read_messages(folder))) == [sample(message_class(TYPE_NAME), 7)]
    [offered] = yaml.safe_load(bag.bag_info(folder).topics[0].offered_qos_profiles)
    assert (offered["reliability"], offered["durability"]) == ("reliable", "transient_local")


@pytest.mark.dds
def test_sigkill_leaves_every_flushed_chunk_readable(tmp_path: Path) -> None:
    require_built_workspace()
    folder, topic = tmp_path / "sigkill", "/test/recorder_sigkill"
    recorder = start_recorder(
        folder, f"topics:=[{topic}]", f"topic_types:=[{topic}={TYPE_NAME}]", "chunk_size:=1024", "flush_period:=60.0"
    )
    publisher = start_publisher(topic, 1000)
    try:
        assert wait_until(lambda: recorded_count(folder) >= 30, 60.0), "the recorder flushed no chunk"
        recorder.kill()
        recorder.communicate(timeout=20)
        flushed = recorded_count(folder)
    finally:
        stop(publisher, signal.SIGTERM)
        stop(recorder, signal.SIGKILL)
    info = bag.bag_info(folder)
    assert not info.complete
    messages = list(bag.read_messages(folder))
    assert len(messages) >= flushed >= 30
    assert samples(messages) == [sample(message_class(TYPE_NAME), seed) for seed in range(1, len(messages) + 1)]
    recovered = bag.recover(folder)
    assert recovered.complete and recovered.message_count == len(messages)


@pytest.mark.dds
@pytest.mark.parametrize(
    ("parameter", "complaint"),
    [
        ("topic_types:=[/test/x=no_such_package/msg/Thing]", "no_such_package"),
        ("topic_types:=[/test/x]", "topic_types entry"),
        ("chunk_size:=0", "chunk size"),
        ("flush_period:=0.0", "flush_period"),
        ("compression:=rar", "compression must be one of"),
        ("topics:=[/test/x, 'bad topic']", "invalid topic name 'bad topic'"),
    ],
)
def test_bad_parameters_are_a_configuration_error(tmp_path: Path, parameter: str, complaint: str) -> None:
    require_built_workspace()
    recorder = start_recorder(tmp_path / "bad", *(["topics:=[/test/x]"] * ("topics" not in parameter)), parameter)
    output, _ = recorder.communicate(timeout=30)
    assert recorder.returncode == EXIT_BAD_CONFIGURATION, output
    assert "bad parameters" in output and complaint in output
    assert "Traceback" not in output


@pytest.mark.dds
def test_unwritable_output_is_a_configuration_error(tmp_path: Path) -> None:
    require_built_workspace()
    (tmp_path / "plain_file").write_text("not a folder")
    recorder = start_recorder(tmp_path / "plain_file" / "bag")
    output, _ = recorder.communicate(timeout=30)
    assert recorder.returncode == EXIT_BAD_CONFIGURATION, output
    assert "bad parameters" in output and "cannot create bag folder" in output


@pytest.mark.dds
def test_sim_time_stamps_messages_with_the_sim_clock(tmp_path: Path) -> None:
    """Under use_sim_time the receive time is the sim's /clock, not the wall clock."""
    require_built_workspace()
    folder = tmp_path / "simtime"
    # Real-time mode: the sim steps at wall-clock rate without a guidance node (lockstep would wait for one).
    sim = start([str(INSTALL / "uvms_sim" / "lib" / "uvms_sim" / "sim_node"), "--ros-args", "-p", "mode:=realtime"])
    recorder = start_recorder(folder, "use_sim_time:=true", "topics:=[/clock, /uvms/joint_states]")
    try:
        assert wait_until(lambda: recorded_count(folder) >= 100, 30.0), "nothing flushed"  # flush_period 1 s
    finally:
        output = stop(recorder)
        stop(sim)
    assert recorder.returncode == 0, output
    joint_state = message_class("sensor_msgs/msg/JointState")
    offsets = []
    for message in bag.read_messages(folder):
        if message.topic == "/uvms/joint_states":
            stamp = deserialize_message(message.data, joint_state).header.stamp
            offsets.append(message.log_time - (stamp.sec * 1_000_000_000 + stamp.nanosec))
    assert offsets, "no joint states recorded"
    # Sim time, not wall time: the wall clock is ~1.8e18 ns since the epoch, the sim's is seconds from 0.
    # The bound allows for a recorder that takes a queued message late on a loaded machine.
    assert max(abs(offset) for offset in offsets) <= 2_000_000_000
