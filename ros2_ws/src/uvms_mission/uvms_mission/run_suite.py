"""The main job: start the mission, guidance and sim executables and watch them talk.

Each node runs as its own process, started from the executable that
``ros2 run`` would start (``<prefix>/lib/<package>/<executable>``) with the
parameter file its package installs. A probe node in this process subscribes
to the suite's topics for ``--duration`` seconds and reports, per topic, how
many messages arrived and which nodes published them. The run fails (exit 1)
when a node dies or an expected topic stays silent.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from ament_index_python.packages import PackageNotFoundError, get_package_prefix, get_package_share_directory


@dataclass(frozen=True)
class NodeExecutable:
    """One node of the suite as ``ros2 run <package> <executable>`` sees it."""

    package: str
    executable: str
    params_file: str

    def command(self) -> list[str]:
        """The command line that starts the node with its installed parameters."""
        prefix = Path(get_package_prefix(self.package))
        share = Path(get_package_share_directory(self.package))
        return [
            str(prefix / "lib" / self.package / self.executable),
            "--ros-args",
            "--params-file",
            str(share / "config" / self.params_file),
        ]


# The name the ROS graph gives an endpoint whose node is not discovered yet.
UNDISCOVERED_NODE_NAME = "_NODE_NAME_UNKNOWN_"

SUITE = (
    NodeExecutable("uvms_sim", "sim_node", "sim.yaml"),
    NodeExecutable("uvms_mission", "mission_node", "mission.yaml"),
    NodeExecutable("uvms_guidance", "guidance_node", "guidance.yaml"),
)


@dataclass
class TopicObservation:
    """What the probe saw on one topic."""

    topic: str
    expected_publisher: str
    messages: int = 0
    publishers: set[str] = field(default_factory=set)
    first_arrival: float | None = None  # s after the probe started


def summarise(observations: Sequence[TopicObservation], exit_codes: dict[str, int | None]) -> tuple[list[str], bool]:
    """Format the report and decide whether the suite talked as it should.

    ``exit_codes`` maps node name to its exit code, ``None`` while it still
    runs at the end of the observation window (a healthy node).
    """
    lines = [f"{'topic':32} {'messages':>8} {'first (s)':>9}  publishers"]
    ok = True
    for obs in observations:
        first = "-" if obs.first_arrival is None else f"{obs.first_arrival:.3f}"
        seen_expected = obs.expected_publisher in obs.publishers
        mark = "" if obs.messages and seen_expected else f"   <-- expected messages from {obs.expected_publisher}"
        ok = ok and bool(obs.messages) and seen_expected
        lines.append(f"{obs.topic:32} {obs.messages:8d} {first:>9}  {', '.join(sorted(obs.publishers)) or '-'}{mark}")
    for name, code in exit_codes.items():
        if code is not None:
            ok = False
            lines.append(f"node {name} exited early with code {code}")
    lines.append("suite talked over DDS: " + ("yes" if ok else "NO"))
    return lines, ok


def _observe(duration: float) -> list[TopicObservation]:
    """Subscribe to the suite's topics for ``duration`` seconds (wall time)."""
    import rclpy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from uvms_msgs.msg import GuidanceStatus, OperatingState

    from uvms_guidance import topics

    watched = [
        (topics.CLOCK, Clock, "uvms_sim", topics.stream_qos()),
        (topics.JOINT_STATES, JointState, "uvms_sim", topics.stream_qos()),
        (topics.OPERATING_STATE, OperatingState, "uvms_mission", topics.latched_qos()),
        (topics.REFERENCE_JOINT_STATES, JointState, "uvms_guidance", topics.stream_qos()),
        (topics.GUIDANCE_STATUS, GuidanceStatus, "uvms_guidance", topics.stream_qos()),
    ]
    rclpy.init()
    node = rclpy.create_node("uvms_run_suite_probe")
    start = time.monotonic()
    observations = []
    for topic, msg_type, publisher, qos in watched:
        obs = TopicObservation(topic, publisher)
        observations.append(obs)

        def on_message(_msg: object, obs: TopicObservation = obs) -> None:
            obs.messages += 1
            if obs.first_arrival is None:
                obs.first_arrival = time.monotonic() - start

        node.create_subscription(msg_type, topic, on_message, qos)
    try:
        while time.monotonic() - start < duration:
            rclpy.spin_once(node, timeout_sec=0.05)
            for obs in observations:
                obs.publishers.update(
                    info.node_name
                    for info in node.get_publishers_info_by_topic(obs.topic)
                    if info.node_name != UNDISCOVERED_NODE_NAME
                )
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return observations


def _stop(processes: dict[str, subprocess.Popen[bytes]], timeout: float = 5.0) -> None:
    """SIGINT every node (as Ctrl-C would), then kill what did not stop."""
    for process in processes.values():
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    deadline = time.monotonic() + timeout
    for process in processes.values():
        try:
            process.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the suite for ``--duration`` s and print what talked to what."""
    parser = argparse.ArgumentParser(prog="run_suite", description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0, help="observation window in s (default 3)")
    args = parser.parse_args(argv)
    if not args.duration > 0:
        parser.error(f"--duration must be positive, got {args.duration}")
    try:
        commands = {f"{n.package}/{n.executable}": n.command() for n in SUITE}
    except PackageNotFoundError as error:
        print(f"run_suite: package {error} is not installed in this environment: "
              "run './uvms setup', then 'source scripts/env.sh'", file=sys.stderr)
        return 1
    processes = {name: subprocess.Popen(command) for name, command in commands.items()}
    try:
        observations = _observe(args.duration)
        exit_codes = {name: process.poll() for name, process in processes.items()}
    finally:
        _stop(processes)
    lines, ok = summarise(observations, exit_codes)
    print("\n".join(lines))
    return 0 if ok else 1


def entry_point() -> None:
    """Console-script entry of ``ros2 run uvms_mission run_suite``."""
    raise SystemExit(main())
