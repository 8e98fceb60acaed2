"""Conversions between the suite's plain data and ROS messages shared by its nodes."""

from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, Quaternion

from uvms_core.lockstep import NANOSECONDS_PER_SECOND
from uvms_core.poses import PoseData


def pose_message(pose: PoseData) -> Pose:
    """The ``geometry_msgs/Pose`` of a :class:`~uvms_core.poses.PoseData`."""
    p, q = pose.position, pose.orientation
    return Pose(position=Point(x=p.x, y=p.y, z=p.z), orientation=Quaternion(x=q.x, y=q.y, z=q.z, w=q.w))


def time_message(stamp_ns: int) -> Time:
    """The ``builtin_interfaces/Time`` of ``stamp_ns`` ns."""
    sec, nanosec = divmod(stamp_ns, NANOSECONDS_PER_SECOND)
    return Time(sec=sec, nanosec=nanosec)


def stamp_nanoseconds(stamp: Time) -> int:
    """The ns of a ``builtin_interfaces/Time``."""
    return stamp.sec * NANOSECONDS_PER_SECOND + stamp.nanosec
