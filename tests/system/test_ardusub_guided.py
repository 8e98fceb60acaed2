"""ArduSub's guided submode over DDS: one PositionTarget per command keeps it in posvel; two topics make it switch.

Realtime runs (mission + guidance + bridge + fake controller) of the BlueROV2 example. The fake controller
takes every setpoint as ArduSub does (its guided submode from the type mask MAVROS sends) and reports, when
it stops, the submode it is in, the switches between submodes and the targets per submode. With
``setpoint: raw`` every target is position + velocity (posvel, no switch); with ``setpoint: separate`` (the
PoseStamped + TwistStamped pair) ArduSub switches between its position and velocity submodes, which shows
this test can fail. A third test sends the fake controller targets of chosen type masks and reads its
``/diagnostics`` report.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

from support.ros_env import end_probe, require_built_workspace, start
from uvms_bridge.ardusub import IGNORE_PZ, RAW_TYPE_MASK
from uvms_bridge.realtime_run import RunRecord, executable, run_realtime, share

pytestmark = pytest.mark.dds

RATE = 200.0                # Hz, the scenario's step is 5 ms
DURATION = 2.0              # s after the first tick
SCENARIO = "package://uvms_bridge/scenarios/bluerov2_5fn_arm.yaml"
REPORT = re.compile(r"ArduSub guided submodes of v1: (\w+), (\d+) targets, (\d+) switches "
                    r"\(posvel (\d+), position (\d+), velocity (\d+); dropped (\d+)\)")
RAW_LINES = ("        setpoint: raw\n", "        setpoint_topic: /mavros/setpoint_raw/local")
SEPARATE = ("        setpoint: separate\n"
            "        pose_topic: /mavros/setpoint_position/local\n"
            "        twist_topic: /mavros/setpoint_velocity/cmd_vel\n"
            "        twist_frame: world\n")


def submodes(run: RunRecord) -> dict[str, object]:
    """The fake controller's stop report of vehicle v1."""
    for name in ("bridge", "fake_controller"):
        assert run.return_codes[name] == 0, f"{name} exited with {run.return_codes[name]}:\n{run.outputs[name][-3000:]}"
    (found,) = REPORT.findall(run.outputs["fake_controller"]) or [None]
    assert found is not None, f"no submode report:\n{run.outputs['fake_controller'][-3000:]}"
    current, targets, switches, posvel, position, velocity, dropped = found
    return {"current": current, "targets": int(targets), "switches": int(switches), "posvel": int(posvel),
            "position": int(position), "velocity": int(velocity), "dropped": int(dropped)}


def separate_params(tmp_path: Path) -> str:
    """The BlueROV2 example's parameters with the vehicle on setpoint_position/local + setpoint_velocity/cmd_vel."""
    text = Path(share("uvms_bridge", "config/bluerov2_5fn_arm.yaml")).read_text(encoding="utf-8")
    lines = text.splitlines(keepends=True)
    raw = [i for i, line in enumerate(lines) if line.startswith(RAW_LINES)]
    assert len(raw) == 2, "the example no longer has the setpoint lines this test replaces"
    lines[raw[0]:raw[1] + 1] = [SEPARATE]
    path = tmp_path / "bluerov2_separate.yaml"
    path.write_text("".join(lines), encoding="utf-8")
    return str(path)


def test_position_target_keeps_ardusub_in_posvel_at_every_message() -> None:
    require_built_workspace()
    run = run_realtime(SCENARIO, share("uvms_bridge", "config/bluerov2_5fn_arm.yaml"), RATE, 1.5 / RATE, DURATION)
    report = submodes(run)
    print(f"\nsetpoint: raw -> {report}")
    assert report["targets"] >= 20, f"the fake controller got only {report['targets']} targets"
    assert (report["current"], report["switches"], report["dropped"]) == ("posvel", 0, 0)
    assert report["posvel"] == report["targets"], "a target was not position + velocity"
    assert run.references, "guidance never answered"


def test_separate_pose_and_twist_make_ardusub_switch(tmp_path: Path) -> None:
    require_built_workspace()
    run = run_realtime(SCENARIO, separate_params(tmp_path), RATE, 1.5 / RATE, DURATION)
    report = submodes(run)
    print(f"\nsetpoint: separate -> {report}")
    assert report["posvel"] == 0 and report["dropped"] == 0
    assert report["position"] >= 10 and report["velocity"] >= 10
    assert report["switches"] > 0, "two targets per command, yet ArduSub never switched its submode"


def test_the_fake_controller_reports_its_submode_on_diagnostics() -> None:
    """Targets of chosen type masks, straight to the fake controller: its /diagnostics key-values follow them."""
    require_built_workspace()
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from mavros_msgs.msg import PositionTarget

    from uvms_ros import topics

    process = start([executable("uvms_bridge", "fake_controller"), "--ros-args",
                     "-p", f"bridge_params_file:={share('uvms_bridge', 'config/bluerov2_5fn_arm.yaml')}"])
    rclpy.init()
    node = rclpy.create_node("fake_controller_probe")
    reports: list[dict[str, str]] = []

    def on_diagnostics(msg: DiagnosticArray) -> None:
        reports.extend({kv.key: kv.value for kv in s.values} for s in msg.status
                       if s.name == "fake_controller: ardusub v1")

    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, on_diagnostics, topics.live_stream_qos())
    target_pub = node.create_publisher(PositionTarget, "/mavros/setpoint_raw/local", 10)
    # 5 posvel targets, then 1 with z ignored: ArduSub drops the whole position and flies velocity only
    masks = [RAW_TYPE_MASK] * 5 + [RAW_TYPE_MASK | IGNORE_PZ]
    try:
        deadline = time.monotonic() + 40.0
        while time.monotonic() < deadline and process.poll() is None and not target_pub.get_subscription_count():
            rclpy.spin_once(node, timeout_sec=0.05)
        for mask in masks:
            target_pub.publish(PositionTarget(coordinate_frame=PositionTarget.FRAME_LOCAL_NED, type_mask=mask))
            rclpy.spin_once(node, timeout_sec=0.05)
        expected = {"submode": "velocity", "switches": "1", "targets": "6", "targets_posvel": "5",
                    "targets_velocity": "1", "dropped": "0"}
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and not (reports and expected.items() <= reports[-1].items()):
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        output = end_probe(node, process)
    assert reports, f"no submode status on /diagnostics:\n{output[-3000:]}"
    assert expected.items() <= reports[-1].items(), reports[-1]
    assert process.returncode == 0, output
    assert "ArduSub guided submodes of v1: velocity, 6 targets, 1 switches" in output
