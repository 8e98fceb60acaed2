"""Suite <-> controller mapping, field by field against hand-computed values (no ROS)."""

from __future__ import annotations

import math

import pytest

from uvms_bridge.config import HardwareChain, parse_bridge_config
from uvms_bridge.mapping import BridgeMapping, FeedbackError, ReferenceMappingError

SPATIAL = HardwareChain("v1", "vehicle_spatial", ("x", "y", "z", "yaw", "pitch", "roll"), (0.0,) * 6)
PLANAR = HardwareChain("v1", "vehicle_planar", ("x", "y", "yaw"), (0.0, 0.0, 0.0))
ARM = HardwareChain("m1", "dh_serial", ("a1", "a2", "a3"), (0.0, 0.0, 0.0), "RRP")
DEG = math.pi / 180.0
S30, C30 = 0.5, math.sqrt(3.0) / 2.0


def vehicle_params(**overrides: object) -> dict[str, object]:
    params: dict[str, object] = {
        "vehicles.v1.world": "ned", "vehicles.v1.body": "frd",
        "vehicles.v1.world_frame_id": "world_ned", "vehicles.v1.body_frame_id": "rov",
        "vehicles.v1.setpoint": "separate", "vehicles.v1.pose_topic": "/pose", "vehicles.v1.twist_topic": "/twist",
        "vehicles.v1.odometry_topic": "/odom",
    }
    params.update({f"vehicles.v1.{k}": v for k, v in overrides.items()})
    return params


def arm_params() -> dict[str, object]:
    return {
        "arms.m1.joint_names": ["jaw", "j1", "j2", "j3"],
        "arms.m1.joints.jaw.fixed": 0.02, "arms.m1.joints.jaw.unit": "m",
        "arms.m1.joints.j1.variable": "a1", "arms.m1.joints.j1.unit": "deg",
        "arms.m1.joints.j1.sign": -1.0, "arms.m1.joints.j1.offset": 90.0,
        "arms.m1.joints.j2.variable": "a2",
        "arms.m1.joints.j3.variable": "a3", "arms.m1.joints.j3.unit": "mm", "arms.m1.joints.j3.offset": 5.0,
        "arms.m1.trajectory_topic": "/jtc", "arms.m1.joint_states_topic": "/joint_states",
    }


def mapping(chains=(SPATIAL,), **params: object) -> BridgeMapping:
    return BridgeMapping(parse_bridge_config(params, chains))


def test_enu_flu_pose_to_ned_frd_setpoint() -> None:
    """ENU yaw 30° (from east towards north) is compass heading 60° in NED; z up 3 m deep is down 3."""
    vehicle = mapping(**vehicle_params()).vehicles[0]
    pose = vehicle.pose_setpoint([1.0, 2.0, -3.0, 30 * DEG, 0.0, 0.0])
    assert pose.frame_id == "world_ned"
    assert pose.position == pytest.approx((2.0, 1.0, 3.0))        # north = y, east = x, down = -z
    assert pose.orientation == pytest.approx((0.0, 0.0, S30, C30))  # yaw 60° about down: (0, 0, sin 30°, cos 30°)


def test_pitch_changes_sign_and_roll_keeps_it_between_flu_and_frd() -> None:
    """Nose-down is +pitch about FLU's left y and -pitch about FRD's right y; starboard-down is +roll in both."""
    from uvms_bridge.frames import euler_from_rotation, rotation_from_quaternion

    vehicle = mapping(**vehicle_params()).vehicles[0]
    pose = vehicle.pose_setpoint([0.0, 0.0, 0.0, 0.0, 0.2, 0.1])   # facing east, nose down 0.2, starboard down 0.1
    yaw, pitch, roll = euler_from_rotation(rotation_from_quaternion(pose.orientation))
    assert (yaw, pitch, roll) == pytest.approx((math.pi / 2, -0.2, 0.1))  # NED: facing east is heading 90°


def test_twist_setpoint_in_world_and_body_axes() -> None:
    q = [0.0, 0.0, -2.0, 0.0, 0.0, 0.0]                              # facing east
    qdot = [1.0, 0.0, 0.5, 0.1, 0.0, 0.0]                            # east 1 m/s, up 0.5 m/s, yaw rate +0.1 (CCW)
    world = mapping(**vehicle_params()).vehicles[0].twist_setpoint(q, qdot)
    assert world.frame_id == "world_ned"
    assert world.linear == pytest.approx((0.0, 1.0, -0.5))           # north 0, east 1, down -0.5
    assert world.angular == pytest.approx((0.0, 0.0, -0.1))          # CCW seen from above is negative about down
    body = mapping(**vehicle_params(twist_frame="body")).vehicles[0].twist_setpoint(q, qdot)
    assert body.frame_id == "rov"
    assert body.linear == pytest.approx((1.0, 0.0, -0.5))            # forward 1, right 0, down -0.5
    assert body.angular == pytest.approx((0.0, 0.0, -0.1))


def test_twist_of_euler_rates_when_rolled() -> None:
    """Rolled 90° (ENU/FLU both sides): a yaw rate is about world z, i.e. about body y."""
    vehicle = mapping(**vehicle_params(world="enu", body="flu", twist_frame="body")).vehicles[0]
    twist = vehicle.twist_setpoint([0.0, 0.0, 0.0, 0.0, 0.0, math.pi / 2], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    assert twist.angular == pytest.approx((0.0, 1.0, 0.0), abs=1e-12)


def test_ned_odometry_to_suite_variables() -> None:
    """Heading 60° NED moving forward 1 m/s and turning right 0.2 rad/s: ENU yaw 30°, (ẋ, ẏ) = (cos 30°, sin 30°)."""
    vehicle = mapping(**vehicle_params()).vehicles[0]
    q, qdot = vehicle.from_odometry("world_ned", "rov", (2.0, 1.0, 3.0), (0.0, 0.0, S30, C30),
                                    (1.0, 0.0, 0.0), (0.0, 0.0, 0.2), previous=[0.0] * 6)
    assert q == pytest.approx([1.0, 2.0, -3.0, 30 * DEG, 0.0, 0.0])
    assert qdot == pytest.approx([C30, S30, 0.0, -0.2, 0.0, 0.0])


def test_odometry_yaw_is_unwrapped_next_to_the_previous_value() -> None:
    vehicle = mapping(**vehicle_params(world="enu", body="flu")).vehicles[0]
    yaw = -179 * DEG   # reported as -179°, the vehicle came from +178°
    q, _ = vehicle.from_odometry("world_ned", "rov", (0, 0, 0), (0, 0, math.sin(yaw / 2), math.cos(yaw / 2)),
                                 (0, 0, 0), (0, 0, 0), previous=[0, 0, 0, 178 * DEG, 0, 0])
    assert q[3] == pytest.approx(181 * DEG)


@pytest.mark.parametrize(("frame_id", "child"), [("map", "rov"), ("world_ned", "base_link")])
def test_odometry_in_other_frames_is_refused(frame_id: str, child: str) -> None:
    vehicle = mapping(**vehicle_params()).vehicles[0]
    with pytest.raises(FeedbackError, match="expected 'world_ned' -> 'rov'"):
        vehicle.from_odometry(frame_id, child, (0, 0, 0), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0), [0.0] * 6)


def test_origin_offset_with_degrees() -> None:
    """Suite world turned 90° (yaw, given in deg) and shifted 10 m east in the controller's ENU world."""
    vehicle = mapping(**vehicle_params(world="enu", body="flu", angle_unit="deg",
                                       **{"origin.x": 10.0, "origin.yaw": 90.0})).vehicles[0]
    pose = vehicle.pose_setpoint([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert pose.position == pytest.approx((10.0, 1.0, 0.0))
    assert pose.orientation == pytest.approx((0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)))
    q, _ = vehicle.from_odometry("world_ned", "rov", pose.position, pose.orientation, (0, 0, 0), (0, 0, 0), [0.0] * 6)
    assert q == pytest.approx([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], abs=1e-12)


def test_planar_vehicle_takes_planar_z() -> None:
    vehicle = mapping((PLANAR,), **vehicle_params(world="enu", body="flu", planar_z=-2.0)).vehicles[0]
    pose = vehicle.pose_setpoint([1.0, 2.0, math.pi / 2])
    assert pose.position == pytest.approx((1.0, 2.0, -2.0))
    assert pose.orientation == pytest.approx((0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)))
    twist = vehicle.twist_setpoint([1.0, 2.0, math.pi / 2], [0.3, -0.1, 0.2])
    assert twist.linear == pytest.approx((0.3, -0.1, 0.0)) and twist.angular == pytest.approx((0.0, 0.0, 0.2))
    q, qdot = vehicle.from_odometry("world_ned", "rov", (1.0, 2.0, -2.0), pose.orientation, (1.0, 0.0, 0.0),
                                    (0.0, 0.0, 0.2), [0.0, 0.0, 0.0])
    assert q == pytest.approx([1.0, 2.0, math.pi / 2]) and qdot == pytest.approx([0.0, 1.0, 0.2], abs=1e-12)


def test_arm_command_units_signs_offsets_and_fixed_joints() -> None:
    arm = mapping((SPATIAL, ARM), **vehicle_params(), **arm_params()).arms[0]
    command = arm.command({"a1": 0.5, "a2": -0.25, "a3": 0.1}, {"a1": 1.0, "a2": 0.5, "a3": -0.02})
    assert command.joint_names == ["jaw", "j1", "j2", "j3"]
    assert command.positions == pytest.approx([0.02, 90.0 - 0.5 * 180 / math.pi, -0.25, 5.0 + 100.0])
    assert command.velocities == pytest.approx([0.0, -180 / math.pi, 0.5, -20.0])
    q, qdot = arm.from_joint_state(["j3", "jaw", "j2", "j1"], [105.0, 0.03, -0.25, 90.0 - 0.5 * 180 / math.pi],
                                   [-20.0, 0.0, 0.5, -180 / math.pi])
    assert q == pytest.approx([0.5, -0.25, 0.1]) and qdot == pytest.approx([1.0, 0.5, -0.02])


def test_arm_feedback_without_a_mapped_joint_is_refused() -> None:
    arm = mapping((SPATIAL, ARM), **vehicle_params(), **arm_params()).arms[0]
    with pytest.raises(FeedbackError, match=r"lack \['j2'\]"):
        arm.from_joint_state(["j1", "j3"], [0.0, 0.0], [])
    q, qdot = arm.from_joint_state(["j1", "j2", "j3"], [90.0, 0.0, 5.0], [])   # no velocities: zero rates
    assert q == pytest.approx([0.0, 0.0, 0.0]) and qdot == [0.0, 0.0, 0.0]


def test_reference_to_every_command() -> None:
    bridge = mapping((SPATIAL, ARM), **vehicle_params(), **arm_params())
    names = ["x", "y", "z", "yaw", "pitch", "roll", "a1", "a2", "a3", "task_x"]
    commands = bridge.commands(names, [1.0, 2.0, -3.0, 30 * DEG, 0, 0, 0.0, 0.0, 0.0, 9.9], [0.0] * 10)
    (_, pose), = commands.poses
    (_, twist), = commands.twists
    (_, arm), = commands.arms
    assert pose.position == pytest.approx((2.0, 1.0, 3.0))
    assert twist.linear == (0.0, 0.0, 0.0)
    assert arm.positions == pytest.approx([0.02, 90.0, 0.0, 5.0])
    with pytest.raises(ReferenceMappingError, match=r"lack \['a3'\]"):
        bridge.commands(names[:8], [0.0] * 8, [])
    with pytest.raises(ReferenceMappingError, match="non-finite"):
        bridge.commands(names, [float("nan")] + [0.0] * 9, [])
