"""Rigid-body poses as ``geometry_msgs/Pose`` carries them, for code that does not import ROS.

:class:`PoseData` mirrors the message's fields (``position.{x,y,z}`` in m,
``orientation.{x,y,z,w}`` a unit quaternion), so the functions here read a
ROS ``Pose`` and a :class:`PoseData` alike. A pose is the homogeneous
transform ``T = [[R, p], [0, 1]]`` with ``R`` the quaternion's rotation;
Pinocchio does the conversions (``XYZQUATToSE3``, ``SE3ToXYZQUAT``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from uvms_core.errors import UvmsError

QUATERNION_NORM_TOLERANCE = 1e-6   # |‖q‖ − 1| above this: not a rotation (a message, not round-off)


@dataclass(frozen=True)
class PointData:
    """``geometry_msgs/Point``: coordinates in m."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclass(frozen=True)
class QuaternionData:
    """``geometry_msgs/Quaternion``: x, y, z, w (identity by default)."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    w: float = 1.0


@dataclass(frozen=True)
class PoseData:
    """``geometry_msgs/Pose``: position and orientation."""

    position: PointData = PointData()
    orientation: QuaternionData = QuaternionData()


class PoseError(UvmsError, ValueError):
    """A pose that is not a finite rigid transform (non-finite numbers, a quaternion far from unit norm)."""


def pose_from_matrix(transform: np.ndarray) -> PoseData:
    """The pose of a 4×4 rigid transform (its rotation part must be orthonormal)."""
    x, y, z, qx, qy, qz, qw = pin.SE3ToXYZQUAT(pin.SE3(np.asarray(transform, dtype=float))).tolist()
    return PoseData(PointData(x, y, z), QuaternionData(qx, qy, qz, qw))


def matrix_from_pose(pose: Any) -> np.ndarray:
    """The 4×4 transform of ``pose`` (a ROS ``Pose`` or :class:`PoseData`); :class:`PoseError` when it is none."""
    p, q = pose.position, pose.orientation
    numbers = np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w], dtype=float)
    if not np.all(np.isfinite(numbers)):
        raise PoseError(f"pose has non-finite numbers {numbers.tolist()}")
    norm = math.sqrt(float(numbers[3:] @ numbers[3:]))
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise PoseError(f"orientation quaternion has norm {norm:.9g}, not 1")
    numbers[3:] /= norm
    return pin.XYZQUATToSE3(numbers).homogeneous
