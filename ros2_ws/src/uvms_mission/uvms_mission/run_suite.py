"""The main job: start the suite's executables, watch them talk, record the run to MCAP.

Each node runs as its own process, started from the executable that
``ros2 run`` would start (``<prefix>/lib/<package>/<executable>``) with the
parameter file its package installs; the recorder writes every suite topic to
the bag folder ``<run>/bag``. A probe node in this process subscribes to the
suite's topics for ``--duration`` seconds and reports, per topic, how many
messages arrived and which nodes published them; after the nodes stop, the
bag is read back and summarised. The run fails (exit 1) when a node dies, an
expected topic stays silent, or the bag is incomplete or misses a topic.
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

from uvms_mission.bag import BagError, BagInfo, bag_info, default_bag_name


@dataclass(frozen=True)
class NodeExecutable:
    """One node of the suite as ``ros2 run <package> <executable>`` sees it."""

    package: str
    executable: str
    params_file: str

    def command(self, *overrides: str) -> list[str]:
        """The command line that starts the node with its installed parameters.

        ``overrides`` are ``name:=value`` parameter assignments applied after the file.
        """
        prefix = Path(get_package_prefix(self.package))
        share = Path(get_package_share_directory(self.package))
        command = [
            str(prefix / "lib" / self.package / self.executable),
            "--ros-args",
            "--params-file",
            str(share / "config" / self.params_file),
        ]
        for override in overrides:
            command += ["-p", override]
        return command


# The name the ROS graph gives an endpoint whose node is not discovered yet.
UNDISCOVERED_NODE_NAME = "_NODE_NAME_UNKNOWN_"

RECORDER = NodeExecutable("uvms_mission", "recorder_node", "recorder.yaml")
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


def check_bag(info: BagInfo, expected_topics: Sequence[str]) -> tuple[list[str], bool]:
    """Summarise the recorded bag; it must be complete and hold every expected topic."""
    counts = {topic.name: topic.message_count for topic in info.topics}
    missing = [topic for topic in expected_topics if not counts.get(topic)]
    lines = [f"bag {info.path}: {info.message_count} messages on {len(counts)} topics, "
             f"{info.duration / 1e9:.2f} s, {'complete' if info.complete else 'TRUNCATED'}"]
    if missing:
        lines.append(f"bag misses messages on {missing}")
    return lines, info.complete and not missing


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
    parser.add_argument("--output", type=Path, default=None,
                        help="run folder (default runs/<UTC time>); the bag goes to <run>/bag")
    args = parser.parse_args(argv)
    if not args.duration > 0:
        parser.error(f"--duration must be positive, got {args.duration}")
    run_dir = args.output if args.output is not None else Path("runs") / default_bag_name()
    bag_dir = run_dir / "bag"
    if bag_dir.exists() and any(bag_dir.iterdir()):
        parser.error(f"{bag_dir} already holds a bag; choose another --output")
    try:
        recorder = {"uvms_mission/recorder_node": RECORDER.command(f"output:={bag_dir}")}
        commands = {f"{n.package}/{n.executable}": n.command() for n in SUITE}
    except PackageNotFoundError as error:
        print(f"run_suite: package {error} is not installed in this environment: "
              "run './uvms setup', then 'source scripts/env.sh'", file=sys.stderr)
        return 1
    run_dir.mkdir(parents=True, exist_ok=True)
    # The recorder starts first and stops last, so it sees the whole run.
    recording = {name: subprocess.Popen(command) for name, command in recorder.items()}
    processes = {name: subprocess.Popen(command) for name, command in commands.items()}
    try:
        observations = _observe(args.duration)
        exit_codes = {name: process.poll() for name, process in {**recording, **processes}.items()}
    finally:
        _stop(processes)
        _stop(recording)
    lines, ok = summarise(observations, exit_codes)
    try:
        bag_lines, bag_ok = check_bag(bag_info(bag_dir), [obs.topic for obs in observations])
    except BagError as error:
        bag_lines, bag_ok = [f"bag {bag_dir} unreadable: {error}"], False
    print("\n".join(lines + bag_lines))
    return 0 if ok and bag_ok else 1


def entry_point() -> None:
    """Console-script entry of ``ros2 run uvms_mission run_suite``."""
    raise SystemExit(main())
