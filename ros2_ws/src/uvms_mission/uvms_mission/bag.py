"""rosbag2-compatible MCAP bags: writer, crash-tolerant reader, ``info`` and ``recover``.

A bag is a folder laid out as rosbag2 lays it out::

    <bag>/metadata.yaml      rosbag2 bag metadata (version 9, storage ``mcap``)
    <bag>/<bag>_0.mcap       the messages

The MCAP file follows the ROS 2 profile as rosbag2's MCAP storage plugin
writes it, so Foxglove and ``ros2 bag info`` open it: header profile
``ros2``; one ``ros2msg`` schema per type holding the full message
definition (the type's .msg, then every nested type after a line of 80 ``=``
and ``MSG: pkg/Type``); ``cdr`` channels with ``offered_qos_profiles``
metadata; and a ``rosbag2`` metadata record holding the serialised bag
metadata, written at close.

Messages go in zstd-compressed chunks. Every finished chunk is flushed to the
operating system and ``metadata.yaml`` is rewritten, so a writer killed
mid-run leaves a file whose complete chunks :func:`read_messages` still
returns (it reads sequentially and stops at the truncated tail) and that
:func:`recover` turns back into a complete, indexed bag.

This module does not import rclpy: callers pass serialised CDR bytes in and
get them back out (deserialise them with ``rclpy.serialization`` or with
:func:`decode_messages`, which uses mcap-ros2-support).

Command line: ``python -m uvms_mission.bag info BAG`` and
``python -m uvms_mission.bag recover BAG``.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections import Counter
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, BinaryIO, Iterator, Sequence

import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import CRCValidationError, StreamReader
from zstandard import ZstdError
from mcap.writer import CompressionType, Writer
from mcap_ros2.decoder import DecoderFactory
from uvms_core.errors import UvmsError

PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
LIBRARY = "uvms_mission.bag"
ROS_DISTRO = "jazzy"
METADATA_FILE = "metadata.yaml"
METADATA_VERSION = 9
STORAGE_IDENTIFIER = "mcap"
ROSBAG2_METADATA_RECORD = "rosbag2"
SERIALIZED_METADATA_KEY = "serialized_metadata"
# libyaml's emitter when PyYAML was built with it (the PyPI wheels are): metadata.yaml is rewritten
# at every flushed chunk, and the pure-Python emitter took ~2 ms per rewrite.
METADATA_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
DEFINITION_SEPARATOR = "=" * 80
DEFAULT_CHUNK_SIZE = 256 * 1024
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
# Per-message bytes a chunk holds besides the payload (message record header and index entry).
MESSAGE_OVERHEAD = 47
NANOSECONDS_PER_SECOND = 1_000_000_000
# rmw's RMW_DURATION_INFINITE; rclpy reports an infinite duration as this many nanoseconds.
INFINITE_NANOSECONDS = 2**63 - 1
PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
})
# A field line of a .msg file: type (optionally pkg/ or pkg/msg/ qualified, bounded, array) then name.
FIELD_LINE = re.compile(r"^\s*(?:(\w+)/(?:msg/)?)?(\w+)(?:<=\d+)?(?:\[[^\]]*\])?\s+(\w+)\s*(=)?")


class BagError(UvmsError):
    """Base of every error this module raises."""


class BagConfigurationError(BagError):
    """A writer option is invalid (chunk size, compression)."""


class BagOutputError(BagError):
    """The bag folder cannot be created or written."""


class UnknownMessageTypeError(BagError):
    """A message type name is malformed or its .msg definition is not installed."""


class BagFormatError(BagError):
    """A path is not a bag folder or MCAP file this module can read."""


@dataclass(frozen=True)
class QosProfileRecord:
    """One offered QoS profile as rosbag2 records it (policies by their rmw names)."""

    history: str
    depth: int
    reliability: str
    durability: str
    deadline_ns: int = 0
    lifespan_ns: int = 0
    liveliness: str = "system_default"
    liveliness_lease_duration_ns: int = 0
    avoid_ros_namespace_conventions: bool = False

    def to_yaml(self) -> dict[str, Any]:
        """The mapping rosbag2_storage writes for this profile (metadata version 9)."""
        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": _rmw_time(self.deadline_ns),
            "lifespan": _rmw_time(self.lifespan_ns),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": _rmw_time(self.liveliness_lease_duration_ns),
            "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions,
        }


def _rmw_time(nanoseconds: int) -> dict[str, int]:
    seconds, rest = divmod(min(nanoseconds, INFINITE_NANOSECONDS), NANOSECONDS_PER_SECOND)
    return {"sec": seconds, "nsec": rest}


def serialize_qos_profiles(profiles: Sequence[QosProfileRecord]) -> str:
    """The ``offered_qos_profiles`` YAML text of a channel: a list of profiles."""
    return yaml.safe_dump([profile.to_yaml() for profile in profiles], sort_keys=False)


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


def _split_type_name(type_name: str) -> tuple[str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` → (pkg, Type)."""
    parts = type_name.split("/")
    if (len(parts) == 3 and parts[1] == "msg") or len(parts) == 2:
        package, name = parts[0], parts[-1]
        if package and name:
            return package, name
    raise UnknownMessageTypeError(f"'{type_name}' is not a message type name (pkg/msg/Type)")


def _msg_text(package: str, name: str) -> str:
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError:
        raise UnknownMessageTypeError(f"package '{package}' of type {package}/msg/{name} is not installed") from None
    path = share / "msg" / f"{name}.msg"
    if not path.is_file():
        raise UnknownMessageTypeError(f"no definition of {package}/msg/{name}: {path} does not exist")
    return path.read_text(encoding="utf-8")


def _nested_types(package: str, text: str) -> list[tuple[str, str]]:
    """The non-primitive field types of a .msg text, in order, as (pkg, Type)."""
    nested = []
    for line in text.splitlines():
        match = FIELD_LINE.match(line.split("#", 1)[0])
        if match is None or match.group(4):  # not a field, or a constant
            continue
        field_package, field_type = match.group(1), match.group(2)
        if field_package is None and field_type in PRIMITIVE_TYPES:
            continue
        nested.append((field_package or package, field_type))
    return nested


def message_definition(type_name: str) -> str:
    """The full ``ros2msg`` definition of ``type_name`` as rosbag2 stores it in a schema.

    The type's .msg text, then each nested type (recursively, each once, in
    depth-first order of appearance) after a separator line of 80 ``=`` and a
    ``MSG: pkg/Type`` line. Raises :class:`UnknownMessageTypeError` when a
    definition is not installed.
    """
    root = _split_type_name(type_name)
    root_text = _msg_text(*root)
    seen = {root}
    parts = [root_text]

    def add_dependencies(package: str, text: str) -> None:
        for dependency in _nested_types(package, text):
            if dependency in seen:
                continue
            seen.add(dependency)
            dependency_text = _msg_text(*dependency)
            parts.append(f"{DEFINITION_SEPARATOR}\nMSG: {dependency[0]}/{dependency[1]}\n{dependency_text}")
            add_dependencies(dependency[0], dependency_text)

    add_dependencies(root[0], root_text)
    return "\n".join(part if part.endswith("\n") else part + "\n" for part in parts)


def check_options(chunk_size: int, compression: str) -> None:
    """Raise :class:`BagConfigurationError` unless the writer options are valid."""
    if chunk_size <= 0:
        raise BagConfigurationError(f"chunk size must be positive, got {chunk_size}")
    if compression not in COMPRESSIONS:
        raise BagConfigurationError(f"compression must be one of {sorted(COMPRESSIONS)}, got '{compression}'")


@dataclass
class _Topic:
    name: str
    type_name: str
    offered_qos_profiles: str
    channel_id: int
    message_count: int = 0


class BagWriter:
    """Writes one rosbag2-profile MCAP file, and its bag's ``metadata.yaml`` if given.

    Use :func:`create_bag` for a new bag folder. Register each topic once
    with :meth:`add_topic` (or :meth:`add_channel`), then :meth:`write` its
    messages; :meth:`close` writes the summary, the ``rosbag2`` metadata
    record and the final ``metadata.yaml``. Chunks close when they hold
    ``chunk_size`` bytes or at :meth:`flush`.
    """

    def __init__(
        self,
        mcap_path: Path,
        metadata_path: Path | None,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compression: str = "zstd",
    ) -> None:
        check_options(chunk_size, compression)
        self._mcap_path = Path(mcap_path)
        self._metadata_path = metadata_path
        self._chunk_size = chunk_size
        try:
            self._file = open(self._mcap_path, "wb")
        except OSError as error:
            raise BagOutputError(f"cannot write {self._mcap_path}: {error.strerror}") from None
        # Chunks are closed here (see _pending_bytes), never by mcap's own size check.
        self._writer = Writer(self._file, chunk_size=sys.maxsize, compression=COMPRESSIONS[compression])
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._schemas: dict[tuple[str, bytes], int] = {}
        self._topics: dict[str, _Topic] = {}
        self._pending_bytes = 0
        self._start_time: int | None = None
        self._end_time = 0
        self._closed = False
        self._writer.flush()
        self._write_metadata_file()

    @property
    def path(self) -> Path:
        """The MCAP file being written."""
        return self._mcap_path

    def has_topic(self, topic: str) -> bool:
        """Whether ``topic`` is registered."""
        return topic in self._topics

    def topic_counts(self) -> dict[str, int]:
        """Messages written so far per registered topic."""
        return {name: topic.message_count for name, topic in self._topics.items()}

    def add_topic(self, topic: str, type_name: str, offered_qos_profiles: Sequence[QosProfileRecord]) -> None:
        """Register ``topic`` of ``type_name`` (``pkg/msg/Type``) offered with these profiles."""
        self.add_channel(topic, type_name, message_definition(type_name), serialize_qos_profiles(offered_qos_profiles))

    def add_channel(self, topic: str, type_name: str, definition: str, offered_qos_profiles: str) -> None:
        """Register ``topic`` with an already built definition and QoS YAML text."""
        if topic in self._topics:
            raise ValueError(f"topic {topic} is already registered")
        schema_key = (type_name, definition.encode())
        if schema_key not in self._schemas:
            self._schemas[schema_key] = self._writer.register_schema(type_name, SCHEMA_ENCODING, schema_key[1])
        channel_id = self._writer.register_channel(
            topic, MESSAGE_ENCODING, self._schemas[schema_key], {"offered_qos_profiles": offered_qos_profiles}
        )
        self._topics[topic] = _Topic(topic, type_name, offered_qos_profiles, channel_id)

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        """Append one serialised message of a registered topic (times in ns)."""
        entry = self._topics[topic]
        self._writer.add_message(
            channel_id=entry.channel_id,
            log_time=log_time,
            data=bytes(data),
            publish_time=log_time if publish_time is None else publish_time,
            sequence=entry.message_count,
        )
        entry.message_count += 1
        self._start_time = log_time if self._start_time is None else min(self._start_time, log_time)
        self._end_time = max(self._end_time, log_time)
        self._pending_bytes += len(data) + MESSAGE_OVERHEAD
        if self._pending_bytes >= self._chunk_size:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk, hand the file to the OS and rewrite ``metadata.yaml``.

        Does nothing when no message was written since the last flush.
        """
        if self._pending_bytes == 0:
            return
        self._writer.flush()
        self._pending_bytes = 0
        self._write_metadata_file()

    def close(self) -> None:
        """Finish the MCAP file (summary, indexes, ``rosbag2`` record); idempotent."""
        if self._closed:
            return
        self._closed = True
        self._writer.flush()
        self._writer.add_metadata(
            ROSBAG2_METADATA_RECORD,
            {SERIALIZED_METADATA_KEY: dump_metadata(self.bag_metadata()), "ROS_DISTRO": ROS_DISTRO},
        )
        self._writer.finish()
        self._file.close()
        self._write_metadata_file()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def bag_metadata(self) -> dict[str, Any]:
        """rosbag2's ``metadata.yaml`` content for what was written so far."""
        start = self._start_time or 0
        duration = self._end_time - start if self._start_time is not None else 0
        count = sum(topic.message_count for topic in self._topics.values())
        file_name = self._mcap_path.name
        return {"rosbag2_bagfile_information": {
            "version": METADATA_VERSION,
            "storage_identifier": STORAGE_IDENTIFIER,
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": topic.name,
                        "type": topic.type_name,
                        "serialization_format": MESSAGE_ENCODING,
                        "offered_qos_profiles": yaml.safe_load(topic.offered_qos_profiles) or [],
                        "type_description_hash": "",
                    },
                    "message_count": topic.message_count,
                }
                for topic in self._topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [file_name],
            "files": [{
                "path": file_name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }],
            "custom_data": {},
            "ros_distro": ROS_DISTRO,
        }}

    def _write_metadata_file(self) -> None:
        if self._metadata_path is None:
            return
        temporary = self._metadata_path.with_name(self._metadata_path.name + ".tmp")
        try:
            temporary.write_text(dump_metadata(self.bag_metadata()), encoding="utf-8")
            os.replace(temporary, self._metadata_path)
        except OSError as error:
            raise BagOutputError(f"cannot write {self._metadata_path}: {error.strerror}") from None


def dump_metadata(metadata: dict[str, Any]) -> str:
    """rosbag2 bag metadata as YAML text, keys in rosbag2's order."""
    return yaml.dump(metadata, Dumper=METADATA_DUMPER, sort_keys=False)


def default_bag_name(now: datetime | None = None) -> str:
    """A bag folder name from the UTC time, e.g. ``20261214T053500Z``."""
    return (now or datetime.now(timezone.utc)).strftime("%Y%m%dT%H%M%SZ")


def create_bag(bag_dir: str | Path, chunk_size: int = DEFAULT_CHUNK_SIZE, compression: str = "zstd") -> BagWriter:
    """Create the bag folder ``bag_dir`` (must not exist or be empty) and its writer."""
    check_options(chunk_size, compression)
    folder = Path(bag_dir)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise BagOutputError(f"cannot create bag folder {folder}: {error.strerror}") from None
    if any(folder.iterdir()):
        raise BagOutputError(f"bag folder {folder} exists and is not empty")
    if not os.access(folder, os.W_OK):
        raise BagOutputError(f"bag folder {folder} is not writable")
    return BagWriter(folder / f"{folder.resolve().name}_0.mcap", folder / METADATA_FILE, chunk_size, compression)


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


def recover(path: str | Path, chunk_size: int = DEFAULT_CHUNK_SIZE, compression: str = "zstd") -> BagInfo:
    """Rewrite a bag's (possibly truncated) MCAP file into a complete, indexed one.

    Every message of every complete chunk is kept; the unfinished chunk at a
    truncated tail is lost. The file is replaced atomically and, for a bag
    folder, ``metadata.yaml`` is rewritten with the recovered counts.
    """
    source = mcap_file(path)
    in_folder = Path(path).is_dir() or (source.parent / METADATA_FILE).is_file()
    temporary = source.with_name(source.name + ".recovering")
    writer = BagWriter(temporary, None, chunk_size, compression)
    schemas: dict[int, Schema] = {}
    channels: dict[int, str] = {}
    for record in _records(source):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel) and record.id not in channels:  # the summary repeats channels
            schema = schemas[record.schema_id]
            writer.add_channel(
                record.topic, schema.name, schema.data.decode(), record.metadata.get("offered_qos_profiles", "")
            )
            channels[record.id] = record.topic
        elif isinstance(record, Message):
            writer.write(channels[record.channel_id], record.data, record.log_time, record.publish_time)
    writer.close()
    os.replace(temporary, source)
    if in_folder:
        metadata = dump_metadata(writer.bag_metadata())
        (source.parent / METADATA_FILE).write_text(metadata, encoding="utf-8")
    return bag_info(source)


def _format_time(nanoseconds: int) -> str:
    stamp = datetime.fromtimestamp(nanoseconds / NANOSECONDS_PER_SECOND, timezone.utc)
    return f"{stamp.isoformat()} ({nanoseconds / NANOSECONDS_PER_SECOND:.9f})"


def format_info(info: BagInfo) -> str:
    """``ros2 bag info``-like text of :func:`bag_info`'s result."""
    lines = [
        f"Files:             {info.path}",
        f"Complete:          {'yes' if info.complete else 'no (truncated: run recover)'}",
        f"Duration:          {info.duration / NANOSECONDS_PER_SECOND:.9f}s",
        f"Start:             {_format_time(info.start_time)}",
        f"End:               {_format_time(info.end_time)}",
        f"Messages:          {info.message_count}",
        "Topic information:",
    ]
    lines += [
        f"  Topic: {topic.name} | Type: {topic.type_name} | Count: {topic.message_count} | "
        f"Serialization Format: {MESSAGE_ENCODING}"
        for topic in info.topics
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m uvms_mission.bag {info,recover} BAG``."""
    parser = argparse.ArgumentParser(prog="python -m uvms_mission.bag", description=__doc__.split("\n", 1)[0])
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("info", help="topics, counts and times of a bag").add_argument("bag", type=Path)
    recovering = commands.add_parser("recover", help="rewrite a truncated bag into a complete, indexed one")
    recovering.add_argument("bag", type=Path)
    arguments = parser.parse_args(argv)
    try:
        if arguments.command == "info":
            print(format_info(bag_info(arguments.bag)))
        else:
            before = bag_info(arguments.bag)
            after = recover(arguments.bag)
            print(f"recovered {after.message_count} messages of {len(after.topics)} topics into {after.path}"
                  f" (was {'complete' if before.complete else 'truncated'})")
    except BagError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
