"""Reading a bag front to back without its index, so a truncated file still yields its complete chunks.

:func:`read_messages` returns the serialised CDR bytes; :func:`decode_messages`
decodes them with mcap-ros2-support; :func:`bag_info` counts topics and times.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO, Iterator

import yaml
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import CRCValidationError, StreamReader
from mcap_ros2.decoder import DecoderFactory
from zstandard import ZstdError

from uvms_mission.bag.errors import BagFormatError
from uvms_mission.bag.rosbag2 import MESSAGE_ENCODING, METADATA_FILE


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: serialised CDR ``data`` and its times in ns."""

    topic: str
    type_name: str
    log_time: int
    publish_time: int
    sequence: int
    data: bytes


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag and how many of its messages were read."""

    name: str
    type_name: str
    offered_qos_profiles: str
    message_count: int


@dataclass(frozen=True)
class BagInfo:
    """What :func:`bag_info` found by reading a bag's MCAP file from start to end."""

    path: Path
    complete: bool
    topics: tuple[TopicInfo, ...]
    start_time: int
    end_time: int

    @property
    def message_count(self) -> int:
        """Messages of every topic."""
        return sum(topic.message_count for topic in self.topics)

    @property
    def duration(self) -> int:
        """Log time between the first and the last message (ns)."""
        return self.end_time - self.start_time


def mcap_file(path: str | Path) -> Path:
    """The MCAP file of a bag folder (the one ``metadata.yaml`` names, else the only one) or ``path``."""
    path = Path(path)
    if path.is_file():
        return path
    if not path.is_dir():
        raise BagFormatError(f"{path} is neither a bag folder nor an MCAP file")
    metadata = path / METADATA_FILE
    if metadata.is_file():
        info = (yaml.safe_load(metadata.read_text(encoding="utf-8")) or {}).get("rosbag2_bagfile_information", {})
        named = [path / name for name in info.get("relative_file_paths", []) if (path / name).is_file()]
        if len(named) == 1:
            return named[0]
    candidates = sorted(path.glob("*.mcap"))
    if len(candidates) != 1:
        raise BagFormatError(f"bag folder {path} holds {len(candidates)} MCAP files, expected one")
    return candidates[0]


class _WholeReads:
    """A binary file whose ``read(n)`` returns n bytes or raises :class:`EndOfFile`.

    mcap's stream reader only notices the end of the file when a read returns
    nothing; a read cut short by a truncation would reach its parsers.
    """

    def __init__(self, file: BinaryIO) -> None:
        self._file = file

    def read(self, length: int) -> bytes:
        """The next ``length`` bytes of the file; :class:`EndOfFile` when fewer remain."""
        data = self._file.read(length)
        if len(data) < length:
            raise EndOfFile()
        return data


def _records(path: Path) -> Iterator[Schema | Channel | Message | Footer]:
    """Schema, channel, message and footer records of ``path`` in file order.

    Reads sequentially without the summary, so a truncated file yields every
    record before the cut (every record of every complete chunk) and stops; a
    chunk that fails its CRC stops the reading the same way.
    The footer comes last, and only when the closing magic follows it.
    """
    footer = None
    with open(path, "rb") as file:
        try:
            for record in StreamReader(_WholeReads(file), validate_crcs=True).records:
                if isinstance(record, Footer):
                    footer = record
                elif isinstance(record, (Schema, Channel, Message)):
                    yield record
        except (McapError, CRCValidationError, ZstdError, RuntimeError):  # lz4 reports corrupt frames as RuntimeError
            return  # truncated or damaged tail: an incomplete or corrupt record or chunk, or no closing magic
    if footer is not None:
        yield footer


def messages_with_schemas(path: str | Path) -> Iterator[tuple[BagMessage, Schema | None]]:
    """Every message of the bag in file order with its channel's schema (None if none was recorded).

    Reads front to back without the index, so a truncated file yields every complete chunk.
    """
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    for record in _records(mcap_file(path)):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            channel = channels[record.channel_id]
            schema = schemas.get(channel.schema_id)
            message = BagMessage(
                topic=channel.topic,
                type_name=schema.name if schema else "",
                log_time=record.log_time,
                publish_time=record.publish_time,
                sequence=record.sequence,
                data=record.data,
            )
            yield message, schema


def read_messages(path: str | Path) -> Iterator[BagMessage]:
    """Every message of a bag folder or MCAP file, in file order; tolerates a truncated file."""
    for message, _schema in messages_with_schemas(path):
        yield message


def decode_messages(path: str | Path) -> Iterator[tuple[BagMessage, Any]]:
    """:func:`read_messages` with each message decoded from its ``ros2msg`` schema (mcap-ros2-support)."""
    factory = DecoderFactory()
    for message, schema in messages_with_schemas(path):
        decoder = factory.decoder_for(MESSAGE_ENCODING, schema)
        if decoder is None:
            raise BagFormatError(f"topic {message.topic} has no ros2msg schema to decode with")
        yield message, decoder(message.data)


def bag_info(path: str | Path) -> BagInfo:
    """Topics, counts and times of a bag, read sequentially (works on a truncated file)."""
    file = mcap_file(path)
    topics: dict[int, tuple[Channel, str]] = {}
    schema_names: dict[int, str] = {}
    counts: Counter[int] = Counter()
    start, end, complete = None, 0, False
    for record in _records(file):
        if isinstance(record, Schema):
            schema_names[record.id] = record.name
        elif isinstance(record, Channel):
            topics[record.id] = (record, schema_names.get(record.schema_id, ""))
        elif isinstance(record, Message):
            counts[record.channel_id] += 1
            start = record.log_time if start is None else min(start, record.log_time)
            end = max(end, record.log_time)
        elif isinstance(record, Footer):
            complete = True
    return BagInfo(
        path=file,
        complete=complete,
        topics=tuple(
            TopicInfo(channel.topic, type_name, channel.metadata.get("offered_qos_profiles", ""), counts[channel_id])
            for channel_id, (channel, type_name) in topics.items()
        ),
        start_time=start or 0,
        end_time=end if start is not None else 0,
    )
