"""The bridge executable over DDS: start-up errors, message types, frames, units and QoS field by field."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest

from support.ros_env import INSTALL, end_probe, require_built_workspace, start

pytestmark = pytest.mark.dds

HERE = Path(__file__).resolve().parent
PARAMS = HERE / "ned_frd_params.yaml"
BRIDGE = INSTALL / "uvms_bridge" / "lib" / "uvms_bridge" / "bridge_node"
DEG = 180.0 / math.pi
S30, C30 = 0.5, math.sqrt(3.0) / 2.0


@pytest.fixture(autouse=True)
def built_workspace() -> None:
    """Every process of these tests runs on the session's domain (tests/conftest.py), reserved for it."""
    require_built_workspace()


def run_to_exit(*args: str) -> tuple[int, str]:
    process = start([str(BRIDGE), "--ros-args", *args])
    output, _ = process.communicate(timeout=60)
    return process.returncode, output


def test_wrong_frame_on_the_command_line_is_one_fatal_line_and_exit_2() -> None:
    code, output = run_to_exit("--params-file", str(PARAMS), "-p", "vehicles.v1.world:=nwu")
    assert code == 2, output
    fatal = [line for line in output.splitlines() if "FATAL" in line]
    assert len(fatal) == 1, output
    assert fatal[0].endswith("bad parameters: command line (-p vehicles.v1.world:=...): vehicles.v1.world: 'nwu' is "
                             "not a world frame convention (use one of: enu, ned)")
    assert "Traceback" not in output


def test_missing_joint_in_the_file_names_file_line_and_joint(tmp_path: Path) -> None:
    lines = PARAMS.read_text().splitlines()
    params = tmp_path / "missing_joint.yaml"
    params.write_text("\n".join(line for line in lines if "wrist: {variable" not in line) + "\n")
    joints_line = lines.index("        joints:") + 1
    code, output = run_to_exit("--params-file", str(params))
    assert code == 2, output
    assert f"bad parameters: {params}:{joints_line}: arms.m1.joints: controller joint 'wrist' of arms.m1.joint_names " \
           f"has no entry arms.m1.joints.wrist (give 'variable' or 'fixed')" in output
    assert "Traceback" not in output


def test_feedback_and_references_are_converted_field_by_field() -> None:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from nav_msgs.msg import Odometry
    from rclpy.qos import ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory

    from uvms_ros import topics

    # The probe stands in for guidance: the bridge takes references from it alone (uvms_ros.authority).
    process = start([str(BRIDGE), "--ros-args", "--params-file", str(PARAMS),
                     "-p", "reference_joint_states_owner:=bridge_probe"])
    rclpy.init()
    node = rclpy.create_node("bridge_probe")
    got: dict[str, list] = {k: [] for k in ("actual", "pose", "twist", "trajectory", "forward", "diagnostics")}
    node.create_subscription(JointState, topics.JOINT_STATES, got["actual"].append, topics.live_stream_qos())
    node.create_subscription(PoseStamped, "/rov/pose_setpoint", got["pose"].append, 10)
    node.create_subscription(TwistStamped, "/rov/twist_setpoint", got["twist"].append, 10)
    node.create_subscription(JointTrajectory, "/arm/joint_trajectory", got["trajectory"].append, 10)
    node.create_subscription(Float64MultiArray, "/arm/commands", got["forward"].append, 10)
    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, got["diagnostics"].append, topics.live_stream_qos())
    odometry_pub = node.create_publisher(Odometry, "/rov/odometry", 10)
    joints_pub = node.create_publisher(JointState, "/arm/joint_states", 10)
    reference_pub = node.create_publisher(JointState, topics.REFERENCE_JOINT_STATES, topics.stream_qos())

    # NED/FRD odometry: 2 m north, 1 m east, 3 m down, heading 60°, forward 1 m/s, turning right 0.2 rad/s.
    odometry = Odometry()
    odometry.header.frame_id, odometry.child_frame_id = "world_ned", "rov_frd"
    p, o = odometry.pose.pose.position, odometry.pose.pose.orientation
    p.x, p.y, p.z = 2.0, 1.0, 3.0
    o.x, o.y, o.z, o.w = 0.0, 0.0, S30, C30
    odometry.twist.twist.linear.x, odometry.twist.twist.angular.z = 1.0, 0.2
    # Arm in controller units: base deg, sign -1, offset 90; shoulder deg; elbow rad, sign -1; wrist rad, offset 0.5.
    joints = JointState(name=["wrist", "elbow", "shoulder", "base", "jaw"],
                        position=[0.7, -1.0, 0.25 * DEG, 90.0 - 0.5 * DEG, 10.0], velocity=[0.0] * 5)

    def spin_until(predicate, timeout: float, feed: bool = True) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and process.poll() is None:
            if feed:
                odometry_pub.publish(odometry)
                joints_pub.publish(joints)
            rclpy.spin_once(node, timeout_sec=0.05)
            if predicate():
                return True
        return predicate()

    try:
        assert spin_until(lambda: len(got["actual"]) >= 3, 40.0), f"no /uvms/joint_states (exit {process.poll()})"
        first, second = got["actual"][0], got["actual"][1]
        assert list(first.name) == ["q_v1", "q_v2", "q_v3", "q_v4", "q_v5", "q_v6", "q_m1", "q_m2", "q_m3", "q_m4"]
        assert list(first.position) == pytest.approx([1.0, 2.0, -3.0, math.pi / 6, 0.0, 0.0, 0.5, 0.25, 1.0, 0.2])
        assert list(first.velocity[:6]) == pytest.approx([C30, S30, 0.0, -0.2, 0.0, 0.0])
        assert (first.header.stamp.sec, first.header.stamp.nanosec) == (0, 0)           # t_0
        assert (second.header.stamp.sec, second.header.stamp.nanosec) == (0, 5_000_000)  # t_1 = Δt of the scenario

        # The QoS the docs promise: reliable commands, best-effort feedback subscriptions.
        (pose_info,) = node.get_publishers_info_by_topic("/rov/pose_setpoint")
        assert pose_info.qos_profile.reliability == ReliabilityPolicy.RELIABLE
        (odometry_sub,) = node.get_subscriptions_info_by_topic("/rov/odometry")
        assert odometry_sub.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT

        reference = JointState(
            name=["q_v1", "q_v2", "q_v3", "q_v4", "q_v5", "q_v6", "q_m1", "q_m2", "q_m3", "q_m4", "q_t1"],
            position=[1.0, 2.0, -3.0, math.pi / 6, 0.0, 0.0, 0.5, 0.25, 1.0, 0.2, 7.0],
            velocity=[1.0, 0.0, 0.5, 0.1, 0.0, 0.0, 0.1, 0.2, 0.3, 0.4, 0.0])
        # Forwarded while the feedback is fresh and stamped with a tick the bridge published (its clock window).
        reference.header.stamp = got["actual"][-1].header.stamp
        reference_pub.publish(reference)
        assert spin_until(lambda: all(got[k] for k in ("pose", "twist", "trajectory", "forward")), 10.0), \
            [s.message for d in got["diagnostics"] for s in d.status]
        pose, twist = got["pose"][0], got["twist"][0]
        trajectory, forward = got["trajectory"][0], got["forward"][0]
        assert pose.header.frame_id == "world_ned" and pose.header.stamp.sec > 0
        assert [pose.pose.position.x, pose.pose.position.y, pose.pose.position.z] == pytest.approx([2.0, 1.0, 3.0])
        q = pose.pose.orientation
        assert [q.x, q.y, q.z, q.w] == pytest.approx([0.0, 0.0, S30, C30])
        # ENU (east 1, up 0.5, yaw rate 0.1) in FRD axes of a heading-60° body: forward, right, down.
        assert twist.header.frame_id == "rov_frd"
        assert [twist.twist.linear.x, twist.twist.linear.y, twist.twist.linear.z] == pytest.approx([C30, S30, -0.5])
        assert [twist.twist.angular.x, twist.twist.angular.y, twist.twist.angular.z] == pytest.approx([0.0, 0.0, -0.1])
        expected = [12.5, 90.0 - 0.5 * DEG, 0.25 * DEG, -1.0, 0.7]
        assert list(trajectory.joint_names) == ["jaw", "base", "shoulder", "elbow", "wrist"]
        assert (trajectory.header.stamp.sec, trajectory.header.stamp.nanosec) == (0, 0)   # start at once
        (point,) = trajectory.points
        assert list(point.positions) == pytest.approx(expected)
        assert list(point.velocities) == pytest.approx([0.0, -0.1 * DEG, 0.2 * DEG, -0.3, 0.4])
        assert (point.time_from_start.sec, point.time_from_start.nanosec) == (1, 250_000_000)
        assert list(forward.data) == pytest.approx(expected)

        # Odometry in another frame is refused, and says why.
        odometry.header.frame_id = "map"
        odometry_pub.publish(odometry)

        def refused() -> bool:
            return any("feedback refused: odometry on /rov/odometry is in frames 'map' -> 'rov_frd', expected "
                       "'world_ned' -> 'rov_frd'" in s.message for d in got["diagnostics"] for s in d.status)
        assert spin_until(refused, 10.0, feed=False)
    finally:
        output = end_probe(node, process)
    assert process.returncode == 0, output
    assert "Traceback" not in output
