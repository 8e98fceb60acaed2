"""Main-job runs of §7.1.1 for the DDS tests: starting them, reading their bags, the library-only reference."""

from __future__ import annotations

import shutil
import subprocess
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import rclpy
import yaml

from support.ros_env import INSTALL, REPO, require_built_workspace
from uvms_core.scenario import load_scenario
from uvms_mission.bag import decode_messages
from uvms_mission.mission_run import MissionHistory, MissionStepper
from uvms_ros import topics

SCENARIO = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.1.1.yaml"
RUN_SUITE = INSTALL / "uvms_bringup" / "lib" / "uvms_bringup" / "run_suite"
TICKS = 3200
STEP_NS = 10_000_000
JOINTS = ["q_v1", "q_v2", "q_v3", "q_m1", "q_m2", "q_m3"]


def short_scenario(folder: Path, duration: float) -> Path:
    """§7.1.1 shortened to ``duration`` s in ``folder`` (its chain library copied beside it, where the loader looks)."""
    shutil.copytree(REPO / "ros2_ws" / "src" / "uvms_core" / "chains", folder / "chains", dirs_exist_ok=True)
    (folder / "scenarios").mkdir(exist_ok=True)
    text = SCENARIO.read_text()
    assert "duration: 32.0" in text
    path = folder / "scenarios" / "7.1.1-short.yaml"
    path.write_text(text.replace("duration: 32.0", f"duration: {duration}"))
    return path


def run_main_job(output: Path, *options: str, timeout: float = 240) -> subprocess.CompletedProcess[str]:
    """``run_suite`` on §7.1.1 into ``output`` with ``options``, to its end."""
    require_built_workspace()
    return subprocess.run([str(RUN_SUITE), "--scenario", str(SCENARIO), "--output", str(output), *options],
                          capture_output=True, text=True, timeout=timeout)


@contextmanager
def job_beside(node: Any, scenario: Path, output: Path) -> Iterator[subprocess.Popen[str]]:
    """``run_suite`` on ``scenario`` into ``output`` on the test session's domain (``--domain env``), so
    the test's rclpy ``node`` talks with it; output merged, no review. On leaving, a job still running is
    killed, ``node`` destroyed and rclpy shut down."""
    process = subprocess.Popen([str(RUN_SUITE), "--scenario", str(scenario), "--output", str(output),
                                "--no-review", "--domain", "env"],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        yield process
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate(timeout=30)
        node.destroy_node()
        rclpy.try_shutdown()


def start_main_job(output: Path, *options: str, new_session: bool = False) -> subprocess.Popen[str]:
    """``run_suite`` on §7.1.1 into ``output`` with ``options``, started (output captured); with
    ``new_session`` it and its nodes form a process group of their own (its id: the job's pid)."""
    require_built_workspace()
    return subprocess.Popen([str(RUN_SUITE), "--scenario", str(SCENARIO), "--output", str(output), *options],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=new_session)


def node_pid(job: subprocess.Popen[str], package: str, executable: str, deadline: float) -> int | None:
    """The pid of the job's child running ``lib/<package>/<executable>`` (None at ``deadline``)."""
    while time.monotonic() < deadline:
        found = subprocess.run(["pgrep", "-P", str(job.pid), "-f", f"lib/{package}/{executable}"],
                               capture_output=True, text=True).stdout.split()
        if found:
            return int(found[0])
        time.sleep(0.1)
    return None


def wait_for_recorded(metadata: Path, count: int, deadline: float) -> bool:
    """Wait until the bag's metadata.yaml reports at least ``count`` messages (False at ``deadline``)."""
    while time.monotonic() < deadline:
        try:
            recorded = yaml.safe_load(metadata.read_text())["rosbag2_bagfile_information"]["message_count"]
        except (OSError, yaml.YAMLError, KeyError, TypeError):
            recorded = 0
        if recorded >= count:
            return True
        time.sleep(0.05)
    return False


def joint_states(bag: Path) -> dict[int, np.ndarray]:
    """Recorded actual joints by stamp (ns), in JOINTS order (a tick sent again appears once)."""
    out = {}
    for message, decoded in decode_messages(bag):
        if message.topic == "/uvms/joint_states":
            assert list(decoded.name) == JOINTS
            out[decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec] = np.array(decoded.position)
    return out


def recorded_joints(bag: Path, namespace: str = "") -> dict[int, dict[str, float]]:
    """Recorded actual joints of any scenario run in ``namespace`` by stamp (ns), by name (a tick sent
    again appears once)."""
    topic = topics.qualified(topics.JOINT_STATES, namespace)
    return {decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec: dict(zip(decoded.name, decoded.position))
            for message, decoded in decode_messages(bag) if message.topic == topic}


def deviation_from_library(joints: dict[int, dict[str, float]], history: MissionHistory, step_ns: int) -> float:
    """The largest |recorded − library| (m or rad) over the library run's ticks and the recorded joints
    (``joints`` by stamp, as :func:`recorded_joints`; a tick missing from it raises KeyError)."""
    return max(abs(value - history.q[k, history.variables.index(joint)])
               for k in range(len(history.t)) for joint, value in joints[k * step_ns].items())


def library_only() -> dict[int, np.ndarray]:
    """§7.1.1 with the library alone (MissionStepper: same step, integrator and task), by stamp (ns)."""
    stepper = MissionStepper(load_scenario(SCENARIO))
    columns = [stepper.variables.index(j) for j in JOINTS]
    states = {0: stepper.positions()[columns]}
    for k in range(TICKS):
        stepper.tick(k * STEP_NS / 1e9)
        states[(k + 1) * STEP_NS] = stepper.positions()[columns]
    return states
