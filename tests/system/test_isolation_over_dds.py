"""The main job's isolation over DDS: a domain of its own, refusal of strangers, foreign publishers on the bag.

- Two main jobs started at once with the default options (``--domain auto``,
  localhost discovery) take two domains and never hear each other: each bag
  holds exactly what its own nodes published (the nodes' published counts
  equal the bag's counts on every topic, the joint states stamped
  t_0 .. t_N and nothing else).
- A publisher the job did not start on ``/uvms/reference_joint_states`` of the
  domain it is told (``--domain N``) makes it refuse before any node starts:
  one line naming the topic and the stranger, exit code 6, no bag.
- A volatile or best-effort publisher that sends nothing on a recorded stream
  gets a subscription of its own in the recorder; the suite's subscription stays,
  so the bag loses no suite message (on /uvms/guidance_status, which only
  the recorder reads).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from uvms_msgs.msg import GuidanceStatus

from support.ros_env import INSTALL, REPO, require_built_workspace, wait_until
from support.suite_runs import TICKS as FULL_TICKS
from support.suite_runs import start_main_job
from uvms_core.outcome import EXIT_FOREIGN_PUBLISHERS
from uvms_mission.bag import decode_messages
from uvms_ros import topics
from uvms_ros.domains import AUTO_DOMAINS, reserve_domain

pytestmark = pytest.mark.dds

RUN_SUITE = INSTALL / "uvms_bringup" / "lib" / "uvms_bringup" / "run_suite"
DURATION = 2.0  # s of the shortened §7.1.1: 200 ticks
TICKS = 200
STEP_NS = 10_000_000  # §7.1.1's step, 0.01 s


@pytest.fixture(scope="module")
def scenario(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """§7.1.1 shortened to ``DURATION`` (its chain library copied beside it, where the loader looks)."""
    folder = tmp_path_factory.mktemp("scenario")
    shutil.copytree(REPO / "ros2_ws" / "src" / "uvms_core" / "chains", folder / "chains")
    (folder / "scenarios").mkdir()
    text = (REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.1.1.yaml").read_text()
    assert "duration: 32.0" in text
    path = folder / "scenarios" / "7.1.1-short.yaml"
    path.write_text(text.replace("duration: 32.0", f"duration: {DURATION}"))
    return path


def _start(scenario: Path, output: Path, *options: str) -> subprocess.Popen[str]:
    require_built_workspace()
    return subprocess.Popen([str(RUN_SUITE), "--scenario", str(scenario), "--output", str(output), "--no-review",
                             *options], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(job: subprocess.Popen[str], timeout: float = 240) -> tuple[str, str]:
    try:
        return job.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        job.kill()
        return job.communicate()


class Stray:
    """A node of this process on ``domain`` with a publisher of ``message_type`` and ``qos`` on ``topic``
    that sends nothing."""

    def __init__(self, domain: int, topic: str, message_type: Any, qos: QoSProfile) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("stray_publisher", context=self.context)
        self.publisher = self.node.create_publisher(message_type, topic, qos)

    def close(self) -> None:
        """Destroy the node and its context."""
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _check_own_messages_only(folder: Path, ticks: int = TICKS) -> dict:
    """The run completed and its bag holds exactly what its nodes published."""
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["ok"] and summary["outcome"] == "run complete", summary["outcome"]
    assert summary["messages_lost"] == {}
    published, recorded = summary["published_counts"], summary["topic_counts"]
    assert published and {topic: recorded.get(topic) for topic in published} == published
    # t_0 .. t_N and nothing else: a tick the sim sent again (no reference within its resend period, on a
    # loaded machine) is the same q_a once more, so the stamps, not the count, are the ticks.
    sent: dict[int, list[tuple[float, ...]]] = {}
    for message, decoded in decode_messages(folder / "bag"):
        if message.topic == "/uvms/joint_states":
            sent.setdefault(decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec, []).append(
                tuple(decoded.position))
    assert sorted(sent) == [k * STEP_NS for k in range(ticks + 1)]
    assert all(len(set(copies)) == 1 for copies in sent.values()), "a stamp recorded with two joint vectors"
    assert sum(map(len, sent.values())) == recorded["/uvms/joint_states"]
    return summary


def test_two_main_jobs_at_once_never_share_messages(scenario: Path, tmp_path: Path) -> None:
    jobs = {name: _start(scenario, tmp_path / name) for name in ("a", "b")}
    outputs = {name: _finish(job) for name, job in jobs.items()}
    domains = []
    for name, (stdout, stderr) in outputs.items():
        assert jobs[name].returncode == 0, f"{name}: {stdout[-2000:]}\n{stderr[-2000:]}"
        assert "outcome: run complete" in stdout
        summary = _check_own_messages_only(tmp_path / name)
        assert summary["discovery_range"] == "LOCALHOST"
        assert f"ROS domain {summary['ros_domain']}, LOCALHOST discovery" in stdout
        domains.append(summary["ros_domain"])
    assert len(set(domains)) == 2 and all(domain in AUTO_DOMAINS for domain in domains), domains


def test_a_stray_publisher_on_the_domain_makes_the_job_refuse(scenario: Path, tmp_path: Path) -> None:
    reservation = reserve_domain()  # a domain no other run uses, held by this test
    stray = Stray(reservation.domain, "/" + topics.REFERENCE_JOINT_STATES, JointState, topics.stream_qos())
    try:
        job = _start(scenario, tmp_path, "--domain", str(reservation.domain))
        stdout, stderr = _finish(job, timeout=60)
    finally:
        stray.close()
        reservation.release()
    assert job.returncode == EXIT_FOREIGN_PUBLISHERS, stdout + stderr
    refusal = [line for line in stderr.splitlines() if line.startswith("run_suite: refused")]
    assert len(refusal) == 1 and len(stderr.strip().splitlines()) == 1, stderr
    assert "/uvms/reference_joint_states by /stray_publisher" in refusal[0]
    assert not (tmp_path / "bag").exists() and not (tmp_path / "summary.json").exists()


@pytest.mark.parametrize("policy", ["volatile", "best_effort"])
def test_a_silent_foreign_publisher_on_a_stream_costs_the_bag_no_suite_message(tmp_path: Path, policy: str) -> None:
    """The stranger appears well into a §7.1.1 run (after the pre-flight check) on /uvms/guidance_status,
    which only the recorder reads, on the session's domain the job is given (``--domain env``)."""
    qos = topics.stream_qos()
    if policy == "volatile":
        qos.durability = DurabilityPolicy.VOLATILE
    else:
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    job = start_main_job(tmp_path, "--domain", "env", "--no-review")
    stray = None
    try:
        assert wait_until(lambda: (tmp_path / "bag" / "metadata.yaml").is_file(), 60), "the recorder never started"
        stray = Stray(int(os.environ["ROS_DOMAIN_ID"]), "/" + topics.GUIDANCE_STATUS, GuidanceStatus, qos)
        assert wait_until(lambda: stray.publisher.get_subscription_count() > 0, 60), "no second subscription"

        def recorder_subscriptions() -> list[tuple[str, str]]:
            # The graph names an endpoint's node once discovery has mapped it: until then it lists none.
            return sorted((info.qos_profile.reliability.name, info.qos_profile.durability.name)
                          for info in stray.node.get_subscriptions_info_by_topic("/" + topics.GUIDANCE_STATUS)
                          if info.node_name == "uvms_recorder")

        wait_until(lambda: len(recorder_subscriptions()) >= 2 or job.poll() is not None, 60)
        recorder = recorder_subscriptions()
        stdout, stderr = _finish(job)
    finally:
        if stray is not None:
            stray.close()
        if job.poll() is None:
            job.kill()
    assert job.returncode == 0, stdout[-3000:] + stderr[-3000:]
    second = ("RELIABLE" if policy == "volatile" else "BEST_EFFORT", "VOLATILE")
    assert sorted(recorder) == sorted([("RELIABLE", "TRANSIENT_LOCAL"), second]), recorder  # the suite's kept
    assert "with a second subscription" in stderr
    _check_own_messages_only(tmp_path, FULL_TICKS)
