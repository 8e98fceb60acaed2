"""The install layout ``ros2 run`` relies on, and every executable comes up."""

from __future__ import annotations

import os
import time

import pytest
import rclpy

from support.ros_env import EXECUTABLES, INSTALL, PYTHON_PACKAGES, end_probe, require_built_workspace, start


@pytest.fixture(scope="module", autouse=True)
def built_workspace() -> None:
    require_built_workspace()


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_ament_index_marker_and_package_xml(package: str) -> None:
    prefix = INSTALL / package
    marker = prefix / "share" / "ament_index" / "resource_index" / "packages" / package
    assert marker.is_file(), f"missing ament index marker {marker}"
    assert (prefix / "share" / package / "package.xml").is_file()
    assert any((prefix / "share" / package / "config").glob("*.yaml")), "no parameter file installed"


def test_interface_package_is_indexed() -> None:
    marker = INSTALL / "uvms_msgs" / "share" / "ament_index" / "resource_index" / "packages" / "uvms_msgs"
    assert marker.is_file()
    from ament_index_python.packages import get_package_prefix

    assert get_package_prefix("uvms_msgs") == str(INSTALL / "uvms_msgs")


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_executable_installed_under_lib_package(package: str) -> None:
    executable = INSTALL / package / "lib" / package / EXECUTABLES[package]
    assert executable.is_file(), f"{executable} missing"
    assert os.access(executable, os.X_OK), f"{executable} is not executable"


@pytest.mark.dds
@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_executable_comes_up_and_stops_cleanly(package: str) -> None:
    """Start the node as ``ros2 run`` would, see it in the ROS graph, Ctrl-C it."""
    executable = INSTALL / package / "lib" / package / EXECUTABLES[package]
    params = INSTALL / package / "share" / package / "config"
    params_file = next(params.glob("*.yaml"))
    process = start([str(executable), "--ros-args", "--params-file", str(params_file)])
    expected_name = package  # every node is named after its package
    rclpy.init()
    probe = rclpy.create_node(f"layout_probe_{package}")
    try:
        deadline = time.monotonic() + 20.0
        seen = False
        while time.monotonic() < deadline and process.poll() is None and not seen:
            rclpy.spin_once(probe, timeout_sec=0.1)
            seen = expected_name in probe.get_node_names()
        assert seen, f"{expected_name} never appeared in the ROS graph (exit code {process.poll()})"
    finally:
        output = end_probe(probe, process)
    assert process.returncode == 0, f"{executable} exited with {process.returncode}:\n{output}"
    assert "Traceback" not in output, output
