"""A bag cut anywhere still reads up to its last complete chunk, and recover re-indexes it."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message, serialize_message

from support.message_samples import message_class, sample
from support.ros_env import require_built_workspace
from uvms_mission import bag

TYPE_NAME = "uvms_msgs/msg/ActiveChain"
TOPIC = "/uvms/active_chain"
COUNT = 400
CHUNK_SIZE = 4096
QOS = bag.QosProfileRecord("keep_last", 1, "reliable", "transient_local")


@pytest.fixture(scope="module")
def full_bag(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list]:
    """A complete bag of COUNT samples (log time = seed) in chunks of CHUNK_SIZE bytes."""
    require_built_workspace()
    folder = tmp_path_factory.mktemp("truncation") / "full"
    messages = [sample(message_class(TYPE_NAME), seed) for seed in range(1, COUNT + 1)]
    with bag.create_bag(folder, chunk_size=CHUNK_SIZE) as writer:
        writer.add_topic(TOPIC, TYPE_NAME, [QOS])
        for seed, message in enumerate(messages, start=1):
            writer.write(TOPIC, serialize_message(message), seed)
    return folder, messages


def chunk_ends(mcap: Path) -> list[tuple[int, int]]:
    """(end offset of the chunk record, last log time in it) of every chunk."""
    with open(mcap, "rb") as stream:
        summary = make_reader(stream).get_summary()
    return [(index.chunk_start_offset + index.chunk_length, index.message_end_time) for index in summary.chunk_indexes]


def cut_offsets(mcap: Path) -> list[int]:
    """Offsets inside the magic and header, inside chunks, at chunk ends and in the summary."""
    ends = chunk_ends(mcap)
    size = mcap.stat().st_size
    inside = [end - 100 for end, _ in ends[:: max(1, len(ends) // 6)]]
    return sorted({0, 3, 8, 20, *inside, ends[0][0], ends[len(ends) // 2][0], ends[-1][0] + 10, size - 5})


def expected_count(mcap: Path, cut: int) -> int:
    """Messages of the chunks wholly before ``cut`` (log time = seed, so a prefix)."""
    return max([last for end, last in chunk_ends(mcap) if end <= cut], default=0)


def truncated_copy(source: Path, destination: Path, cut: int) -> Path:
    shutil.copytree(source, destination)
    mcap = destination / "full_0.mcap"
    with open(mcap, "r+b") as file:
        file.truncate(cut)
    return destination


def test_the_bag_has_many_chunks(full_bag: tuple[Path, list]) -> None:
    folder, _ = full_bag
    assert len(chunk_ends(folder / "full_0.mcap")) >= 10


def test_reader_returns_every_complete_chunk(full_bag: tuple[Path, list], tmp_path: Path) -> None:
    folder, messages = full_bag
    mcap = folder / "full_0.mcap"
    for cut in cut_offsets(mcap):
        copy = truncated_copy(folder, tmp_path / f"cut{cut}", cut)
        read = [deserialize_message(m.data, message_class(m.type_name)) for m in bag.read_messages(copy)]
        assert read == messages[: expected_count(mcap, cut)], f"cut at {cut}"
        info = bag.bag_info(copy)
        assert not info.complete and info.message_count == len(read)


def test_recover_makes_a_complete_indexed_bag(full_bag: tuple[Path, list], tmp_path: Path) -> None:
    folder, messages = full_bag
    mcap = folder / "full_0.mcap"
    ends = chunk_ends(mcap)
    for cut in (ends[len(ends) // 3][0] + 57, ends[0][0] - 1, mcap.stat().st_size - 5):
        copy = truncated_copy(folder, tmp_path / f"cut{cut}", cut)
        kept = expected_count(mcap, cut)
        info = bag.recover(copy)
        assert info.complete and info.message_count == kept
        with open(copy / "full_0.mcap", "rb") as stream:
            reader = make_reader(stream)
            summary = reader.get_summary()
            assert summary is not None and summary.statistics.message_count == kept
            # A topic is registered in the chunk of its first message: no message, no channel.
            channels = list(summary.channels.values())
            assert len(channels) == (1 if kept else 0)
            for channel in channels:
                assert channel.topic == TOPIC
                assert channel.metadata["offered_qos_profiles"] == bag.serialize_qos_profiles([QOS])
                assert summary.schemas[channel.schema_id].data.decode() == bag.message_definition(TYPE_NAME)
            assert [record.name for record in reader.iter_metadata()] == ["rosbag2"]
            decoded = [deserialize_message(m.data, message_class(TYPE_NAME)) for _, _, m in reader.iter_messages()]
        assert decoded == messages[:kept]
        metadata = yaml.safe_load((copy / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        assert metadata["message_count"] == kept
        assert [topic["message_count"] for topic in metadata["topics_with_message_count"]] == ([kept] if kept else [])


def test_cli_info_and_recover(full_bag: tuple[Path, list], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder, _ = full_bag
    mcap = folder / "full_0.mcap"
    cut = chunk_ends(mcap)[4][0] + 1
    copy = truncated_copy(folder, tmp_path / "cli", cut)
    assert bag.main(["info", str(copy)]) == 0
    assert "truncated" in capsys.readouterr().out
    assert bag.main(["recover", str(copy)]) == 0
    assert f"recovered {expected_count(mcap, cut)} messages" in capsys.readouterr().out
    assert bag.main(["info", str(copy)]) == 0
    output = capsys.readouterr().out
    assert "Complete:          yes" in output and f"Count: {expected_count(mcap, cut)}" in output
    assert bag.main(["info", str(tmp_path / "missing")]) == 1


def test_a_chunk_failing_its_crc_ends_the_reading_without_a_traceback(full_bag: tuple[Path, list],
                                                                      tmp_path: Path) -> None:
    """A closed file with one damaged chunk: every chunk before it reads, info says incomplete."""
    folder, messages = full_bag
    copy = tmp_path / "damaged"
    shutil.copytree(folder, copy)
    mcap = copy / "full_0.mcap"
    ends = chunk_ends(mcap)
    middle = len(ends) // 2
    data = bytearray(mcap.read_bytes())
    data[ends[middle][0] - 200: ends[middle][0] - 150] = bytes(50)  # inside chunk `middle`'s compressed data
    mcap.write_bytes(bytes(data))
    read = [deserialize_message(m.data, message_class(m.type_name)) for m in bag.read_messages(copy)]
    assert read == messages[: ends[middle - 1][1]]
    info = bag.bag_info(copy)
    assert not info.complete and info.message_count == len(read)
