"""The main job end to end: the node executables talk over DDS and the run is recorded."""

from __future__ import annotations

import collections
import subprocess
from pathlib import Path

import pytest

from support.ros_env import INSTALL, require_built_workspace
from uvms_mission.bag import read_messages


@pytest.mark.dds
def test_run_suite_reports_every_topic_from_its_node_and_records_them(tmp_path: Path) -> None:
    require_built_workspace()
    executable = INSTALL / "uvms_mission" / "lib" / "uvms_mission" / "run_suite"
    run = tmp_path / "run"
    result = subprocess.run([str(executable), "--duration", "4", "--output", str(run)],
                            capture_output=True, text=True, timeout=120)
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
    recorded = collections.Counter(message.topic for message in read_messages(run / "bag"))
    for topic in expected:
        assert recorded[topic] >= 1, f"{topic} missing from the bag: {recorded}"
    assert f"bag {run / 'bag'}" in report and "complete" in report, report


@pytest.mark.dds
def test_run_suite_refuses_to_overwrite_a_bag(tmp_path: Path) -> None:
    require_built_workspace()
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "metadata.yaml").write_text("old run\n")
    executable = INSTALL / "uvms_mission" / "lib" / "uvms_mission" / "run_suite"
    result = subprocess.run([str(executable), "--output", str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "already holds a bag" in result.stderr
    assert (tmp_path / "bag" / "metadata.yaml").read_text() == "old run\n"


def test_run_suite_rejects_a_non_positive_duration() -> None:
    require_built_workspace()
    executable = INSTALL / "uvms_mission" / "lib" / "uvms_mission" / "run_suite"
    result = subprocess.run([str(executable), "--duration", "0"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "--duration must be positive" in result.stderr
    assert "Traceback" not in result.stderr
