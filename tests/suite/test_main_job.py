"""The main job end to end: the three node executables talk over DDS."""

from __future__ import annotations

import subprocess

import pytest

from support.ros_env import INSTALL, require_built_workspace


@pytest.mark.dds
def test_run_suite_reports_every_topic_from_its_node() -> None:
    require_built_workspace()
    executable = INSTALL / "uvms_mission" / "lib" / "uvms_mission" / "run_suite"
    result = subprocess.run([str(executable), "--duration", "4"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    report = result.stdout
    assert "suite talked over DDS: yes" in report
    rows = {line.split()[0]: line.split() for line in report.splitlines() if line.startswith("/")}
    expected = {
        "/clock": "uvms_sim",
        "/uvms/joint_states": "uvms_sim",
        "/uvms/operating_state": "uvms_mission",
        "/uvms/reference_joint_states": "uvms_guidance",
        "/uvms/guidance_status": "uvms_guidance",
    }
    for topic, publisher in expected.items():
        assert topic in rows, report
        assert int(rows[topic][1]) >= 1, report
        assert publisher in " ".join(rows[topic][3:]), report


def test_run_suite_rejects_a_non_positive_duration() -> None:
    require_built_workspace()
    executable = INSTALL / "uvms_mission" / "lib" / "uvms_mission" / "run_suite"
    result = subprocess.run([str(executable), "--duration", "0"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "--duration must be positive" in result.stderr
    assert "Traceback" not in result.stderr
