"""Bags of ``create_bag`` open in rosbags: every message deserialises from the bag's own definitions.

``rclpy.serialization.serialize_message`` returns stray bytes after messages
that end in empty arrays; the writer keeps each message up to the end its
definition gives it (:class:`uvms_mission.bag.CdrLayout`).
"""

from __future__ import annotations

import array
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from support.message_samples import message_class, sample
from support.ros_env import require_built_workspace
from uvms_mission import bag

STREAM_QOS = bag.QosProfileRecord("keep_last", 10, "reliable", "volatile")
JOINT_STATE = "sensor_msgs/msg/JointState"
TASK_REFERENCE = "uvms_msgs/msg/TaskReference"
ACTIVE_CHAIN = "uvms_msgs/msg/ActiveChain"
GUIDANCE_STATUS = "uvms_msgs/msg/GuidanceStatus"
# rosbags' type name, and the member of a message without fields (rclpy's has none).
ROSBAGS_ONLY_MEMBERS = ("__msgtype__", "structure_needs_at_least_one_member")


def plain(value: Any) -> Any:
    """A message (rclpy or rosbags) as nested dicts and lists, for comparing field values."""
    if isinstance(value, bytes) and len(value) == 1:  # a byte field: bytes in rclpy, an int in rosbags
        return value[0]
    if isinstance(value, (np.ndarray, array.array)):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain(item) for item in value]
    if dataclasses.is_dataclass(value):  # a rosbags message: without the members rclpy has not as fields
        return {field.name: plain(getattr(value, field.name)) for field in dataclasses.fields(value)
                if field.name not in ROSBAGS_ONLY_MEMBERS and not field.name.isupper()}  # upper case: constants
    if hasattr(value, "get_fields_and_field_types"):  # an rclpy message
        return {name: plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
    return value


def joint_state_without_rates() -> Any:
    """A JointState with positions only: it ends in two empty float64[]."""
    message = message_class(JOINT_STATE)(name=["q_v1", "q_m1", "q_m2"], position=[0.5, -1.25, 2.0])
    message.header.stamp.sec, message.header.stamp.nanosec = 3, 250_000_000
    message.header.frame_id = "world"
    return message


def task_reference_without_velocity() -> Any:
    message = sample(message_class(TASK_REFERENCE), 2)
    message.velocity = []
    return message


def active_chain_without_blend() -> Any:
    """An ActiveChain as mission publishes it without a blend: empty initial_weights, no added chains."""
    message = sample(message_class(ACTIVE_CHAIN), 3)
    message.initial_weights = []
    message.added_chain_names = message.added_chain_kinds = []
    message.added_chain_bases = message.added_chain_ends = []
    message.added_chain_mounts = []
    return message


def pose_with_covariance() -> Any:
    """A pose with its float64[36] covariance: a fixed array of 8-byte elements."""
    message = message_class("geometry_msgs/msg/PoseWithCovarianceStamped")()
    message.header.frame_id = "world"
    message.pose.pose.position.x, message.pose.pose.orientation.w = 1.5, 1.0
    message.pose.covariance = [0.25 * k for k in range(36)]
    return message


def diagnostics() -> Any:
    """A DiagnosticArray of samples, each status at a level /diagnostics uses (a byte below 128)."""
    message = sample(message_class("diagnostic_msgs/msg/DiagnosticArray"), 6)
    for level, status in enumerate(message.status):
        status.level = bytes([level])
    return message


def bag_messages() -> dict[str, tuple[str, list[Any]]]:
    """Topic → (type, messages) of the bag under test."""
    return {
        "/uvms/joint_states": (JOINT_STATE, [joint_state_without_rates(), sample(message_class(JOINT_STATE), 1)]),
        "/uvms/task_reference": (TASK_REFERENCE, [task_reference_without_velocity(),
                                                  message_class(TASK_REFERENCE)()]),
        "/uvms/active_chain": (ACTIVE_CHAIN, [active_chain_without_blend(), message_class(ACTIVE_CHAIN)()]),
        "/uvms/guidance_status": (GUIDANCE_STATUS, [sample(message_class(GUIDANCE_STATUS), 4),
                                                    message_class(GUIDANCE_STATUS)()]),
        # Shapes beyond the suite's own: a fixed array, sequences of messages, a message without fields.
        "/pose": ("geometry_msgs/msg/PoseWithCovarianceStamped", [pose_with_covariance()]),
        "/diagnostics": ("diagnostic_msgs/msg/DiagnosticArray", [diagnostics()]),
        "/image": ("sensor_msgs/msg/Image", [message_class("sensor_msgs/msg/Image")(encoding="mono8")]),
        "/empty": ("std_msgs/msg/Empty", [message_class("std_msgs/msg/Empty")()]),
    }


@pytest.fixture()
def written(tmp_path: Path) -> tuple[Path, dict[str, tuple[str, list[Any]]]]:
    """A bag of every :func:`bag_messages` topic, each message serialised with rclpy; and the messages."""
    require_built_workspace()
    folder, messages = tmp_path / "bag", bag_messages()
    with bag.create_bag(folder) as writer:
        time_ns = 1_000
        for topic, (type_name, samples) in messages.items():
            writer.add_topic(topic, type_name, [STREAM_QOS])
            for message in samples:
                writer.write(topic, serialize_message(message), time_ns)
                time_ns += 1_000
    return folder, messages


def test_rclpy_adds_bytes_past_a_message_that_ends_in_empty_arrays() -> None:
    """The defect the writer makes good: 8 bytes past the two empty float64[] of a JointState."""
    require_built_workspace()
    data = serialize_message(joint_state_without_rates())
    layout = bag.CdrLayout(JOINT_STATE, bag.message_definition(JOINT_STATE))
    assert len(data) - layout.end(data) == 8
    assert len(layout.trim(data)) == layout.end(data)


def test_every_message_deserialises_in_rosbags_with_its_field_values(
        written: tuple[Path, dict[str, tuple[str, list[Any]]]]) -> None:
    folder, messages = written
    read: dict[str, list[Any]] = {topic: [] for topic in messages}
    with AnyReader([folder], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _time, data in reader.messages():
            read[connection.topic].append(reader.deserialize(data, connection.msgtype))
    for topic, (_type_name, samples) in messages.items():
        assert [plain(m) for m in read[topic]] == [plain(m) for m in samples], topic


def test_trimmed_messages_still_deserialise_in_rclpy(written: tuple[Path, dict[str, tuple[str, list[Any]]]]) -> None:
    folder, messages = written
    read: dict[str, list[Any]] = {topic: [] for topic in messages}
    for message in bag.read_messages(folder):
        read[message.topic].append(deserialize_message(message.data, message_class(message.type_name)))
    assert read == {topic: samples for topic, (_type_name, samples) in messages.items()}


def test_declared_padding_is_kept_and_short_bytes_are_left_alone() -> None:
    """A DDS payload keeps the padding its encapsulation options declare; bytes too short are not cut."""
    require_built_workspace()
    layout = bag.CdrLayout(GUIDANCE_STATUS, bag.message_definition(GUIDANCE_STATUS))
    message = message_class(GUIDANCE_STATUS)(message="ab")  # the body ends 3 bytes into a 4-byte word
    data = serialize_message(message)
    end = layout.end(data)
    padded = data[:2] + bytes([0, 1]) + data[4:end] + b"\0"  # options: 1 byte of padding
    assert layout.trim(padded + b"junk") == padded
    assert layout.trim(padded) == padded
    assert layout.trim(data[:end - 1]) == data[:end - 1]
    with pytest.raises(bag.CdrLayoutError):
        layout.end(data[:end - 1])


def test_a_definition_the_layout_cannot_walk_is_refused() -> None:
    with pytest.raises(bag.CdrLayoutError):
        bag.CdrLayout("pkg/msg/Text", "wstring text\n")
    with pytest.raises(bag.CdrLayoutError):
        bag.CdrLayout("pkg/msg/Outer", "pkg/Inner inner\n")


def test_the_header_stamp_is_read_from_the_bytes_of_any_stamped_message() -> None:
    from sensor_msgs.msg import JointState
    from uvms_msgs.msg import TaskReference

    for message in (JointState(name=["q_m1"], position=[0.5]), TaskReference(chain_revision=3)):
        message.header.stamp.sec, message.header.stamp.nanosec = 12, 340_000_000
        assert bag.header_stamp_ns(serialize_message(message)) == 12_340_000_000
    with pytest.raises(bag.CdrLayoutError, match="no CDR header stamp"):
        bag.header_stamp_ns(b"\x00\x01\x00\x00\x07")
