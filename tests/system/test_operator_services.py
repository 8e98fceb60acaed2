"""Operator hold and resume: the mission's services stop the task smoothly and go on where it stopped."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from support.ros_env import REPO, require_built_workspace
from support.suite_runs import job_beside
from uvms_core.scenario import load_scenario
from uvms_mission.bag import decode_messages
from uvms_mission.mission_core import MissionSupervisor
from uvms_mission.trajectories import LinearPoly
from uvms_ros import topics

SCENARIO = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.1.1.yaml"
HOLD_AT, RESUME_AT = 4.0, 6.0   # s of sim time the test asks at (the mission applies them at its next tick)


def _path(x0: float) -> LinearPoly:
    """§7.1.1's q_t1 (m) from ``x0``: 2.2 m out and back twice, a rest-to-rest quintic per 8-s leg."""
    return LinearPoly([0.0, 8.0, 16.0, 24.0, 32.0], [x0 + d for d in (0.0, 2.2, 0.0, 2.2, 0.0)])


def test_the_supervisor_samples_the_held_task_and_the_resumed_one() -> None:
    supervisor = MissionSupervisor(load_scenario(SCENARIO))
    step_ns = 10_000_000
    at = {k: supervisor.samples([k * step_ns])[0] for k in (400, 450, 700)}
    assert supervisor.hold(4.0) and not supervisor.hold(4.0)
    index = at[400].names.index("q_t1")
    held = [supervisor.samples([k * step_ns])[0] for k in (400, 450, 700)]
    assert held[0].positions[index] == pytest.approx(at[400].positions[index])     # no jump at the hold
    assert held[1].positions[index] == held[2].positions[index]                     # at rest from 4.1 s
    assert held[1].velocities[index] == 0.0 and held[1].revision == at[400].revision
    assert supervisor.resume(7.0) and not supervisor.resume(7.0)
    later = supervisor.samples([900 * step_ns])[0]
    path = _path(supervisor.built.positions()["q_t1"])
    assert later.positions[index] == pytest.approx(path.at(9.0 - 3.0).position, abs=1e-9)


def _operator() -> tuple[Any, list[float]]:
    """An rclpy node ``operator`` (rclpy initialised here) and the sim time it reads from ``/clock``
    (``now[0]``, s)."""
    require_built_workspace()
    import rclpy
    from rosgraph_msgs.msg import Clock

    rclpy.init()
    node = rclpy.create_node("operator")
    now = [0.0]
    node.create_subscription(Clock, topics.CLOCK, lambda m: now.__setitem__(0, m.clock.sec + m.clock.nanosec * 1e-9),
                             topics.live_stream_qos())
    return node, now


@pytest.mark.dds
def test_hold_and_resume_over_dds_stop_the_arm_and_go_on_where_it_stopped(tmp_path: Path) -> None:
    """The main job on the session's domain (``--domain env``); this process calls the services at
    sim times it reads from ``/clock``."""
    import rclpy
    from std_srvs.srv import Trigger

    node, now = _operator()
    hold, resume = (node.create_client(Trigger, name) for name in (topics.HOLD_SERVICE, topics.RESUME_SERVICE))
    answers = []
    with job_beside(node, SCENARIO, tmp_path) as process:
        deadline = time.monotonic() + 240
        for client, at in ((hold, HOLD_AT), (resume, RESUME_AT)):
            while now[0] < at and process.poll() is None and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.01)
            future = client.call_async(Trigger.Request())
            rclpy.spin_until_future_complete(node, future, timeout_sec=30)
            answers.append(future.result())
        twice = resume.call_async(Trigger.Request())   # the resume asked for is not applied yet: refused
        rclpy.spin_until_future_complete(node, twice, timeout_sec=30)
        output = process.communicate(timeout=240)[0]
    assert process.returncode == 0, output[-3000:]
    assert [(a.success, a.message) for a in answers] == [(True, "hold from the next tick"),
                                                         (True, "resume from the next tick")]
    assert (twice.result().success, twice.result().message) == (False, "resume refused: the task is not held")
    applied: list[tuple[float, str]] = []
    desired: dict[float, tuple[float, float]] = {}
    speeds: dict[float, float] = {}
    for message, decoded in decode_messages(tmp_path / "bag"):
        if message.topic == "/diagnostics":
            applied += [(float(s.message.split()[2]), s.values[0].value) for s in decoded.status
                        if s.values and s.values[0].key == "operator"]
            continue
        if message.topic not in ("/uvms/task_reference", "/uvms/joint_states"):
            continue
        t = decoded.header.stamp.sec + decoded.header.stamp.nanosec * 1e-9
        if message.topic == "/uvms/task_reference":
            index = list(decoded.name).index("q_t1")
            desired[t] = (decoded.position[index], decoded.velocity[index])
        elif message.topic == "/uvms/joint_states":
            speeds[t] = float(np.max(np.abs(decoded.velocity)))
    assert [command for _, command in applied] == ["hold", "resume"]
    (held_at, _), (resumed_at, _) = applied
    assert HOLD_AT <= held_at < resumed_at
    delay = resumed_at - held_at
    path = _path(desired[0.0][0])
    before = [abs(p - path.at(t).position) for t, (p, _) in desired.items() if t <= held_at]
    held = [(p, v) for t, (p, v) in desired.items() if held_at + 0.1 < t <= resumed_at]  # stopped within 0.1 s
    after = [abs(p - path.at(t - delay).position) for t, (p, _) in desired.items() if t > resumed_at + 0.6]
    assert before and max(before) < 1e-9
    # at rest (the stop's quintic ends with a rate of 1e-29 at most) where the stop ended
    assert held and max(abs(v) for _, v in held) < 1e-12 and np.ptp([p for p, _ in held]) < 1e-12
    assert after and max(after) < 1e-9                          # after the handoff: the task, later by the hold
    at_rest = [speed for t, speed in speeds.items() if held_at + 0.3 < t <= resumed_at]
    assert at_rest and max(at_rest) < 1e-3, max(at_rest)


@pytest.mark.dds
def test_an_operating_state_request_moves_the_vehicle_in_and_a_release_stops_it(tmp_path: Path) -> None:
    """7.1.2b-hybrid, whose vehicle the guards keep stationary until 7 s: ``uvms1`` kept mobile at 1 s, a
    state the scenario does not have refused, ``uvms1`` released at 4 s. Read from the bag: the recorded
    vehicle moves from the request on and is at rest again after the release."""
    import rclpy
    from uvms_msgs.srv import SetOperatingState

    node, now = _operator()
    client = node.create_client(SetOperatingState, topics.SET_OPERATING_STATE_SERVICE)
    answers = []
    scenario = SCENARIO.with_name("7.1.2b-hybrid.yaml")
    with job_beside(node, scenario, tmp_path) as process:
        deadline = time.monotonic() + 240
        for at, state in ((1.0, "mobile"), (1.0, "docked"), (4.0, "")):
            while now[0] < at and process.poll() is None and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.01)
            future = client.call_async(SetOperatingState.Request(system="uvms1", state=state))
            rclpy.spin_until_future_complete(node, future, timeout_sec=30)
            answers.append((future.result().success, future.result().message))
        output = process.communicate(timeout=240)[0]
    assert process.returncode == 0, output[-3000:]
    assert answers == [(True, "uvms1 kept mobile from the next tick while no guard holds"),
                       (False, "request refused: 'docked' is not a state of uvms1 (states: ['mobile', 'stationary'])"),
                       (True, "uvms1 released to its guards from the next tick")]
    states, vehicle = [], {}
    for message, decoded in decode_messages(tmp_path / "bag"):
        t = decoded.header.stamp.sec + decoded.header.stamp.nanosec * 1e-9 if hasattr(decoded, "header") else 0.0
        if message.topic == "/uvms/operating_state":
            states.append((t, decoded.systems[0].state_name, decoded.systems[0].reason))
        elif message.topic == "/uvms/joint_states":
            vehicle[t] = (decoded.position[list(decoded.name).index("q_v1")],
                          decoded.position[list(decoded.name).index("q_v2")])
    kept = [t for t, state, reason in states
            if state == "mobile" and reason.startswith("operator request: keep mobile")]
    released = [t for t, state, _ in states if state == "stationary" and t >= 4.0]
    assert kept and 1.0 <= kept[0] < 1.5 and released and 4.0 <= released[0] < 4.5, states   # at the next tick
    times = np.array(sorted(vehicle))
    q = np.array([vehicle[t] for t in times])
    speed = np.abs(np.diff(q, axis=0) / np.diff(times)[:, None]).max(axis=1)
    assert speed[times[1:] <= kept[0]].max() < 1e-9                  # stationary before the request
    assert speed[(times[1:] > kept[0]) & (times[1:] < released[0])].max() > 1e-3   # mobile: the vehicle helps
    assert speed[(times[1:] > released[0] + 0.2) & (times[1:] < 6.0)].max() < 1e-6  # stationary again
