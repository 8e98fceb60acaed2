"""Turning a truncated bag back into a complete, indexed one."""

from __future__ import annotations

import os
from pathlib import Path

from mcap.records import Channel, Message, Schema

from uvms_mission.bag.reader import BagInfo, _records, bag_info, mcap_file
from uvms_mission.bag.rosbag2 import METADATA_FILE
from uvms_mission.bag.writer import DEFAULT_CHUNK_SIZE, BagWriter, dump_metadata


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
