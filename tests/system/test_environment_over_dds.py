"""/uvms/environment: obstacle positions from outside move the mission's guards (library and DDS)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
import rclpy

from support.ros_env import REPO, require_built_workspace
from support.suite_runs import job_beside
from uvms_core.scenario import load_scenario
from uvms_mission.bag import decode_messages
from uvms_mission.mission_run import MissionStepper
from uvms_mission.operating_states import OperatingStateError, OperatingStateMachine
from uvms_ros import topics

SCENARIO = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.1.1-obstacle.yaml"
FAR = [20.0, 20.0, 0.0]  # m: nowhere near the arm


def test_a_moved_obstacle_is_where_the_guard_looks() -> None:
    stepper = MissionStepper(load_scenario(SCENARIO))
    stepper.machine.move_obstacle("pillar", FAR)
    states = {stepper.tick(k * stepper.dt).update.states["uvms1"].state for k in range(800)}
    assert states == {"stationary"}  # in the file the pillar is met at 6.33 s
    link = stepper.scene.link_pose("m1:1")[:3, 3]
    assert stepper.signals()["distance:pillar"] == pytest.approx(float(np.linalg.norm(link - FAR)))


def test_bad_obstacle_moves_are_refused() -> None:
    machine = OperatingStateMachine(load_scenario(SCENARIO))
    with pytest.raises(OperatingStateError, match="unknown obstacle 'rock'"):
        machine.move_obstacle("rock", FAR)
    with pytest.raises(OperatingStateError, match="3 finite numbers"):
        machine.move_obstacle("pillar", [1.0, float("nan"), 0.0])
    with pytest.raises(OperatingStateError, match="3 finite numbers"):
        machine.move_obstacle("pillar", [1.0, 2.0])


@pytest.mark.dds
def test_environment_published_before_the_run_moves_the_obstacle_over_dds(tmp_path: Path) -> None:
    """A latched Environment with the pillar far away: the run never enters 'avoiding', and the bag
    records the message. The job runs on the session's domain (``--domain env``) to hear this process."""
    require_built_workspace()
    from geometry_msgs.msg import Point
    from uvms_msgs.msg import Environment

    rclpy.init()
    node = rclpy.create_node("environment_source")
    publisher = node.create_publisher(Environment, topics.ENVIRONMENT, topics.latched_qos())
    publisher.publish(Environment(obstacle_names=["pillar"], obstacle_positions=[Point(x=FAR[0], y=FAR[1], z=FAR[2])]))
    with job_beside(node, SCENARIO, tmp_path) as process:
        deadline = time.monotonic() + 240
        while process.poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)  # serve the latched sample to late subscribers
        output = process.communicate(timeout=30)[0]
    assert process.returncode == 0, output[-3000:]
    states, environment = [], []
    for message, decoded in decode_messages(tmp_path / "bag"):
        if message.topic == "/uvms/operating_state":
            states += [s.state_name for s in decoded.systems]
        elif message.topic == topics.qualified(topics.ENVIRONMENT, ""):
            environment.append((list(decoded.obstacle_names), [[p.x, p.y, p.z] for p in decoded.obstacle_positions]))
    assert states == ["stationary"]
    assert environment == [(["pillar"], [FAR])]
