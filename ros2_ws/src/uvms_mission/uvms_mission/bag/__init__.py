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

This package does not import rclpy: callers pass serialised CDR bytes in and
get them back out (deserialise them with ``rclpy.serialization`` or with
:func:`decode_messages`, which uses mcap-ros2-support).

Modules: :mod:`~uvms_mission.bag.rosbag2` (profile names, metadata constants,
QoS records), :mod:`~uvms_mission.bag.definitions` (``ros2msg`` definitions),
:mod:`~uvms_mission.bag.cdr` (where a message's CDR bytes end),
:mod:`~uvms_mission.bag.writer`, :mod:`~uvms_mission.bag.reader`,
:mod:`~uvms_mission.bag.recovery`, :mod:`~uvms_mission.bag.cli` and
:mod:`~uvms_mission.bag.errors`.

Command line: ``python -m uvms_mission.bag info BAG`` and
``python -m uvms_mission.bag recover BAG``.
"""

from uvms_mission.bag.cdr import CdrLayout, header_stamp_ns
from uvms_mission.bag.cli import format_info, main
from uvms_mission.bag.definitions import DEFINITION_SEPARATOR, FIELD_LINE, PRIMITIVE_TYPES, message_definition
from uvms_mission.bag.errors import (
    BagConfigurationError,
    BagError,
    BagFormatError,
    BagOutputError,
    CdrLayoutError,
    UnknownMessageTypeError,
)
from uvms_mission.bag.reader import (
    BagInfo,
    BagMessage,
    TopicInfo,
    bag_info,
    decode_messages,
    mcap_file,
    messages_with_schemas,
    read_messages,
)
from uvms_mission.bag.recovery import recover
from uvms_mission.bag.rosbag2 import (
    INFINITE_NANOSECONDS,
    LIBRARY,
    MESSAGE_ENCODING,
    METADATA_FILE,
    METADATA_VERSION,
    NANOSECONDS_PER_SECOND,
    PROFILE,
    ROS_DISTRO,
    ROSBAG2_METADATA_RECORD,
    SCHEMA_ENCODING,
    SERIALIZED_METADATA_KEY,
    STORAGE_IDENTIFIER,
    QosProfileRecord,
    serialize_qos_profiles,
)
from uvms_mission.bag.writer import (
    COMPRESSIONS,
    DEFAULT_CHUNK_SIZE,
    MESSAGE_OVERHEAD,
    METADATA_DUMPER,
    BagWriter,
    check_options,
    create_bag,
    default_bag_name,
    dump_metadata,
)

__all__ = [
    "BagError", "BagConfigurationError", "BagOutputError", "UnknownMessageTypeError", "BagFormatError",
    "CdrLayoutError", "CdrLayout", "header_stamp_ns",
    "PROFILE", "SCHEMA_ENCODING", "MESSAGE_ENCODING", "LIBRARY", "ROS_DISTRO", "METADATA_FILE", "METADATA_VERSION",
    "STORAGE_IDENTIFIER", "ROSBAG2_METADATA_RECORD", "SERIALIZED_METADATA_KEY", "NANOSECONDS_PER_SECOND",
    "INFINITE_NANOSECONDS", "QosProfileRecord", "serialize_qos_profiles",
    "DEFINITION_SEPARATOR", "PRIMITIVE_TYPES", "FIELD_LINE", "message_definition",
    "METADATA_DUMPER", "DEFAULT_CHUNK_SIZE", "COMPRESSIONS", "MESSAGE_OVERHEAD", "check_options", "BagWriter",
    "dump_metadata", "default_bag_name", "create_bag",
    "BagMessage", "TopicInfo", "BagInfo", "mcap_file", "messages_with_schemas", "read_messages", "decode_messages",
    "bag_info",
    "recover",
    "format_info", "main",
]
