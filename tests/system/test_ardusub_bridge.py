"""The bridge over DDS in ``setpoint: raw``: one PositionTarget field by field, and the pitch warning once.

The BlueROV2 example's parameters with a scenario that plans the vehicle's pitch (q_v5): ArduSub's guided
mode holds pitch level, so the bridge warns once, at start-up (a WARN line and a /diagnostics status), and
not again for references that carry that pitch.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from support.ros_env import INSTALL, end_probe, require_built_workspace, start
from uvms_bridge.realtime_run import share

pytestmark = pytest.mark.dds

BRIDGE = INSTALL / "uvms_bridge" / "lib" / "uvms_bridge" / "bridge_node"
HELD_PITCH = "  q_v5: {generator: const}"
PLANNED_PITCH = "  q_v5: {generator: linear_poly, relative: true, times: [0.0, 4.0], positions: [0.0, 0.2]}"
WARNING = "holds pitch and roll level"
NAMES = ["q_v1", "q_v2", "q_v3", "q_v4", "q_v5", "q_v6", "q_m1", "q_m2", "q_m3", "q_m4"]


def pitch_scenario(tmp_path: Path) -> Path:
    text = Path(share("uvms_bridge", "scenarios/bluerov2_5fn_arm.yaml")).read_text(encoding="utf-8")
    assert text.count(HELD_PITCH) == 1, "the example scenario no longer holds q_v5 const"
    path = tmp_path / "bluerov2_planned_pitch.yaml"
    path.write_text(text.replace(HELD_PITCH, PLANNED_PITCH), encoding="utf-8")
    return path


def test_position_target_fields_and_one_pitch_warning(tmp_path: Path) -> None:
    require_built_workspace()
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from mavros_msgs.msg import PositionTarget
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    from uvms_ros import topics

    # The probe stands in for guidance: the bridge takes references from it alone (uvms_ros.authority).
    process = start([str(BRIDGE), "--ros-args", "--params-file", share("uvms_bridge", "config/bluerov2_5fn_arm.yaml"),
                     "-p", f"scenario:={pitch_scenario(tmp_path)}",
                     "-p", "reference_joint_states_owner:=raw_bridge_probe",
                     # feedback from this probe's loop, not at ArduSub's 50 Hz: fresh for 1 s, so the clock runs
                     "-p", "vehicles.v1.feedback_timeout:=1.0", "-p", "arms.m1.feedback_timeout:=1.0"])
    rclpy.init()
    node = rclpy.create_node("raw_bridge_probe")
    targets: list[PositionTarget] = []
    diagnostics: list[DiagnosticArray] = []
    node.create_subscription(PositionTarget, "/mavros/setpoint_raw/local", targets.append, 10)
    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, diagnostics.append, topics.stream_qos())
    actual: list[JointState] = []   # the bridge's q_a: its ticks, whose stamps the references carry
    node.create_subscription(JointState, topics.JOINT_STATES, actual.append, topics.live_stream_qos())
    # The example parameters sequence guidance's q_a: the clock starts once guidance's input is subscribed too.
    node.create_subscription(JointState, "/uvms/joint_states_sequenced", lambda _m: None, topics.live_stream_qos())
    odometry_pub = node.create_publisher(Odometry, "/mavros/local_position/odom", 10)
    joints_pub = node.create_publisher(JointState, "/joint_states", 10)
    reference_pub = node.create_publisher(JointState, topics.REFERENCE_JOINT_STATES, topics.stream_qos())
    odometry = Odometry()
    odometry.header.frame_id, odometry.child_frame_id = "map", "base_link"
    odometry.pose.pose.orientation.w = 1.0
    joints = JointState(name=["axis_e", "axis_d", "axis_c", "axis_b", "axis_a"], position=[0.0] * 5,
                        velocity=[0.0] * 5)

    def warnings() -> list[str]:
        return [s.message for d in diagnostics for s in d.status if WARNING in s.message]

    def spin_until(predicate, timeout: float, references: int = 0) -> bool:
        deadline = time.monotonic() + timeout
        sent = 0
        while time.monotonic() < deadline and process.poll() is None:
            odometry_pub.publish(odometry)
            joints_pub.publish(joints)
            if sent < references and reference_pub.get_subscription_count() and actual:
                pitch = 0.1 + 0.001 * sent          # planned pitch, well beyond the tolerance
                reference = JointState(name=NAMES, position=[1.0, 2.0, -3.0, 0.5, pitch, 0.0, 0.0, 0.6, 1.4, 0.0],
                                       velocity=[0.1, 0.2, -0.3, 0.05, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0])
                reference.header.stamp = actual[-1].header.stamp   # within the bridge's clock window
                reference_pub.publish(reference)
                sent += 1
            rclpy.spin_once(node, timeout_sec=0.05)
            if predicate() and sent >= references:
                return True
        return predicate()

    try:
        assert spin_until(lambda: warnings(), 40.0), f"no pitch warning on /diagnostics (exit {process.poll()})"
        assert spin_until(lambda: len(targets) >= 10, 20.0, references=10), \
            (f"{len(targets)} PositionTargets, {len(actual)} ticks of the bridge",
             [s.message for d in diagnostics for s in d.status][-5:])
        target = targets[0]
        assert (target.header.frame_id, target.coordinate_frame, target.type_mask) == ("map", 1, 448)
        assert target.coordinate_frame == PositionTarget.FRAME_LOCAL_NED
        assert target.type_mask == PositionTarget.IGNORE_AFX | PositionTarget.IGNORE_AFY | PositionTarget.IGNORE_AFZ
        assert [target.position.x, target.position.y, target.position.z] == pytest.approx([1.0, 2.0, -3.0])
        assert [target.velocity.x, target.velocity.y, target.velocity.z] == pytest.approx([0.1, 0.2, -0.3])
        assert (target.yaw, target.yaw_rate) == pytest.approx((0.5, 0.05), abs=1e-6)   # float32 fields
    finally:
        output = end_probe(node, process)
    assert process.returncode == 0, output
    assert len(warnings()) == 1, warnings()
    assert "q_v5 planned by a linear_poly generator" in warnings()[0]
    logged = [line for line in output.splitlines() if WARNING in line]
    assert len(logged) == 1 and "WARN" in logged[0], output[-3000:]
