"""The task action over DDS: goals sent while the main job runs, preempted, cancelled and rejected.

The main job runs beside the test on the session's domain (``--domain env``);
this process sends goals to ``uvms/execute_task`` at sim times it reads from
``/clock``. Every check on the motion reads the bag: the end effector from
the recorded joints through the scene's kinematics, velocities from the
recorded positions, the goals' history from ``/diagnostics``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from support.ros_env import REPO, require_built_workspace
from support.suite_runs import job_beside
from uvms_core.scenario import load_scenario
from uvms_core.scene_builder import build_scene
from uvms_mission.bag import decode_messages
from uvms_mission.switching_metrics import largest_velocity_change
from uvms_ros import topics

SCENARIOS = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios"
ARM = ["q_m1", "q_m2", "q_m3"]
JUMP_RATIO = 10.0      # a preemption's largest velocity change per tick, at least this far below an abrupt one's
REACHED_ERROR_M = 2e-3
STOPPED_WITHIN_S = 0.2
AT_REST = 1e-3         # m/s or rad/s: the largest joint speed of a scene that stopped
REALTIME_JUMP_RATIO = 4.0   # realtime: the same, unless the loop's own jitter is larger (see the realtime test)
SWITCH_OVER_JITTER = 2.0    # realtime: a preemption's largest velocity change against the loop's own jitter
SETTLING_SPEED = 5e-3       # realtime, m/s or rad/s: below this 0.2 s after a cancel, below AT_REST 0.4 s after
STALE_TIMEOUT_S = 0.05  # realtime: joint states this old make guidance hold (a goal's start costs the mission
                        # some ms of its tick; 1.5 ticks, the benchmark's setting, would hold on it)

HEADING = 1.57079632   # rad: §7.1.1's end-effector heading, kept

pytestmark = pytest.mark.dds


def _planar_pose(x: float, y: float, heading: float) -> Any:
    """A ``geometry_msgs/Pose`` at (x, y, 0) m turned ``heading`` rad about z."""
    from geometry_msgs.msg import Pose

    pose = Pose()
    pose.position.x, pose.position.y = x, y
    pose.orientation.z, pose.orientation.w = math.sin(heading / 2), math.cos(heading / 2)
    return pose


class Operator:
    """An rclpy node with the action client, the sim time of ``/clock`` and the feedback received."""

    def __init__(self) -> None:
        import rclpy
        from rclpy.action import ActionClient
        from rosgraph_msgs.msg import Clock
        from uvms_msgs.action import ExecuteTask

        rclpy.init()
        self.rclpy, self.ExecuteTask = rclpy, ExecuteTask
        self.node = rclpy.create_node("operator")
        self.now = 0.0
        self.feedback: dict[str, list[Any]] = {}   # goal name → its feedback messages
        self.node.create_subscription(Clock, topics.CLOCK, self._on_clock, topics.live_stream_qos())
        self.client = ActionClient(self.node, ExecuteTask, topics.EXECUTE_TASK_ACTION)

    def _on_clock(self, msg: Any) -> None:
        self.now = msg.clock.sec + msg.clock.nanosec * 1e-9

    def wait_until(self, t: float, process: Any, deadline: float) -> None:
        """Spin until sim time ``t`` (s), the job's end or the wall-clock ``deadline``."""
        while self.now < t and process.poll() is None and time.monotonic() < deadline:
            self.rclpy.spin_once(self.node, timeout_sec=0.005)
        assert self.now >= t, f"sim time {self.now} s did not reach {t} s"

    def send(self, name: str, variables: list[str], times: list[float], positions: list[float],
             poses: list[Any] | None = None) -> Any:
        """Send goal ``name`` (variables and positions, or world ``poses``); its goal handle (``accepted``
        says whether the mission took it)."""
        goal = self.ExecuteTask.Goal(variables=variables, times=times, positions=positions, poses=poses or [],
                                     frame_id="world")
        received = self.feedback.setdefault(name, [])
        future = self.client.send_goal_async(goal, feedback_callback=lambda m: received.append(m.feedback))
        self.rclpy.spin_until_future_complete(self.node, future, timeout_sec=30)
        return future.result()

    def result(self, handle: Any) -> Any:
        """The goal's result (status and the Result message) once it ended."""
        future = handle.get_result_async()
        self.rclpy.spin_until_future_complete(self.node, future, timeout_sec=120)
        return future.result()

    def started(self, name: str, process: Any, deadline: float) -> float:
        """The task time (s) goal ``name`` started at: the stamp of its first feedback (sent at its start)."""
        while not self.feedback.get(name) and process.poll() is None and time.monotonic() < deadline:
            self.rclpy.spin_once(self.node, timeout_sec=0.005)
        assert self.feedback.get(name), f"goal {name} sent no feedback"
        stamp = self.feedback[name][0].stamp
        return stamp.sec + stamp.nanosec * 1e-9

    def cancel(self, handle: Any) -> None:
        """Ask the mission to cancel the goal of ``handle``."""
        future = handle.cancel_goal_async()
        self.rclpy.spin_until_future_complete(self.node, future, timeout_sec=30)


def _recorded(bag: Path, scenario: Path) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray, list[tuple]]:
    """From the bag: joint-state times (s), each joint's positions, the end effector's task coordinates
    (q_t1..q_t3 closing the arm's circuit, one row per joint state), and the goals' diagnostics
    (level, message, values)."""
    built = build_scene(load_scenario(scenario))
    times, rows, goals = [], [], []
    for message, decoded in decode_messages(bag):
        if message.topic == "/uvms/joint_states":
            times.append(decoded.header.stamp.sec + decoded.header.stamp.nanosec * 1e-9)
            rows.append(dict(zip(decoded.name, decoded.position)))
        elif message.topic == "/diagnostics":
            goals += [(s.level, s.message, dict((v.key, v.value) for v in s.values)) for s in decoded.status
                      if any(v.key in ("goal", "rejection") for v in s.values)]
    joints = {name: np.array([row[name] for row in rows]) for name in rows[0]}
    virtual = {v for c in built.scenario.chains if c.virtual for v in c.spec.variables}
    hardware = [n for n in rows[0] if n not in virtual]
    effector = []
    for row in rows:
        built.scene.set_positions({built.scene_name[n]: row[n] for n in hardware})
        effector.append(built.scene.closure_coordinates("t").copy())
    return np.array(times), joints, np.array(effector), goals


def _applied_at(message: str) -> float:
    """The tick time in a goal's result message (``… at t = 4.02 s …``)."""
    return float(message.split("t = ")[1].split(" s")[0])


def test_goals_are_reached_preempted_smoothly_cancelled_and_rejected(tmp_path: Path) -> None:
    """§7.1.1: goal A (4 s) sent at 2 s, preempted 2 s after its start (half-way) by goal B (a world pose
    of the end effector, reached in 5 s), a goal naming an unknown variable rejected, goal C sent at 12 s
    cancelled 1 s after its start. Each step waits on the mission's answer to the one before (a loaded
    machine delays goals)."""
    require_built_workspace()
    scenario = SCENARIOS / "7.1.1.yaml"
    x0, y0 = 3.9355752458347397, 3.6820888817035087
    operator = Operator()
    with job_beside(operator.node, scenario, tmp_path) as process:
        deadline = time.monotonic() + 240
        assert operator.client.wait_for_server(timeout_sec=60)
        operator.wait_until(2.0, process, deadline)
        a = operator.send("a", ["q_t1", "q_t2"], [4.0], [x0 + 1.0, y0 - 0.6])
        operator.wait_until(operator.started("a", process, deadline) + 2.0, process, deadline)
        b = operator.send("b", [], [5.0], [], [_planar_pose(x0 + 0.3, y0 + 0.4, HEADING)])
        unknown = operator.send("unknown", ["q_z9"], [1.0], [0.0])
        result_a, result_b = operator.result(a), operator.result(b)
        operator.wait_until(12.0, process, deadline)
        c = operator.send("c", ["q_t1", "q_t2"], [4.0], [x0 + 1.2, y0])
        operator.wait_until(operator.started("c", process, deadline) + 1.0, process, deadline)
        operator.cancel(c)
        result_c = operator.result(c)
        output = process.communicate(timeout=240)[0]
    assert process.returncode == 0, output[-3000:]
    assert a.accepted and b.accepted and c.accepted and not unknown.accepted
    results = (result_a.result, result_b.result, result_c.result)
    assert [r.outcome for r in results] == ["preempted", "succeeded", "canceled"], [r.message for r in results]
    assert result_b.status == 4 and result_c.status == 5 and result_a.status == 6   # SUCCEEDED, CANCELED, ABORTED
    feedback = [f for name in "abc" for f in operator.feedback[name]]
    assert all(f.variables == ["q_t1", "q_t2"] for name in "ac" for f in operator.feedback[name])
    assert all(f.variables == ["q_t1", "q_t2", "q_t3"] for f in operator.feedback["b"])   # a pose: x, y, heading
    assert not operator.feedback["unknown"]
    assert all(f.systems[0].state_name == "stationary" for f in feedback)
    assert operator.feedback["b"][-1].progress > 1.0 - 1e-9 and operator.feedback["a"][-1].progress < 1.0

    times, joints, effector, goals = _recorded(tmp_path / "bag", scenario)
    started = [_applied_at(m) for _, m, v in goals if v.get("goal") == "started"]
    assert len(started) == 3 and 2.0 <= started[0] and started[0] + 2.0 <= started[1] < started[0] + 4.0, started
    assert 12.0 <= started[2], started
    assert [v["goal"] for _, _, v in goals if v.get("goal") not in (None, "started")] == \
        ["preempted", "succeeded", "canceled"]
    rejected = [(m, v) for _, m, v in goals if "rejection" in v]
    assert rejected == [("task goal rejected (unknown_variable: ['q_z9'] are not variables of scenario "
                         "'7.1.1 straight-line task, stationary vehicle')",
                         {"rejection": "unknown_variable", "variables": "q_z9"})]

    # B reached within its duration: the recorded end effector at its end.
    b_end = started[1] + 5.0
    k = int(np.argmin(np.abs(times - b_end)))
    assert np.abs(effector[k] - [x0 + 0.3, y0 + 0.4, HEADING]).max() <= REACHED_ERROR_M, effector[k]
    # The preemption: no step in the arm's velocities, against the step an abrupt switch into B (at rest) makes.
    arm = np.column_stack([joints[n] for n in ARM])
    before = (times > started[1] - 0.05) & (times <= started[1])
    speed_at_switch = np.abs(np.diff(arm[before], axis=0) / np.diff(times[before])[:, None]).max()
    window = (times >= started[1] - 0.02) & (times <= started[1] + 0.6)
    change, _ = largest_velocity_change(times[window], arm[window])
    assert speed_at_switch > 0.05 and change * JUMP_RATIO <= speed_at_switch, (change, speed_at_switch)
    # The cancel: the scene stops within 0.2 s of the tick it applied at, and stays.
    cancelled_at = _applied_at(result_c.result.message)
    after = times > cancelled_at + STOPPED_WITHIN_S
    speeds = np.abs(np.diff(arm[after], axis=0) / np.diff(times[after])[:, None])
    assert speeds.max() < AT_REST, speeds.max()
    assert np.abs(np.diff(effector[after], axis=0)).max() < AT_REST * 0.01


def test_a_goal_towards_the_elbow_singularity_makes_the_vehicle_join(tmp_path: Path) -> None:
    """§7.1.2b (hybrid states): a goal stretching the arm towards q_m2 = 0; the mobile state takes the vehicle
    in, and the recorded q_m2 stays above 0."""
    require_built_workspace()
    scenario = SCENARIOS / "7.1.2b-hybrid.yaml"
    x0 = 3.9355752458347397
    operator = Operator()
    with job_beside(operator.node, scenario, tmp_path) as process:
        deadline = time.monotonic() + 240
        assert operator.client.wait_for_server(timeout_sec=60)
        operator.wait_until(1.0, process, deadline)
        goal = operator.send("stretch", ["q_t1"], [5.0], [x0 + 2.6])
        result = operator.result(goal)
        output = process.communicate(timeout=240)[0]
    assert process.returncode == 0, output[-3000:]
    assert goal.accepted and result.result.outcome == "succeeded", result.result.message
    times, joints, effector, goals = _recorded(tmp_path / "bag", scenario)
    assert joints["q_m2"].min() > 0.0
    assert np.ptp(joints["q_v1"]) > 0.1                        # the vehicle moved in
    start = next(_applied_at(m) for _, m, v in goals if v.get("goal") == "started")
    end = int(np.argmin(np.abs(times - (start + 5.0))))
    assert abs(effector[end, 0] - (x0 + 2.6)) <= REACHED_ERROR_M
    states = [d for m, d in decode_messages(tmp_path / "bag") if m.topic == "/uvms/operating_state"]
    assert "mobile" in {s.state_name for state in states for s in state.systems}


class RealtimeGoals:
    """On a realtime §7.1.1 run: pose goal A 1.0 s after the first tick, preempted half-way by pose goal B;
    once B ended, goal C, cancelled 0.6 s after it was sent. Keeps each goal's handle, feedback and result;
    each step waits for the mission's answer to the one before (a loaded machine's task time lags)."""

    A_AT, CANCEL_AFTER = 1.0, 0.6
    DURATIONS = {"a": 2.0, "b": 2.5, "c": 2.0}

    def __init__(self, poses: dict[str, Any]) -> None:
        self.poses = poses
        self.handles: dict[str, Any] = {}
        self.feedback: dict[str, list[Any]] = {}
        self.results: dict[str, Any] = {}

    def attach(self, node: Any) -> None:
        """The action client, on the probe's node."""
        from rclpy.action import ActionClient
        from uvms_msgs.action import ExecuteTask

        self.ExecuteTask = ExecuteTask
        self.client = ActionClient(node, ExecuteTask, topics.EXECUTE_TASK_ACTION)

    @staticmethod
    def _wait(until: Any, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while not until() and time.monotonic() < deadline:
            time.sleep(0.002)

    def _send(self, name: str) -> None:
        goal = self.ExecuteTask.Goal(times=[self.DURATIONS[name]], poses=[self.poses[name]], frame_id="world")
        received = self.feedback.setdefault(name, [])
        future = self.client.send_goal_async(goal, feedback_callback=lambda m: received.append(m.feedback))
        self._wait(future.done)
        self.handles[name] = future.result()

    def _result(self, name: str) -> None:
        future = self.handles[name].get_result_async()
        self._wait(future.done)
        self.results[name] = future.result()

    def started(self, name: str) -> float:
        """Task time (s) goal ``name`` started at: the stamp of its first feedback (sent at its start)."""
        stamp = self.feedback[name][0].stamp
        return stamp.sec + stamp.nanosec * 1e-9

    def act(self, first_tick: float) -> None:
        """A, B half-way through A, C after B, C's cancel; then 1 s more of the run."""
        assert self.client.wait_for_server(timeout_sec=10)
        time.sleep(max(0.0, first_tick + self.A_AT - time.monotonic()))
        self._send("a")
        self._wait(lambda: bool(self.feedback["a"]))
        time.sleep(self.DURATIONS["a"] / 2)
        self._send("b")
        self._result("a")
        self._result("b")
        self._send("c")
        time.sleep(self.CANCEL_AFTER)
        future = self.handles["c"].cancel_goal_async()
        self._wait(future.done)
        self._result("c")
        time.sleep(1.0)


def _commanded_velocities(samples: list[Any], names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Task times (s: the bridge stamps tick k with k·Δt) and the velocities of ``names`` guidance commanded
    (the Davies q̇ each reference carries, which the bridge sends the controller as feed-forward), one row
    per tick (a reference sent again counts once)."""
    columns = [samples[0].names.index(n) for n in names]
    rows = {s.stamp_ns: [s.velocities[k] for k in columns] for s in samples}
    stamps = sorted(rows)
    return np.array(stamps) * 1e-9, np.array([rows[k] for k in stamps])


def test_realtime_pose_goals_with_the_fake_controller_are_reached_preempted_and_cancelled() -> None:
    """§7.1.1 in realtime at 200 Hz (``uvms_bridge/scenarios/7.1.1-realtime.yaml``: the thesis's scene with
    gains for a loop through a controller) through the bridge (its default parameters, sequenced) and the
    fake controller (its delays; arm joint states at the tick rate; noise off so that "stopped" can be read
    from single samples).
    Pose goal A is preempted half-way by pose goal B without a step in the commanded joint velocities;
    B is reached within its duration (task error ≤ 2 mm, the end effector from the joint states the bridge
    published from its end until C starts, at most 0.3 s); goal C is cancelled and guidance's references of
    every joint stop within 0.2 s (settling below 5 mm/s, then below 1 mm/s from 0.4 s)."""
    require_built_workspace()
    from uvms_bridge.realtime_run import run_realtime, share
    from uvms_core.scenario import resolve_scenario_file

    scenario = "package://uvms_bridge/scenarios/7.1.1-realtime.yaml"
    built = build_scene(load_scenario(resolve_scenario_file(scenario)))
    x0, y0 = (built.positions()[n] for n in ("q_t1", "q_t2"))
    targets = {"a": (x0 + 0.5, y0 + 0.25), "b": (x0 + 0.1, y0 + 0.35), "c": (x0 + 0.2, y0)}
    operator = RealtimeGoals({name: _planar_pose(x, y, HEADING) for name, (x, y) in targets.items()})
    run = run_realtime(scenario, share("uvms_bridge", "config/bridge.yaml"), 200.0, STALE_TIMEOUT_S, 3.0,
                       fake_parameters={"position_noise": 0.0, "angle_noise": 0.0, "joint_noise": 0.0,
                                        "joint_state_rate": 200.0},
                       bridge_parameters={"guidance_topic": "/uvms/joint_states_sequenced", "expected_subscribers": 1},
                       operator=operator)
    for name in ("bridge", "fake_controller"):   # as in test_realtime_end_to_end: the hardware side stops cleanly
        assert run.return_codes[name] == 0, f"{name} exited with {run.return_codes[name]}:\n{run.outputs[name][-3000:]}"
    assert all(handle.accepted for handle in operator.handles.values())
    outcomes = {name: result.result.outcome for name, result in operator.results.items()}
    assert outcomes == {"a": "preempted", "b": "succeeded", "c": "canceled"}, \
        {n: r.result.message for n, r in operator.results.items()}
    virtual = {v for c in built.scenario.chains if c.virtual for v in c.spec.variables}

    def effector(sample: Any) -> np.ndarray:
        built.scene.set_positions({built.scene_name[n]: p for n, p in zip(sample.names, sample.positions)
                                   if n not in virtual})
        return built.scene.closure_coordinates("t").copy()

    b_end = operator.started("b") + RealtimeGoals.DURATIONS["b"]
    c_start = operator.started("c")
    reached = [effector(s) for s in run.actual if b_end <= s.stamp_ns * 1e-9 < min(b_end + 0.3, c_start)]
    errors = [np.abs(pose - [*targets["b"], HEADING]).max() for pose in reached]
    assert reached and max(errors) <= REACHED_ERROR_M, max(errors)
    assert operator.results["b"].result.final_error <= REACHED_ERROR_M

    # The preemption: no step in the arm velocities guidance commanded. In realtime each tick's q_a is up
    # to one controller period old, by how the two clocks fall; the CLIK term K_p (q_d − q_a) turns that
    # into a tick-to-tick change of up to K_p Δt = 0.1 of the speed with no switch at all, more on a loaded
    # machine. So the switch's window is held to a quarter of the speed an abrupt switch would stop (a hold,
    # zero velocity, would be such a step) or, when the loop's own jitter measured during A in the same
    # run is larger, to twice that jitter. An abrupt entry into B fails both (0.33 rad/s against a jitter
    # of 0.028 and a speed of 0.35, tried with the Handoff removed).
    times, velocities = _commanded_velocities([s for s in run.references if all(n in s.names for n in ARM)], ARM)
    switch = operator.started("b")
    speed_at_switch = np.abs(velocities[(times > switch - 0.05) & (times <= switch)]).max()

    def largest_change(first: float, last: float) -> float:
        window = (times >= first) & (times <= last)
        return float(np.abs(np.diff(velocities[window], axis=0)).max())

    jitter = largest_change(operator.started("a") + 0.3, switch - 0.05)
    change = largest_change(switch - 0.02, switch + 0.6)
    assert change <= max(SWITCH_OVER_JITTER * jitter, speed_at_switch / REALTIME_JUMP_RATIO), \
        (change, jitter, speed_at_switch)

    # The cancel: every joint's reference stops within 0.2 s of the tick the cancel applied at. The task holds
    # from that tick; the controller's lag and the CLIK loop then settle the last fraction of a millimetre, so
    # "stopped" is SETTLING_SPEED after 0.2 s and AT_REST after 0.4 s.
    cancelled_at = _applied_at(operator.results["c"].result.message)
    held = {s.stamp_ns: s.positions for s in run.references if s.stamp_ns * 1e-9 > cancelled_at + STOPPED_WITHIN_S}
    stamps = np.array(sorted(held)) * 1e-9
    positions = np.array([held[k] for k in sorted(held)])
    speeds = np.abs(np.diff(positions, axis=0) / np.diff(stamps)[:, None]).max(axis=1)
    settled = stamps[1:] > cancelled_at + 2 * STOPPED_WITHIN_S
    assert len(stamps) > 100 and speeds.max() < SETTLING_SPEED and speeds[settled].max() < AT_REST, \
        (speeds.max(), speeds[settled].max())
