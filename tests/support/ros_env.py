"""Access to the built workspace for tests that start ROS 2 processes.

These tests need ``./uvms setup`` to have run and the environment of
``scripts/env.sh`` (``./uvms test`` provides both). Without it they fail with
a message saying so, never skip silently.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable

import pytest
import rclpy

REPO = Path(__file__).resolve().parents[2]
INSTALL = REPO / "ros2_ws" / "install"
SCENARIO_DIR = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios"
PYTHON_PACKAGES = ("uvms_guidance", "uvms_mission", "uvms_sim", "uvms_bridge")
EXECUTABLES = {
    "uvms_guidance": "guidance_node",
    "uvms_mission": "mission_node",
    "uvms_sim": "sim_node",
    "uvms_bridge": "bridge_node",
}


def require_built_workspace() -> None:
    """Fail the calling test with a clear message when the workspace is not built."""
    if not (INSTALL / "setup.bash").is_file():
        pytest.fail("ros2_ws is not built: run the tests with './uvms test'")
    if "uvms_msgs" not in os.environ.get("AMENT_PREFIX_PATH", ""):
        pytest.fail("the workspace environment is not sourced: run the tests with './uvms test'")


def spin_until(executor: Any, condition: Callable[[], bool], timeout: float = 10.0) -> bool:
    """Spin ``executor`` until ``condition()`` holds or ``timeout`` s of wall time passed; its last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not condition():
        executor.spin_once(timeout_sec=0.02)
    return condition()


def installed_node_command(package: str, executable: str, params_file: str, *overrides: str) -> list[str]:
    """The command ``ros2 run`` would start: the installed executable with its package's parameter
    file, then ``-p`` for each ``name:=value`` of ``overrides``."""
    command = [str(INSTALL / package / "lib" / package / executable), "--ros-args", "--params-file",
               str(INSTALL / package / "share" / package / "config" / params_file)]
    for override in overrides:
        command += ["-p", override]
    return command


def start(command: list[str], cwd: Path | None = None) -> subprocess.Popen[str]:
    """Start a process of the suite with its output captured (stdout and stderr merged)."""
    return subprocess.Popen(command, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def python_command(*args: str) -> list[str]:
    """A command running this interpreter (the venv's) with ``args``."""
    return [sys.executable, *args]


def wait_until(predicate, timeout: float, poll: float = 0.05) -> bool:
    """Poll ``predicate`` until it is true or ``timeout`` s have passed."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll)
    return bool(predicate())


def end_probe(probe: Any, process: subprocess.Popen[str], timeout: float = 15.0) -> str:
    """Destroy the test's rclpy node ``probe`` and shut rclpy down, then stop ``process`` as Ctrl-C would
    (SIGINT, if it still runs); its combined output."""
    probe.destroy_node()
    rclpy.try_shutdown()
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
    return process.communicate(timeout=timeout)[0]
