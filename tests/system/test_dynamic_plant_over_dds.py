"""The dynamic plant over DDS: the main job with a scenario whose ``plant.model`` is dynamic.

§7.1.1 in a 0.2 m/s current, through the four nodes, must record the same actual
joints as the library's closed loop (mission, guidance and the same
DynamicPlant without ROS) and show real dynamics: the vehicle drifts from its
reference and the thrusters work against the current.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from support.ros_env import INSTALL, REPO, require_built_workspace
from uvms_bringup.closed_loop import run_closed_loop
from uvms_core.scenario import load_scenario
from uvms_mission.bag import decode_messages
from uvms_sim.dynamics.parameters import scenario_plant_parameters
from uvms_sim.dynamics.plant import DynamicPlant

RUN_SUITE = INSTALL / "uvms_bringup" / "lib" / "uvms_bringup" / "run_suite"
SCENARIO = f"""extends: {REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.1.1.yaml"}
name: "7.1.1, dynamic plant, 0.2 m/s current"
plant:
  model: dynamic
  parameters:
    environment: {{current: {{velocity: [0.2, 0.0, 0.0], ramp_time: 2.0}}}}
"""


@pytest.mark.dds
def test_dynamic_plant_over_dds_equals_the_library_closed_loop(tmp_path: Path) -> None:
    require_built_workspace()
    scenario_file = tmp_path / "current.yaml"
    scenario_file.write_text(SCENARIO)
    run = subprocess.run([str(RUN_SUITE), "--scenario", str(scenario_file), "--output", str(tmp_path / "run"),
                          "--no-review"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert "dynamic plant" in run.stderr, "the sim did not log the dynamic plant"

    joints: dict[int, dict[str, float]] = {}
    complete = {}
    for message, decoded in decode_messages(tmp_path / "run" / "bag"):
        if message.topic == "/uvms/joint_states":
            joints[decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec] = dict(
                zip(decoded.name, decoded.position))
        elif message.topic == "/diagnostics":
            for status in decoded.status:
                if status.message.startswith("run complete"):
                    complete = {kv.key: kv.value for kv in status.values}
    assert "thrust_saturation_times" in complete, "the run-complete diagnostic lacks the saturation record"

    scenario = load_scenario(scenario_file)
    parameters = scenario_plant_parameters(scenario)
    history, plant = run_closed_loop(scenario, lambda built: DynamicPlant(built, parameters))
    step_ns = round(scenario.spec.time.step * 1e9)
    assert sorted(joints) == [k * step_ns for k in range(len(history.t))]
    recorded = np.array([[joints[k * step_ns][v] for v in history.variables] for k in range(len(history.t))])
    assert np.max(np.abs(recorded - history.actual)) <= 1e-9

    # Real dynamics: the current pushes the vehicle off its (stationary) reference by more than a
    # kinematic plant's zero, yet the pose loop holds it within a few mm (docs/dynamic-plant.md: 3.6 mm).
    assert 1e-4 < history.max_vehicle_gap_m < 1e-2
    assert history.max_task_error_m < 1e-2
    assert history.held_ticks == 0
