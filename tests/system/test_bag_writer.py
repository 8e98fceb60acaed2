"""The MCAP bag writer: rosbag2's ROS 2 profile, metadata, and message round trips (no DDS)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import yaml
from ament_index_python.packages import get_package_share_directory
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message, serialize_message

from support.message_samples import message_class, sample
from support.ros_env import require_built_workspace
from uvms_mission import bag

SEPARATOR = "=" * 80
STREAM_QOS = bag.QosProfileRecord("keep_last", 10, "reliable", "volatile")
LATCHED_QOS = bag.QosProfileRecord(
    "keep_last", 1, "reliable", "transient_local",
    deadline_ns=bag.INFINITE_NANOSECONDS, lifespan_ns=bag.INFINITE_NANOSECONDS,
    liveliness="automatic", liveliness_lease_duration_ns=bag.INFINITE_NANOSECONDS,
)
TOPICS = {
    "/uvms/active_chain": ("uvms_msgs/msg/ActiveChain", LATCHED_QOS),
    "/uvms/operating_state": ("uvms_msgs/msg/OperatingState", LATCHED_QOS),
    "/uvms/guidance_status": ("uvms_msgs/msg/GuidanceStatus", STREAM_QOS),
    "/uvms/joint_states": ("sensor_msgs/msg/JointState", STREAM_QOS),
    "/diagnostics": ("diagnostic_msgs/msg/DiagnosticArray", STREAM_QOS),
    "/clock": ("rosgraph_msgs/msg/Clock", STREAM_QOS),
}
SEEDS = range(1, 6)


def msg_text(package: str, name: str) -> str:
    return (Path(get_package_share_directory(package)) / "msg" / f"{name}.msg").read_text()


def write_sample_bag(folder: Path, chunk_size: int = bag.DEFAULT_CHUNK_SIZE) -> dict[str, list]:
    """A bag of every TOPICS topic with the SEEDS samples; returns the messages per topic."""
    written: dict[str, list] = {topic: [] for topic in TOPICS}
    with bag.create_bag(folder, chunk_size=chunk_size) as writer:
        for topic, (type_name, qos) in TOPICS.items():
            writer.add_topic(topic, type_name, [qos])
        time_ns = 1_700_000_000_000_000_000
        for seed in SEEDS:
            for topic, (type_name, _qos) in TOPICS.items():
                message = sample(message_class(type_name), seed)
                writer.write(topic, serialize_message(message), time_ns)
                written[topic].append(message)
                time_ns += 1_000_000
    return written


@pytest.fixture()
def sample_bag(tmp_path: Path) -> tuple[Path, dict[str, list]]:
    require_built_workspace()
    folder = tmp_path / "run"
    return folder, write_sample_bag(folder)


def test_schema_text_holds_the_definition_and_every_nested_one() -> None:
    require_built_workspace()
    definition = bag.message_definition("uvms_msgs/msg/ActiveChain")
    assert definition.startswith(msg_text("uvms_msgs", "ActiveChain"))
    nested_types = (("std_msgs", "Header"), ("builtin_interfaces", "Time"), ("geometry_msgs", "Pose"),
                    ("geometry_msgs", "Point"), ("geometry_msgs", "Quaternion"))   # the mounts are Poses
    for package, name in nested_types:
        block = f"{SEPARATOR}\nMSG: {package}/{name}\n{msg_text(package, name)}"
        assert definition.count(block) == 1, f"{package}/{name} missing or repeated"
    assert definition.count(SEPARATOR) == len(nested_types)
    nested = bag.message_definition("uvms_msgs/msg/OperatingState")
    assert f"MSG: uvms_msgs/SystemOperatingState\n{msg_text('uvms_msgs', 'SystemOperatingState')}" in nested
    assert nested.count("MSG: builtin_interfaces/Time\n") == 1  # reached through Header and `since`


def test_unknown_types_are_refused() -> None:
    require_built_workspace()
    for type_name in ("uvms_msgs/msg/NoSuchType", "no_such_package/msg/Thing", "JointState"):
        with pytest.raises(bag.UnknownMessageTypeError):
            bag.message_definition(type_name)


def test_mcap_follows_the_ros2_profile(sample_bag: tuple[Path, dict[str, list]]) -> None:
    folder, _ = sample_bag
    with open(folder / "run_0.mcap", "rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes
        assert {index.compression for index in summary.chunk_indexes} == {"zstd"}
        channels = {channel.topic: channel for channel in summary.channels.values()}
        assert set(channels) == set(TOPICS)
        for topic, (type_name, qos) in TOPICS.items():
            channel = channels[topic]
            schema = summary.schemas[channel.schema_id]
            assert channel.message_encoding == "cdr"
            assert (schema.name, schema.encoding) == (type_name, "ros2msg")
            assert schema.data.decode() == bag.message_definition(type_name)
            assert yaml.safe_load(channel.metadata["offered_qos_profiles"]) == [qos.to_yaml()]
        records = [record for record in reader.iter_metadata() if record.name == "rosbag2"]
    assert len(records) == 1
    serialized = yaml.safe_load(records[0].metadata["serialized_metadata"])
    assert serialized == yaml.safe_load((folder / "metadata.yaml").read_text())


def test_qos_yaml_is_what_rosbag2_writes() -> None:
    assert yaml.safe_load(bag.serialize_qos_profiles([LATCHED_QOS])) == [{
        "history": "keep_last", "depth": 1, "reliability": "reliable", "durability": "transient_local",
        "deadline": {"sec": 9223372036, "nsec": 854775807},
        "lifespan": {"sec": 9223372036, "nsec": 854775807},
        "liveliness": "automatic",
        "liveliness_lease_duration": {"sec": 9223372036, "nsec": 854775807},
        "avoid_ros_namespace_conventions": False,
    }]


def test_metadata_yaml_counts_and_times(sample_bag: tuple[Path, dict[str, list]]) -> None:
    folder, written = sample_bag
    info = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    total = sum(len(messages) for messages in written.values())
    first = 1_700_000_000_000_000_000
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["message_count"] == total
    assert info["starting_time"] == {"nanoseconds_since_epoch": first}
    assert info["duration"] == {"nanoseconds": (total - 1) * 1_000_000}
    assert info["relative_file_paths"] == ["run_0.mcap"]
    assert info["files"][0]["path"] == "run_0.mcap" and info["files"][0]["message_count"] == total
    counts = {entry["topic_metadata"]["name"]: entry["message_count"] for entry in info["topics_with_message_count"]}
    assert counts == {topic: len(messages) for topic, messages in written.items()}
    for entry in info["topics_with_message_count"]:
        metadata = entry["topic_metadata"]
        type_name, qos = TOPICS[metadata["name"]]
        assert metadata["type"] == type_name and metadata["serialization_format"] == "cdr"
        assert metadata["offered_qos_profiles"] == [qos.to_yaml()]


def test_round_trip_with_rclpy(sample_bag: tuple[Path, dict[str, list]]) -> None:
    folder, written = sample_bag
    read: dict[str, list] = {topic: [] for topic in TOPICS}
    for message in bag.read_messages(folder):
        assert message.type_name == TOPICS[message.topic][0]
        read[message.topic].append(deserialize_message(message.data, message_class(message.type_name)))
    assert read == written


def test_mcap_ros2_decoding_matches(sample_bag: tuple[Path, dict[str, list]]) -> None:
    folder, written = sample_bag
    decoded = [(message.topic, value) for message, value in bag.decode_messages(folder)]
    chains = [value for topic, value in decoded if topic == "/uvms/active_chain"]
    assert [list(chain.weights) for chain in chains] == [list(m.weights) for m in written["/uvms/active_chain"]]
    assert [chain.header.stamp.nanosec for chain in chains] == [
        m.header.stamp.nanosec for m in written["/uvms/active_chain"]
    ]


def test_empty_float64_arrays_decode(tmp_path: Path) -> None:
    """rclpy's CDR for empty float64[] (which the rosbags library rejects) reads back."""
    require_built_workspace()
    joint_state = message_class("sensor_msgs/msg/JointState")
    empty = joint_state()
    with bag.create_bag(tmp_path / "empty") as writer:
        writer.add_topic("/uvms/joint_states", "sensor_msgs/msg/JointState", [STREAM_QOS])
        writer.write("/uvms/joint_states", serialize_message(empty), 1)
    [(message, decoded)] = list(bag.decode_messages(tmp_path / "empty"))
    assert list(decoded.position) == [] and list(decoded.velocity) == []
    assert deserialize_message(message.data, joint_state) == empty


def test_silent_topic_is_listed_with_zero_messages(tmp_path: Path) -> None:
    require_built_workspace()
    with bag.create_bag(tmp_path / "silent") as writer:
        writer.add_topic("/uvms/environment", "uvms_msgs/msg/GuidanceStatus", [])
    info = bag.bag_info(tmp_path / "silent")
    assert info.complete and info.message_count == 0
    assert [(topic.name, topic.message_count) for topic in info.topics] == [("/uvms/environment", 0)]


def test_bad_outputs_are_refused(tmp_path: Path) -> None:
    require_built_workspace()
    occupied = tmp_path / "occupied"
    occupied.mkdir()
    (occupied / "something").write_text("x")
    with pytest.raises(bag.BagOutputError, match="not empty"):
        bag.create_bag(occupied)
    plain_file = tmp_path / "file"
    plain_file.write_text("x")
    with pytest.raises(bag.BagOutputError, match="cannot create"):
        bag.create_bag(plain_file / "bag")
    with pytest.raises(bag.BagConfigurationError):
        bag.create_bag(tmp_path / "zero", chunk_size=0)
    with pytest.raises(bag.BagConfigurationError):
        bag.create_bag(tmp_path / "rar", compression="rar")


def test_a_full_disk_is_a_bag_output_error_naming_the_file(tmp_path: Path) -> None:
    """/dev/full takes the open but fails every write with ENOSPC. A bag created on it, and a bag whose
    file descriptor is turned to it mid-recording (a disk that fills after the start), fail each write
    with a BagOutputError naming the file and the reason, never a bare OSError."""
    require_built_workspace()
    with pytest.raises(bag.BagOutputError, match=r"^cannot write /dev/full: No space left on device$"):
        bag.BagWriter(Path("/dev/full"), None)  # its header
    writer = bag.create_bag(tmp_path / "b")
    writer.add_topic("/uvms/joint_states", "sensor_msgs/msg/JointState", [STREAM_QOS])
    descriptor = next(int(fd.name) for fd in Path("/proc/self/fd").iterdir()
                      if fd.resolve() == writer.path.resolve())
    full = os.open("/dev/full", os.O_WRONLY)
    os.dup2(full, descriptor)
    os.close(full)
    writer.write("/uvms/joint_states", serialize_message(sample(message_class("sensor_msgs/msg/JointState"), 1)), 1)
    with pytest.raises(bag.BagOutputError, match=rf"^cannot write {writer.path}: No space left on device$"):
        writer.flush()
    with pytest.raises(bag.BagOutputError, match="No space left on device"):
        writer.close()
