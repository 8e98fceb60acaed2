"""The scene view's recordings read back from a bag: marker positions by stamp, and the URDF's forward kinematics."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np
import pinocchio

from uvms_mission.bag import decode_messages


def recorded_markers(bag: Path) -> dict[int, dict[tuple[str, int], np.ndarray]]:
    """Recorded ``/uvms/scene_markers`` by stamp (ns): (namespace, id) → the marker's position, then its
    points (m), one row each. Every marker of an array has the array's stamp and frame ``world``."""
    out: dict[int, dict[tuple[str, int], np.ndarray]] = {}
    for message, decoded in decode_messages(bag):
        if message.topic == "/uvms/scene_markers":
            (stamp,) = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in decoded.markers}
            assert {m.header.frame_id for m in decoded.markers} == {"world"}
            out[stamp] = {(m.ns, m.id): np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]] +
                                                 [[p.x, p.y, p.z] for p in m.points]) for m in decoded.markers}
    return out


def recorded_description(bag: Path) -> str:
    """The URDF the bag's one ``/robot_description`` message holds."""
    (description,) = [d.data for m, d in decode_messages(bag) if m.topic == "/robot_description"]
    return description


def urdf_positions(description: str, joints: Mapping[str, float], frames: list[str]) -> list[np.ndarray]:
    """World positions (m) of URDF ``frames`` with the joints at ``joints`` (by URDF joint name), by Pinocchio."""
    model = pinocchio.buildModelFromXML(description)
    data = model.createData()
    q = pinocchio.neutral(model)
    for joint_id in range(1, model.njoints):
        value, start = joints[model.names[joint_id]], model.joints[joint_id].idx_q
        continuous = model.joints[joint_id].nq == 2   # a continuous joint is (cos, sin) in Pinocchio
        q[start:start + model.joints[joint_id].nq] = [np.cos(value), np.sin(value)] if continuous else [value]
    pinocchio.framesForwardKinematics(model, data, q)
    return [data.oMf[model.getFrameId(frame)].translation.copy() for frame in frames]
