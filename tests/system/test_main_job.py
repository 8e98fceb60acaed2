"""The main job's command line (the end-to-end runs are in tests/nodes/test_suite_over_dds.py)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from support.ros_env import INSTALL, require_built_workspace


@pytest.mark.dds
def test_run_suite_refuses_to_overwrite_a_bag(tmp_path: Path) -> None:
    require_built_workspace()
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "metadata.yaml").write_text("old run\n")
    executable = INSTALL / "uvms_bringup" / "lib" / "uvms_bringup" / "run_suite"
    result = subprocess.run([str(executable), "--output", str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "already holds a bag" in result.stderr
    assert (tmp_path / "bag" / "metadata.yaml").read_text() == "old run\n"


@pytest.mark.parametrize("options, reason", [
    (["--timeout", "0"], "--timeout must be positive"),
    (["--compose", "--restart"], "--restart cannot be combined with --compose"),
    (["--domain", "233"], "ROS domain 233 is outside 0..232"),
    (["--domain", "lab"], "ROS domain 'lab' is not an integer"),
    (["--discovery", "everywhere"], "invalid choice: 'everywhere'"),
], ids=["non-positive timeout", "restart of a composed layout", "domain out of range", "domain not a number",
        "unknown discovery"])
def test_run_suite_rejects_bad_options(options: list[str], reason: str) -> None:
    require_built_workspace()
    executable = INSTALL / "uvms_bringup" / "lib" / "uvms_bringup" / "run_suite"
    result = subprocess.run([str(executable), *options], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert reason in result.stderr
    assert "Traceback" not in result.stderr


def test_run_suite_names_a_bad_scenario_file(tmp_path: Path) -> None:
    require_built_workspace()
    executable = INSTALL / "uvms_bringup" / "lib" / "uvms_bringup" / "run_suite"
    result = subprocess.run([str(executable), "--scenario", str(tmp_path / "none.yaml")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "none.yaml" in result.stderr and "Traceback" not in result.stderr
