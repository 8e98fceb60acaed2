"""Poses as geometry_msgs/Pose carries them: transform round trips and refused poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms_core.chain_config import GuidanceInputError, runtime_chains
from uvms_core.poses import PointData, PoseData, PoseError, QuaternionData, matrix_from_pose, pose_from_matrix
from uvms_core.reconfiguration import RuntimeChain, mount_poses


def transform(yaw: float, pitch: float, position: tuple[float, float, float]) -> np.ndarray:
    """Rz(yaw) Ry(pitch) with a translation (m)."""
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    out = np.eye(4)
    out[:3, :3] = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    out[:3, 3] = position
    return out


@pytest.mark.parametrize(("yaw", "pitch"), [(0.0, 0.0), (0.7, -0.3), (math.pi, 0.2), (-2.5, 1.4)])
def test_a_transform_survives_the_pose_round_trip(yaw: float, pitch: float) -> None:
    t = transform(yaw, pitch, (1.5, -0.25, 3.0))
    pose = pose_from_matrix(t)
    q = pose.orientation
    assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, abs_tol=1e-12)
    assert (pose.position.x, pose.position.y, pose.position.z) == pytest.approx((1.5, -0.25, 3.0), abs=1e-15)
    assert matrix_from_pose(pose) == pytest.approx(t, abs=1e-12)


def test_a_yaw_is_the_quaternion_about_z() -> None:
    pose = pose_from_matrix(transform(0.5, 0.0, (0.0, 0.0, 0.0)))
    assert (pose.orientation.z, pose.orientation.w) == pytest.approx((math.sin(0.25), math.cos(0.25)), abs=1e-12)


@pytest.mark.parametrize(("pose", "reason"), [
    (PoseData(PointData(math.nan, 0.0, 0.0)), "non-finite"),
    (PoseData(orientation=QuaternionData(0.0, 0.0, 0.0, 2.0)), "norm 2"),
    (PoseData(orientation=QuaternionData(0.0, 0.0, 0.0, 0.0)), "norm 0"),
])
def test_a_pose_that_is_no_rigid_transform_is_refused(pose: PoseData, reason: str) -> None:
    with pytest.raises(PoseError, match=reason):
        matrix_from_pose(pose)


class _Chain:
    """The added-chain fields of an active-chain message."""

    def __init__(self, mounts: list[PoseData]) -> None:
        self.added_chain_names = ["o1"]
        self.added_chain_kinds = ["obstacle"]
        self.added_chain_bases = ["world"]
        self.added_chain_ends = [""]
        self.added_chain_mounts = mounts
        self.variable_names = ["q_o1", "q_o2", "q_o3"]
        self.subchain_of_variable = ["o1", "o1", "o1"]


def test_added_chain_mounts_travel_as_poses_and_arrive_as_the_same_transforms() -> None:
    mount = transform(0.3, 0.0, (2.0, 1.0, 0.0))
    sent = RuntimeChain.with_mount("o1", "obstacle", "world", None, mount, ["q_o1", "q_o2", "q_o3"])
    (received,) = runtime_chains(_Chain(mount_poses([sent])))
    assert received.mount_matrix() == pytest.approx(mount, abs=1e-12)
    assert received.variables == sent.variables


def test_an_added_chain_mount_that_is_no_pose_is_refused_by_guidance() -> None:
    with pytest.raises(GuidanceInputError, match="not a rigid transform.*norm"):
        runtime_chains(_Chain([PoseData(orientation=QuaternionData(0.0, 0.0, 0.0, 3.0))]))
    with pytest.raises(GuidanceInputError, match="1 added chains .* 0 mount poses"):
        runtime_chains(_Chain([]))
