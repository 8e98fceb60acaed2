"""The twist servo over DDS: §7.2.1's piece, held by two arms, servoed along world x while the main job runs.

This process publishes ``/uvms/servo_twist`` on every ``/clock`` of the window (so each command is
stamped with the sim time it is sent at) and stops; every check reads the bag: the piece's pose from
the recorded arm joints through grasp r1, grasp r2's circuit closed through the other arm, and the
commands as recorded.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from support.ros_env import REPO, require_built_workspace
from support.suite_runs import job_beside
from uvms_core.kinematics.screws import inverse_transform, pose_error
from uvms_core.scenario import load_scenario
from uvms_core.scene_builder import build_scene
from uvms_mission.bag import decode_messages
from uvms_ros import topics

SCENARIO = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.2.1.yaml"
START, END = 26.0, 28.0       # s of sim time: the scenario's piece rests in x and y from 25 s to 30 s
SPEED = 0.05                  # m/s along world x
TIMEOUT = 0.2                 # s: the mission's servo_timeout (config/mission.yaml)

pytestmark = pytest.mark.dds


def _piece_and_grasp_error(bag: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[float]]:
    """Joint-state times (s), the piece's x, y (m) through arm m1 and grasp r1, grasp r2's closure error
    (max |pose error|, m or rad) through arm m2, and the recorded commands' stamps (s)."""
    built = build_scene(load_scenario(SCENARIO))
    scene = built.scene
    virtual = {v for c in built.scenario.chains if c.virtual for v in c.spec.variables}
    times, piece, grasp, commands = [], [], [], []
    for message, decoded in decode_messages(bag):
        stamp = decoded.header.stamp.sec + decoded.header.stamp.nanosec * 1e-9 if hasattr(decoded, "header") else 0.0
        if message.topic == "/uvms/servo_twist":
            commands.append(stamp)
        if message.topic != "/uvms/joint_states":
            continue
        scene.set_positions({built.scene_name[n]: p for n, p in zip(decoded.name, decoded.position)
                             if n not in virtual})
        r1 = inverse_transform(scene.base_pose("r1")) @ scene.end_pose("r1")   # the grasp, held constant
        r2 = inverse_transform(scene.base_pose("r2")) @ scene.end_pose("r2")
        pose = scene.link_pose("r1") @ inverse_transform(r1)                   # the piece, through arm m1
        times.append(stamp)
        piece.append(pose[:2, 3].copy())
        grasp.append(float(np.abs(pose_error(scene.link_pose("r2"), pose @ r2)).max()))
    return np.array(times), np.array(piece), np.array(grasp), commands


def test_a_twist_moves_the_held_piece_along_it_and_the_servo_holds_when_the_commands_stop(tmp_path: Path) -> None:
    require_built_workspace()
    import rclpy
    from geometry_msgs.msg import TwistStamped
    from rosgraph_msgs.msg import Clock

    rclpy.init()
    node = rclpy.create_node("servo_operator")
    publisher = node.create_publisher(TwistStamped, topics.SERVO_TWIST, 10)

    def on_clock(msg: Clock) -> None:
        now = msg.clock.sec + msg.clock.nanosec * 1e-9
        if START <= now <= END:
            twist = TwistStamped()
            twist.header.stamp, twist.header.frame_id = msg.clock, "world"
            twist.twist.linear.x = SPEED
            publisher.publish(twist)

    node.create_subscription(Clock, topics.CLOCK, on_clock, topics.live_stream_qos())
    with job_beside(node, SCENARIO, tmp_path) as process:
        deadline = time.monotonic() + 240
        while process.poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.001)
        output = process.communicate(timeout=60)[0]
    assert process.returncode == 0, output[-3000:]
    times, piece, grasp, commands = _piece_and_grasp_error(tmp_path / "bag")
    assert commands and START <= commands[0] < START + 0.05 and END - 0.05 < commands[-1] <= END

    def at(t: float) -> np.ndarray:
        return piece[int(np.argmin(np.abs(times - t)))]

    first, last = commands[0], commands[-1]
    # Along the twist at its speed, read once the rate has ramped up (25 ms at 2 m/s², one tick to apply),
    # so that the lag of the recorded joints behind the reference is the same at both ends.
    steady = first + 0.1
    moved = at(last) - at(steady)
    assert moved[0] == pytest.approx(SPEED * (last - steady), rel=0.02), (moved, SPEED * (last - steady))
    assert abs(moved[1]) <= 0.02 * SPEED * (last - steady)
    assert at(last + 1.0)[0] - at(first - 0.01)[0] > SPEED * (last - first)   # and it went on until the timeout
    window = (times >= first) & (times <= last + 1.0)
    assert grasp[window].max() <= 1e-3, grasp[window].max()
    # No command for the timeout: the servo brakes (25 ms at 2 m/s²) and holds.
    held = times > last + TIMEOUT + 0.05
    settled = piece[held & (times < 29.9)]
    assert len(settled) > 100 and np.ptp(settled, axis=0).max() < 1e-6, np.ptp(settled, axis=0)
