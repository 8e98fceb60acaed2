"""Command authority over DDS: a stranger on a suite topic is never obeyed (issue 23's probes).

Each probe runs the main job on §7.1.1 while a foreign publisher
(``tests/support/rogue_publisher.py``, or a second mission node) joins the
run in progress, publishes for about a second and leaves. The readers hold
while it is there (nothing on the topic is taken: none of its messages can
be told apart from the stranger's) and report it once as an ERROR on
``/diagnostics`` ("foreign publisher", with topic, publisher and GID); the
sim sends the waiting tick again, and once the stranger has left the run
goes on. So from the bag:

- the ERROR of each reader of the topic, naming the stranger;
- the recorded joints are those of the library run (to 1e-9): no foreign
  reference moved the vehicle, no foreign joint state or chain was planned from;
- guidance never reports the stranger's chain revision.

The bridge probe checks what reaches the controllers: nothing, from a
stranger or from a node of guidance's name, while the bridge waits for feedback.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from support.ros_env import REPO, end_probe, installed_node_command, require_built_workspace, start
from support.suite_runs import (
    TICKS,
    joint_states,
    library_only,
    short_scenario,
    start_main_job,
    wait_for_recorded,
)
from uvms_mission.bag import decode_messages
from uvms_ros.authority import FOREIGN_PUBLISHER

pytestmark = pytest.mark.dds

ROGUE = REPO / "tests" / "support" / "rogue_publisher.py"
AFTER = TICKS // 3  # the stranger joins a third into the run
ERROR = 2


@dataclass
class ProbedRun:
    """A main-job run with a stranger: outputs, what the bag holds."""

    returncode: int
    output: str
    stranger: str
    joints: dict[int, np.ndarray]
    diagnostics: list[tuple[int, str, str, dict[str, str]]]  # level, status name, message, values
    revisions: set[int]  # chain revisions guidance reported

    def foreign(self, node: str, topic: str) -> list[dict[str, str]]:
        """The values of ``node``'s foreign-publisher ERRORs about ``topic``."""
        return [values for level, name, message, values in self.diagnostics
                if level == ERROR and name.startswith(node) and message.startswith(FOREIGN_PUBLISHER)
                and values.get("topic") == topic]


def _level(level: Any) -> int:
    return int.from_bytes(level, "little") if isinstance(level, bytes) else int(level)


def _stop_once_reported(rogue: subprocess.Popen[str], timeout: float = 60.0) -> None:
    """SIGINT ``rogue`` as soon as a foreign-publisher ERROR is on ``/diagnostics`` (it stays until then)."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from uvms_ros import topics

    rclpy.init()
    node = rclpy.create_node("authority_probe")
    seen: list[Any] = []
    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, lambda d: seen.extend(
        s for s in d.status if s.message.startswith(FOREIGN_PUBLISHER)), topics.live_stream_qos())
    deadline = time.monotonic() + timeout
    try:
        while not seen and rogue.poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        rogue.send_signal(signal.SIGINT)


def _probe(folder: Path, stranger: list[str], stays: bool = False, scenario: Path | None = None) -> ProbedRun:
    """The main job with ``stranger``, a node that ``stays`` (started once the bag holds ``AFTER`` ticks, and
    stopped with SIGINT once a reader reported it) or a rogue publisher (started before the run: it waits for
    ``AFTER`` joint states itself, so the run cannot end before it discovered the sim); ``scenario``
    instead of §7.1.1."""
    rogue = None if stays else subprocess.Popen(stranger, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    options = ["--scenario", str(scenario)] if scenario is not None else []
    job = start_main_job(folder, "--no-review", "--domain", "env", *options)  # the stranger: the session's domain
    try:
        if rogue is None:
            assert wait_for_recorded(folder / "bag" / "metadata.yaml", AFTER, time.monotonic() + 120), \
                "the run did not get going"
            rogue = subprocess.Popen(stranger, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            _stop_once_reported(rogue)
        rogue_output, _ = rogue.communicate(timeout=180)   # a rogue gives up after 120 s without the run
        stdout, stderr = job.communicate(timeout=240)
    finally:
        if rogue is not None and rogue.poll() is None:
            rogue.kill()
            rogue.communicate(timeout=30)
        if job.poll() is None:
            job.send_signal(signal.SIGINT)
            job.communicate(timeout=30)
    diagnostics, revisions = [], set()
    for message, decoded in decode_messages(folder / "bag"):
        if message.topic == "/diagnostics":
            diagnostics += [(_level(s.level), s.name, s.message, {kv.key: kv.value for kv in s.values})
                            for s in decoded.status]
        elif message.topic == "/uvms/guidance_status":
            revisions.add(decoded.chain_revision)
    return ProbedRun(job.returncode, stdout + stderr, rogue_output, _suite_joints(folder / "bag"), diagnostics,
                     revisions)


def _suite_joints(bag: Path) -> dict[int, np.ndarray]:
    """The recorded joints at the run's own ticks (a stranger's joint states stamped elsewhere left out)."""
    recorded = joint_states(bag)
    return {stamp: q for stamp, q in recorded.items() if stamp <= TICKS * 10_000_000}


def _rogue(*options: str) -> list[str]:
    """The stranger's command: started before the run, it publishes once it has seen AFTER joint states."""
    return [sys.executable, str(ROGUE), "--after", str(AFTER), *options]


def _assert_library_run(run: ProbedRun) -> None:
    expected = library_only()
    assert sorted(run.joints) == sorted(expected), run.output[-3000:]
    assert max(float(np.max(np.abs(run.joints[s] - expected[s]))) for s in expected) <= 1e-9


def test_a_foreign_reference_never_moves_the_sim(tmp_path: Path) -> None:
    run = _probe(tmp_path, _rogue("--kind", "reference", "--count", "50", "--rate", "50", "--offset", "2.0"))
    assert "rogue: published 50" in run.stranger, run.stranger
    (report,) = run.foreign("uvms_sim", "/uvms/reference_joint_states")
    assert report["publisher"] == "/rogue" and len(report["gid"]) > 0, run.diagnostics
    _assert_library_run(run)


def test_a_foreign_active_chain_and_its_samples_are_never_adopted(tmp_path: Path) -> None:
    run = _probe(tmp_path, _rogue("--kind", "chain", "--revision", "1001", "--count", "50", "--rate", "50"))
    assert "rogue: published" in run.stranger, run.stranger
    assert [r["publisher"] for r in run.foreign("uvms_guidance", "/uvms/active_chain")] == ["/rogue"]
    assert [r["publisher"] for r in run.foreign("uvms_guidance", "/uvms/task_reference")] == ["/rogue"]
    assert 1001 not in run.revisions and "revision 1001" not in run.output
    _assert_library_run(run)


def test_a_second_mission_node_is_reported_and_never_adopted(tmp_path: Path) -> None:
    # §7.1.1 run for 64 s (the same task, held after 32 s): the second mission, started a third into the run,
    # takes seconds of wall time to build its scene and be matched, and the run must still be going then.
    scenario = short_scenario(tmp_path / "scenario", 64.0)
    second = installed_node_command("uvms_mission", "mission_node", "mission.yaml", f"scenario:={scenario}")
    run = _probe(tmp_path / "run", second, stays=True, scenario=scenario)
    reports = run.foreign("uvms_guidance", "/uvms/task_reference") + run.foreign("uvms_guidance", "/uvms/active_chain")
    assert reports and all(r["publisher"] == "/uvms_mission" for r in reports), run.diagnostics
    assert run.revisions == {1}  # its revision (above 3, as it joined) never reached guidance's plan
    _assert_library_run(run)


def test_fast_future_joint_states_from_a_stranger_are_ignored_and_the_run_goes_on(tmp_path: Path) -> None:
    run = _probe(tmp_path, _rogue("--kind", "joints", "--count", "1500", "--rate", "1500", "--stamp", "1000"))
    assert "rogue: published 1500" in run.stranger, run.stranger
    for node in ("uvms_mission", "uvms_guidance"):
        assert [r["publisher"] for r in run.foreign(node, "/uvms/joint_states")] == ["/rogue"], run.diagnostics
    # The run reaches its end with the library run's joints; the strangers' ERRORs make it one with faults.
    assert "outcome: completed with faults" in run.output, run.output[-3000:]
    _assert_library_run(run)


def test_the_bridge_forwards_no_reference_before_fresh_feedback_or_from_a_stranger() -> None:
    """The bridge waits for feedback (no controller runs); a stranger, then a node named as guidance, send q_r
    stamped 12345 s: no setpoint reaches a controller topic, and the stranger is an ERROR."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory

    from support.ros_env import INSTALL
    from uvms_ros import topics

    require_built_workspace()
    params = Path(__file__).resolve().parent / "ned_frd_params.yaml"
    bridge = start([str(INSTALL / "uvms_bridge" / "lib" / "uvms_bridge" / "bridge_node"), "--ros-args",
                    "--params-file", str(params)])
    rclpy.init()
    probe = rclpy.create_node("controller_probe")
    commands: list[Any] = []
    diagnostics: list[Any] = []
    for kind, topic in ((PoseStamped, "/rov/pose_setpoint"), (TwistStamped, "/rov/twist_setpoint"),
                        (JointTrajectory, "/arm/joint_trajectory"), (Float64MultiArray, "/arm/commands")):
        probe.create_subscription(kind, topic, commands.append, 10)
    probe.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, diagnostics.append, topics.live_stream_qos())
    reference = JointState(name=["q_v1", "q_v2", "q_v3", "q_v4", "q_v5", "q_v6", "q_m1", "q_m2", "q_m3", "q_m4"],
                           position=[1.0] * 10, velocity=[0.0] * 10)
    reference.header.stamp.sec = 12345

    def statuses() -> list[Any]:
        return [s for d in diagnostics for s in d.status]

    def send_as(name: str, until: Any) -> None:
        node = rclpy.create_node(name)
        publisher = node.create_publisher(JointState, topics.REFERENCE_JOINT_STATES, topics.stream_qos())
        deadline = time.monotonic() + 30
        while publisher.get_subscription_count() < 1 and time.monotonic() < deadline:
            rclpy.spin_once(probe, timeout_sec=0.05)
        for _ in range(20):
            publisher.publish(reference)
            rclpy.spin_once(probe, timeout_sec=0.02)
        while not until() and time.monotonic() < deadline:
            rclpy.spin_once(probe, timeout_sec=0.05)
        node.destroy_node()
        assert until(), [s.message for s in statuses()]

    try:
        send_as("rogue", lambda: any(s.message.startswith(FOREIGN_PUBLISHER) for s in statuses()))
        (error,) = [s for s in statuses() if s.message.startswith(FOREIGN_PUBLISHER)]
        values = {kv.key: kv.value for kv in error.values}
        assert _level(error.level) == ERROR
        assert values["topic"] == "/uvms/reference_joint_states" and values["publisher"] == "/rogue" and values["gid"]
        # A node of guidance's name is the owner, but the bridge has no fresh feedback: still nothing forwarded.
        send_as("uvms_guidance", lambda: any("clock has not started" in s.message for s in statuses()))
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            rclpy.spin_once(probe, timeout_sec=0.05)
        assert commands == []
    finally:
        output = end_probe(probe, bridge)
    assert bridge.returncode == 0 and "Traceback" not in output, output
