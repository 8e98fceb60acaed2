"""Command line: ``python -m uvms_mission.bag info BAG`` and ``python -m uvms_mission.bag recover BAG``."""

from __future__ import annotations

import argparse
import sys
from datetime import datetime, timezone
from pathlib import Path

from uvms_mission.bag.errors import BagError
from uvms_mission.bag.reader import BagInfo, bag_info
from uvms_mission.bag.recovery import recover
from uvms_mission.bag.rosbag2 import MESSAGE_ENCODING, NANOSECONDS_PER_SECOND

DESCRIPTION = "rosbag2-compatible MCAP bags: writer, crash-tolerant reader, ``info`` and ``recover``."


def _format_time(nanoseconds: int) -> str:
    """UTC ISO time of ``nanoseconds`` since the epoch, followed by the seconds in parentheses."""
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
    parser = argparse.ArgumentParser(prog="python -m uvms_mission.bag", description=DESCRIPTION)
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
