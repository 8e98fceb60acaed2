"""Restarts mid-run (``run_suite --restart``): mission and guidance resume; the sim's death still ends the run.

Each test runs §7.1.1 through the main job, kills one node with SIGKILL once
the bag holds a third of the run, and lets the job go on. The sim sends the
waiting tick again every 0.5 s; the restarted node answers it from the
latched active chain and the tick's messages, and the run ends as usual.
"""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from support.ros_env import SCENARIO_DIR
from support.suite_runs import (
    STEP_NS,
    TICKS,
    deviation_from_library,
    joint_states,
    library_only,
    node_pid,
    recorded_joints,
    start_main_job,
    wait_for_recorded,
)
from uvms_core.scenario import load_scenario
from uvms_mission.bag import bag_info, decode_messages
from uvms_mission.mission_run import run_mission

pytestmark = pytest.mark.dds


def _kill_mid_run(folder: Path, package: str, executable: str, *options: str) -> subprocess.Popen[str]:
    """Start the main job with ``--restart`` (and ``options``), kill ``executable`` a third into the run,
    return the job."""
    job = start_main_job(folder, "--restart", "--no-review", *options)
    deadline = time.monotonic() + 90
    victim = node_pid(job, package, executable, deadline)
    assert victim is not None, f"{executable} never started"
    assert wait_for_recorded(folder / "bag" / "metadata.yaml", 5 * TICKS // 3, deadline), "the run did not get going"
    subprocess.run(["kill", "-KILL", str(victim)], check=True)
    return job


def _finish(job: subprocess.Popen[str]) -> tuple[str, str]:
    try:
        return job.communicate(timeout=180)
    finally:
        if job.poll() is None:
            job.send_signal(signal.SIGINT)
            job.communicate(timeout=30)


def _diagnostics(bag: Path) -> list[str]:
    return [status.message for message, decoded in decode_messages(bag) if message.topic == "/diagnostics"
            for status in decoded.status]


@pytest.mark.parametrize(("package", "executable"), [("uvms_guidance", "guidance_node"),
                                                   ("uvms_mission", "mission_node")])
def test_a_restarted_node_resumes_the_run_and_it_ends_as_the_library_run(tmp_path: Path, package: str,
                                                                         executable: str) -> None:
    stdout, stderr = _finish(_kill_mid_run(tmp_path, package, executable))
    assert f"restart: {package}/{executable} restarted" in stdout and "(killed by SIGKILL)" in stdout, stdout + stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    # The run ends as planned, but a node died in it: completed with faults, the restart listed.
    assert not summary["ok"] and summary["outcome"] == "completed with faults", stdout + stderr
    assert any(fault.startswith("restart: ") for fault in summary["faults"]), summary["faults"]
    assert summary["ticks"] == TICKS and summary["held_ticks"] == 0
    # The restarted node planned from the resent tick alone: the run is the library run, to 1e-9.
    recorded, expected = joint_states(tmp_path / "bag"), library_only()
    assert sorted(recorded) == sorted(expected)
    assert max(float(np.max(np.abs(recorded[s] - expected[s]))) for s in expected) <= 1e-9
    diagnostics = _diagnostics(tmp_path / "bag")
    assert any(m.startswith("tick t = ") and "sent again" in m for m in diagnostics), diagnostics
    # The bag holds what every node alive at the end published; the killed one's counts died with it.
    assert summary["messages_lost"] == {} and sorted(summary["counted_nodes"]) == [
        "uvms_guidance", "uvms_mission", "uvms_scene_view", "uvms_sim"]
    if executable == "mission_node":
        joined = [m for m in diagnostics if m.startswith("joined the run at t = ")]
        assert len(joined) == 1, diagnostics
        revision = int(joined[0].rsplit(" ", 1)[1])
        assert revision > 3  # above any revision the first mission could have reached
        # The first mission's model (and the second's at its start), then the second's as it joined.
        changes = summary["operating_states"]
        assert changes[-1] == f"revision {revision}: uvms1: stationary", changes
        assert changes[:-1] == ["revision 1: uvms1: stationary"] * 2, changes


@pytest.mark.parametrize(("package", "executable"), [("uvms_sim", "sim_node"), ("uvms_mission", "recorder_node")])
def test_the_sim_or_the_recorder_dying_still_ends_the_run(tmp_path: Path, package: str, executable: str) -> None:
    """They are not restarted: the plant's state and the open bag die with them."""
    job = _kill_mid_run(tmp_path, package, executable)
    stdout, stderr = _finish(job)
    assert job.returncode == 1
    assert f"node {package}/{executable} died mid-run (killed by SIGKILL); run stopped" in stdout, stdout + stderr
    assert "restart:" not in stdout
    info = bag_info(tmp_path / "bag")
    assert 0 < {t.name: t.message_count for t in info.topics}["/uvms/joint_states"] < TICKS + 1


def test_a_mission_restarted_after_a_model_change_holds_the_vehicle_where_it_is(tmp_path: Path) -> None:
    """7.1.2b-hybrid, its mission killed a third into the run, after the mobile episode (7.0-7.76 s) that
    moved the vehicle: the new mission starts stationary, as the scenario does, but holds the vehicle where
    it is measured, so the run is still the library run (a hold at the scenario's start sent it 0.4 m
    back in one tick)."""
    scenario = SCENARIO_DIR / "7.1.2b-hybrid.yaml"
    stdout, stderr = _finish(_kill_mid_run(tmp_path, "uvms_mission", "mission_node", "--scenario", str(scenario)))
    summary = json.loads((tmp_path / "summary.json").read_text())
    # The run ends as planned, but a node died in it: completed with faults, the restart listed.
    assert not summary["ok"] and summary["outcome"] == "completed with faults", stdout + stderr
    assert any(fault.startswith("restart: ") for fault in summary["faults"]), summary["faults"]
    assert summary["held_ticks"] == 0 and summary["messages_lost"] == {}
    library = run_mission(load_scenario(scenario))
    recorded = recorded_joints(tmp_path / "bag")
    assert sorted(recorded) == [k * STEP_NS for k in range(len(library.t))]
    worst = deviation_from_library(recorded, library, STEP_NS)
    assert worst <= 1e-9, worst
    changes = summary["operating_states"]
    assert changes[:3] == ["revision 1: uvms1: stationary", "revision 2: uvms1: mobile",
                           "revision 3: uvms1: stationary"], changes
    assert changes[-1].endswith(": uvms1: stationary") and "mobile" not in " ".join(changes[3:]), changes


# 7.1.2b-hybrid whose mobile state, entered at 7.0 s, lasts to the end: a kill a third into the run
# (about 10.7 s) falls in it whatever the machine's pace.
MOBILE_TO_THE_END = """
extends: {base}
name: "7.1.2b-hybrid, mobile to the end"
events:
  - name: q_m2_near_singularity
    system: uvms1
    state: mobile
    enter: {{variable: q_m2, below: 0.1}}
    leave: {{variable: q_m2, above: 10.0}}
    ramp: {{variable: q_m2, target: 0.78, duration: 1.0}}
"""


def test_a_mission_killed_in_a_non_initial_state_joins_in_the_initial_one_without_a_jump(tmp_path: Path) -> None:
    """The new mission cannot know its predecessor was mobile: it joins stationary (the scenario's initial
    state), a switch back that smooth switching makes without a jump, and the guards then switch as the
    measured joints call for (q_m2 drifts below the entry threshold again, about 21 s)."""
    scenario = tmp_path / "mobile-to-the-end.yaml"
    scenario.write_text(MOBILE_TO_THE_END.format(base=SCENARIO_DIR / "7.1.2b-hybrid.yaml"))
    folder = tmp_path / "run"
    stdout, stderr = _finish(_kill_mid_run(folder, "uvms_mission", "mission_node", "--scenario", str(scenario)))
    summary = json.loads((folder / "summary.json").read_text())
    # The run ends as planned, but a node died in it: completed with faults, the restart listed.
    assert not summary["ok"] and summary["outcome"] == "completed with faults", stdout + stderr
    assert any(fault.startswith("restart: ") for fault in summary["faults"]), summary["faults"]
    assert summary["held_ticks"] == 0 and summary["messages_lost"] == {}
    # The task stays tracked to millimetres through the two switches (0.6-1.6 mm in four runs: the
    # error depends on the tick the kill falls on).
    assert summary["max_task_error"] <= 5e-3
    joined = [m for m in _diagnostics(folder / "bag") if m.startswith("joined the run at t = ")]
    assert len(joined) == 1, joined
    revision = int(joined[0].rsplit(" ", 1)[1])
    k = revision - 3  # the tick it joined at (revision k + 3)
    library = run_mission(load_scenario(scenario))
    assert library.states["uvms1"][k] == "mobile"  # the kill fell in the mobile state
    # First mobile, then the new mission's start and its join stationary, then the guard's switch.
    assert summary["operating_states"] == [
        "revision 1: uvms1: stationary", "revision 2: uvms1: mobile", "revision 1: uvms1: stationary",
        f"revision {revision}: uvms1: stationary", f"revision {revision + 1}: uvms1: mobile"], summary
    recorded = recorded_joints(folder / "bag")
    names = sorted(recorded[0])
    q = np.array([[recorded[s][n] for n in names] for s in sorted(recorded)])
    expected = library.q[:, [library.variables.index(n) for n in names]]
    assert float(np.max(np.abs(q[:k + 1] - expected[:k + 1]))) <= 1e-9  # the first mission's part
    # No jump at the join: per-tick changes there stay within those of the library run at the same ticks.
    window = slice(k - 1, k + 20)
    joined_steps = np.abs(np.diff(q, axis=0))[window].max()
    library_steps = np.abs(np.diff(expected, axis=0))[window].max()
    assert joined_steps <= 1.5 * library_steps, (joined_steps, library_steps)
