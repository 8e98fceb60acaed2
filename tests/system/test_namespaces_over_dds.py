"""Two main jobs in the namespaces /rov1 and /rov2 at once on one ROS domain.

Every suite topic of a namespaced run, ``/clock`` and ``/diagnostics`` included, lies under its
namespace (``run_suite --namespace``), so two suites share a domain without hearing each other:
each bag holds only its own namespace's topics, one joint state per tick, and the library run's
joints; each summary counts only its own nodes' messages. Both jobs are put on the session's
domain (``--domain env``; on their own each would take a domain of its own).
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

from support.suite_runs import SCENARIO, STEP_NS, TICKS, deviation_from_library, recorded_joints, start_main_job
from uvms_core.scenario import load_scenario
from uvms_mission.bag import bag_info
from uvms_mission.mission_run import run_mission

pytestmark = pytest.mark.dds

NAMESPACES = ("rov1", "rov2")


def test_two_suites_in_namespaces_share_a_domain_without_crossing(tmp_path: Path) -> None:
    jobs = {ns: start_main_job(tmp_path / ns, "--namespace", ns, "--no-animation", "--domain", "env")
            for ns in NAMESPACES}
    outputs = {}
    for ns, job in jobs.items():
        try:
            outputs[ns] = job.communicate(timeout=600)
        except subprocess.TimeoutExpired:
            for other in jobs.values():
                other.kill()
            pytest.fail(f"the job in /{ns} did not end within 600 s")
    library = run_mission(load_scenario(SCENARIO))
    for ns, (stdout, stderr) in outputs.items():
        assert jobs[ns].returncode == 0, f"/{ns}: {stdout[-2000:]}\n{stderr[-2000:]}"
        info = bag_info(tmp_path / ns / "bag")
        names = {topic.name for topic in info.topics}
        assert names and all(name.startswith(f"/{ns}/") for name in names), names
        assert f"/{ns}/clock" in names and f"/{ns}/uvms/joint_states" in names
        joints = recorded_joints(tmp_path / ns / "bag", ns)
        assert sorted(joints) == [k * STEP_NS for k in range(TICKS + 1)]
        assert deviation_from_library(joints, library, STEP_NS) <= 1e-9
        summary = json.loads((tmp_path / ns / "summary.json").read_text())
        assert summary["ok"] and summary["messages_lost"] == {}
        assert summary["ros_domain"] == int(os.environ["ROS_DOMAIN_ID"])
        assert sorted(summary["counted_nodes"]) == ["uvms_guidance", "uvms_mission", "uvms_scene_view", "uvms_sim"]
        assert (tmp_path / ns / "review" / "report.html").is_file()
