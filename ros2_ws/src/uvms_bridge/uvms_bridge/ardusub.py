"""ArduSub's guided mode as MAVROS feeds it: type masks, the submode one target selects, switch counts (no rclpy).

MAVROS turns each setpoint message into one ``SET_POSITION_TARGET_LOCAL_NED``
whose ``type_mask`` says which fields the vehicle ignores (the bits of
``mavros_msgs/PositionTarget``):

- ``setpoint_raw/local`` (``PositionTarget``): the mask the sender sets; the
  bridge sends :data:`RAW_TYPE_MASK` (position, velocity, yaw and yaw rate;
  acceleration/force ignored);
- ``setpoint_position/local`` (``PoseStamped``): :data:`POSE_TYPE_MASK`
  (position and yaw only);
- ``setpoint_velocity/cmd_vel`` (``TwistStamped``): :data:`TWIST_TYPE_MASK`
  (velocity and yaw rate only).

ArduSub (``GCS_MAVLINK_Sub``, ``MAV_FRAME_LOCAL_NED``) reads a vector as
ignored when *any* of its bits is set, and picks the guided submode from what
is left (:func:`guided_submode`): position and velocity → ``posvel``
(position with velocity feed-forward), position only → ``position`` (the WP
controller), velocity only → ``velocity``; any other mix (or no acceleration
bit set) is dropped. So a partial mask (say, ignore z of a planar vehicle)
drops the whole position: the bridge never sends one, and commands a planar
vehicle's ``z = planar_z``, ``vz = 0`` (depth held). Every change of submode
restarts ArduSub's position controller; :class:`SubmodeLog` counts them.

ArduSub's guided mode holds roll and pitch level: :func:`level_rotation` is
the attitude it flies for a heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# type_mask bits of mavros_msgs/PositionTarget (MAVLink POSITION_TARGET_TYPEMASK)
IGNORE_PX, IGNORE_PY, IGNORE_PZ = 1, 2, 4
IGNORE_VX, IGNORE_VY, IGNORE_VZ = 8, 16, 32
IGNORE_AFX, IGNORE_AFY, IGNORE_AFZ = 64, 128, 256
FORCE = 512
IGNORE_YAW, IGNORE_YAW_RATE = 1024, 2048
FRAME_LOCAL_NED = 1          # coordinate_frame MAVROS expects on setpoint_raw/local (it converts from ENU)

POSITION_BITS = IGNORE_PX | IGNORE_PY | IGNORE_PZ
VELOCITY_BITS = IGNORE_VX | IGNORE_VY | IGNORE_VZ
ACCELERATION_BITS = IGNORE_AFX | IGNORE_AFY | IGNORE_AFZ
RAW_TYPE_MASK = ACCELERATION_BITS                                       # 448: posvel with yaw and yaw rate
POSE_TYPE_MASK = VELOCITY_BITS | ACCELERATION_BITS | IGNORE_YAW_RATE   # 2552: MAVROS setpoint_position
TWIST_TYPE_MASK = POSITION_BITS | ACCELERATION_BITS | IGNORE_YAW       # 1479: MAVROS setpoint_velocity

SUBMODES = ("posvel", "position", "velocity")


def guided_submode(type_mask: int) -> str | None:
    """The guided submode ArduSub enters for a target with ``type_mask``; None: the target is dropped."""
    position = not type_mask & POSITION_BITS
    velocity = not type_mask & VELOCITY_BITS
    if not type_mask & ACCELERATION_BITS:
        return None  # an acceleration target: ArduSub's guided mode has no such submode
    if position and velocity:
        return "posvel"
    if position:
        return "position"
    if velocity:
        return "velocity"
    return None


@dataclass(frozen=True)
class GuidedTarget:
    """What one target asks of the vehicle (controller world frame; None: ignored by its type mask)."""

    submode: str
    position: np.ndarray | None      # m
    velocity: np.ndarray | None      # m/s
    yaw: float | None                # rad, heading of the body x axis about the world z axis
    yaw_rate: float | None           # rad/s about the world z axis


def guided_target(type_mask: int, position: np.ndarray, velocity: np.ndarray, yaw: float,
                  yaw_rate: float) -> GuidedTarget | None:
    """The :class:`GuidedTarget` ArduSub takes from a target's fields (None when it drops the target)."""
    submode = guided_submode(type_mask)
    if submode is None:
        return None
    return GuidedTarget(submode,
                        np.asarray(position, dtype=float) if submode != "velocity" else None,
                        np.asarray(velocity, dtype=float) if submode != "position" else None,
                        None if type_mask & IGNORE_YAW else float(yaw),
                        None if type_mask & IGNORE_YAW_RATE else float(yaw_rate))


def heading(rotation: np.ndarray) -> float:
    """Yaw (rad) of a body-to-world rotation: the angle of the body x axis about the world z axis."""
    return math.atan2(float(rotation[1, 0]), float(rotation[0, 0]))


def level_rotation(yaw: float, world: str, body: str) -> np.ndarray:
    """The body-to-world rotation with heading ``yaw`` and roll = pitch = 0 (body z along world ±z).

    ``world`` ``enu``/``ned`` and ``body`` ``flu``/``frd``: the body z axis points up in ``flu``, down in
    ``frd``; it is the world z axis when both agree (``enu``/``flu``, ``ned``/``frd``), else its opposite.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    flip = 1.0 if (world == "enu") == (body == "flu") else -1.0
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.diag([1.0, flip, flip])


@dataclass
class SubmodeLog:
    """The guided submode of each target in turn: the current one, the switches between them, counts."""

    current: str | None = None
    switches: int = 0
    dropped: int = 0
    counts: dict[str, int] = field(default_factory=lambda: {s: 0 for s in SUBMODES})

    def add(self, submode: str | None) -> bool:
        """Count one target of ``submode`` (None: dropped); True when it switched from another submode."""
        if submode is None:
            self.dropped += 1
            return False
        self.counts[submode] += 1
        switched = self.current is not None and submode != self.current
        self.switches += switched
        self.current = submode
        return switched

    def summary(self) -> str:
        """``posvel, 812 targets, 0 switches (posvel 812, position 0, velocity 0; dropped 0)``."""
        total = sum(self.counts.values())
        counts = ", ".join(f"{s} {n}" for s, n in self.counts.items())
        return f"{self.current or 'none'}, {total} targets, {self.switches} switches ({counts}; dropped {self.dropped})"

    def values(self) -> dict[str, str]:
        """Key-values for /diagnostics: ``submode``, ``switches``, ``targets``, ``dropped``, one per submode."""
        return {"submode": self.current or "none", "switches": str(self.switches),
                "targets": str(sum(self.counts.values())), "dropped": str(self.dropped),
                **{f"targets_{s}": str(n) for s, n in self.counts.items()}}
