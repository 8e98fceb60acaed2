"""What rosbag2 fixes for a bag: MCAP profile names, metadata file and record, offered QoS profiles.

The MCAP file follows the ROS 2 profile as rosbag2's MCAP storage plugin
writes it: header profile ``ros2``, ``ros2msg`` schemas, ``cdr`` channels
with ``offered_qos_profiles`` metadata and a ``rosbag2`` metadata record.
The folder's ``metadata.yaml`` is rosbag2 bag metadata version 9, storage
``mcap``. Times are integer nanoseconds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import yaml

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
NANOSECONDS_PER_SECOND = 1_000_000_000
# rmw's RMW_DURATION_INFINITE; rclpy reports an infinite duration as this many nanoseconds.
INFINITE_NANOSECONDS = 2**63 - 1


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
    """An rmw_time_t mapping (``sec``, ``nsec``); durations beyond infinite are capped at infinite."""
    seconds, rest = divmod(min(nanoseconds, INFINITE_NANOSECONDS), NANOSECONDS_PER_SECOND)
    return {"sec": seconds, "nsec": rest}


def serialize_qos_profiles(profiles: Sequence[QosProfileRecord]) -> str:
    """The ``offered_qos_profiles`` YAML text of a channel: a list of profiles."""
    return yaml.safe_dump([profile.to_yaml() for profile in profiles], sort_keys=False)
