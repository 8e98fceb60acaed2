"""Writing a bag: :class:`BagWriter` and :func:`create_bag`.

Each message is kept up to the end its definition gives it
(:mod:`~uvms_mission.bag.cdr`): the bytes
``rclpy.serialization.serialize_message`` returns after a message that ends
in empty arrays are not written. Messages go in compressed chunks (zstd by
default). Every finished chunk is flushed to the operating system and
``metadata.yaml`` is rewritten, so a writer killed mid-run leaves a file
whose complete chunks the reader still returns.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Sequence

import yaml
from mcap.writer import CompressionType, Writer

from uvms_mission.bag.cdr import CdrLayout
from uvms_mission.bag.definitions import message_definition
from uvms_mission.bag.errors import BagConfigurationError, BagOutputError, CdrLayoutError
from uvms_mission.bag.rosbag2 import (
    LIBRARY,
    MESSAGE_ENCODING,
    METADATA_FILE,
    METADATA_VERSION,
    PROFILE,
    ROS_DISTRO,
    ROSBAG2_METADATA_RECORD,
    SCHEMA_ENCODING,
    SERIALIZED_METADATA_KEY,
    STORAGE_IDENTIFIER,
    QosProfileRecord,
    serialize_qos_profiles,
)

# libyaml's emitter when PyYAML was built with it (the PyPI wheels are): metadata.yaml is rewritten
# at every flushed chunk, and the pure-Python emitter took ~2 ms per rewrite.
METADATA_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
DEFAULT_CHUNK_SIZE = 256 * 1024
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
# Per-message bytes a chunk holds besides the payload (message record header and index entry).
MESSAGE_OVERHEAD = 47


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
    layout: CdrLayout | None  # None: a definition the layout cannot walk, messages written as given
    message_count: int = 0


class BagWriter:
    """Writes one rosbag2-profile MCAP file, and its bag's ``metadata.yaml`` if given.

    Use :func:`create_bag` for a new bag folder. Register each topic once
    with :meth:`add_topic` (or :meth:`add_channel`), then :meth:`write` its
    messages; :meth:`close` writes the summary, the ``rosbag2`` metadata
    record and the final ``metadata.yaml``. Chunks close when they hold
    ``chunk_size`` bytes or at :meth:`flush`.

    Args:
        mcap_path: the MCAP file to create (truncated if it exists).
        metadata_path: the ``metadata.yaml`` to keep up to date, or None for none.
        chunk_size: bytes of messages (payload plus :data:`MESSAGE_OVERHEAD` each) that close a chunk.
        compression: chunk compression, a key of :data:`COMPRESSIONS`.
        as_received: the messages are DDS payloads as a subscription received them (the recorder's),
            whose length is what the writer serialised: written as given, not trimmed.
    """

    def __init__(
        self,
        mcap_path: Path,
        metadata_path: Path | None,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compression: str = "zstd",
        as_received: bool = False,
    ) -> None:
        check_options(chunk_size, compression)
        self._as_received = as_received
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
        self._write_file(self._writer.flush)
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
        layout: CdrLayout | None = None
        if not self._as_received:
            try:
                layout = CdrLayout(type_name, definition)
            except CdrLayoutError:
                pass  # a definition the layout cannot walk: its messages are written as given
        self._topics[topic] = _Topic(topic, type_name, offered_qos_profiles, channel_id, layout)

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        """Append one serialised message of a registered topic (times in ns).

        Bytes after the end of the message and its declared padding are not
        written (:meth:`CdrLayout.trim <uvms_mission.bag.cdr.CdrLayout.trim>`).
        """
        entry = self._topics[topic]
        if entry.layout is not None:
            data = entry.layout.trim(data)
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
        self._write_file(self._writer.flush)
        self._pending_bytes = 0
        self._write_metadata_file()

    def close(self) -> None:
        """Finish the MCAP file (summary, indexes, ``rosbag2`` record); idempotent."""
        if self._closed:
            return
        self._closed = True
        self._write_file(self._writer.flush)
        self._writer.add_metadata(
            ROSBAG2_METADATA_RECORD,
            {SERIALIZED_METADATA_KEY: dump_metadata(self.bag_metadata()), "ROS_DISTRO": ROS_DISTRO},
        )
        self._write_file(self._writer.finish)
        self._write_file(self._file.close)
        self._write_metadata_file()

    def _write_file(self, write: Any) -> None:
        """``write()`` to the MCAP file; an OS error (a full disk, say) as :class:`BagOutputError`. The file
        then ends after its last complete chunk or within the one being written: readable up to there."""
        try:
            write()
        except OSError as error:
            raise BagOutputError(f"cannot write {self._mcap_path}: {error.strerror or error}") from None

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


def create_bag(bag_dir: str | Path, chunk_size: int = DEFAULT_CHUNK_SIZE, compression: str = "zstd",
               as_received: bool = False) -> BagWriter:
    """Create the bag folder ``bag_dir`` (must not exist or be empty) and its writer (``as_received``: see
    :class:`BagWriter`)."""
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
    return BagWriter(folder / f"{folder.resolve().name}_0.mcap", folder / METADATA_FILE, chunk_size, compression,
                     as_received)
