"""ArduSub's guided submode over DDS: one PositionTarget per command keeps it in posvel; two topics make it switch.

Realtime runs (mission + guidance + bridge + fake controller) of the BlueROV2 example. The fake controller
takes every setpoint as ArduSub does (its guided submode from the type mask MAVROS sends) and reports, when
it stops, the submode it is in, the switches between submodes and the targets per submode. With
``setpoint: raw`` every target is position + velocity (posvel, no switch); with ``setpoint: separate`` (the
PoseStamped + TwistStamped pair) ArduSub switches between its position and velocity submodes, which shows
this test can fail.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from support.ros_env import require_built_workspace
from uvms_bridge.realtime_run import RunRecord, run_realtime, share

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
