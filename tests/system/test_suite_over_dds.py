"""§7.1.1 through the three nodes over DDS (lockstep), against the library alone and the closed form.

One main-job run per module (plus a second for determinism, one with the nodes
composed in one process, and one killed mid-run per node): they take seconds
of wall time each, so the checks share them.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from support.scene_markers import recorded_description, recorded_markers, urdf_positions
from support.suite_runs import (
    JOINTS,
    TICKS,
    joint_states,
    library_only,
    node_pid,
    run_main_job,
    start_main_job,
    wait_for_recorded,
)
from uvms_mission.bag import bag_info

L_V3, LINKS = 2.65, (2.0, 2.0, 2.15)

pytestmark = pytest.mark.dds


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Two main-job runs of §7.1.1; each must end with exit 0."""
    folders = []
    for i in range(2):
        folder = tmp_path_factory.mktemp(f"run{i}")
        # The first run is reviewed as the main job does (without the animation); the second is not.
        result = run_main_job(folder, "--no-animation" if i == 0 else "--no-review")
        assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
        folders.append(folder)
    return folders


@pytest.fixture(scope="module")
def composed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A main-job run with mission, guidance and sim in one process (``--compose``); it must end with exit 0."""
    folder = tmp_path_factory.mktemp("composed")
    result = run_main_job(folder, "--compose", "--no-review")
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return folder


def _end_effector(q: np.ndarray) -> np.ndarray:
    """Planar RRR on the PPR vehicle, closed form: (x, y) of the end effector (m)."""
    x, y, psi, q1, q2, q3 = q
    bx, by = x + L_V3 * np.cos(psi), y + L_V3 * np.sin(psi)
    a1, a2, a3 = psi + q1, psi + q1 + q2, psi + q1 + q2 + q3
    return np.array([bx + LINKS[0] * np.cos(a1) + LINKS[1] * np.cos(a2) + LINKS[2] * np.cos(a3),
                     by + LINKS[0] * np.sin(a1) + LINKS[1] * np.sin(a2) + LINKS[2] * np.sin(a3)])


def test_dds_run_matches_the_library_only_run_to_1e9(runs: list[Path]) -> None:
    recorded = joint_states(runs[0] / "bag")
    expected = library_only()
    assert sorted(recorded) == sorted(expected)
    worst = max(float(np.max(np.abs(recorded[s] - expected[s]))) for s in expected)
    assert worst <= 1e-9, worst


def test_composed_run_records_the_same_joints_as_separate_processes(runs: list[Path], composed: Path) -> None:
    separate, together = joint_states(runs[0] / "bag"), joint_states(composed / "bag")
    assert sorted(together) == sorted(separate)
    assert all(np.array_equal(together[s], separate[s]) for s in separate)
    summary = json.loads((composed / "summary.json").read_text())
    assert summary["ok"] and summary["outcome"] == "run complete" and summary["held_ticks"] == 0


def test_main_job_reviews_the_run_with_the_end_effector_error_seen_here(runs: list[Path]) -> None:
    recorded = joint_states(runs[0] / "bag")
    p0 = _end_effector(recorded[0])
    from uvms_mission.trajectories import LinearPoly
    path = LinearPoly([0.0, 8.0, 16.0, 24.0, 32.0], [p0[0] + d for d in (0.0, 2.2, 0.0, 2.2, 0.0)])
    worst = max(float(np.hypot(*(_end_effector(q) - np.array([path.at(s / 1e9).position, p0[1]]))))
                for s, q in recorded.items())
    review = runs[0] / "review"
    kpis = json.loads((review / "kpis.json").read_text())["kpis"]
    assert kpis["ee_position_error_max"]["value"] == pytest.approx(worst, rel=1e-6, abs=1e-12)
    html = (review / "report.html").read_text()
    for image in ("task.png", "joints.png", "scene.png", "guidance.png"):
        assert (review / image).is_file() and image in html
    assert not (runs[1] / "review").exists()


def test_end_effector_error_from_recorded_joints_is_below_a_millimetre(runs: list[Path]) -> None:
    recorded = joint_states(runs[0] / "bag")
    p0 = _end_effector(recorded[0])
    # The §7.1.1 task: x moves 2.2 m and back twice (quintic rest-to-rest, 8 s legs), y constant.
    from uvms_mission.trajectories import LinearPoly
    path = LinearPoly([0.0, 8.0, 16.0, 24.0, 32.0], [p0[0] + d for d in (0.0, 2.2, 0.0, 2.2, 0.0)])
    errors = [np.hypot(*(_end_effector(q) - np.array([path.at(s / 1e9).position, p0[1]])))
              for s, q in recorded.items()]
    assert max(errors) <= 1e-3, max(errors)


def test_recorded_markers_put_the_end_effector_where_the_thesis_task_says(runs: list[Path]) -> None:
    markers = recorded_markers(runs[0] / "bag")
    assert sorted(markers) == [k * 100_000_000 for k in range(321)]   # 10 Hz of sim time, t = 0 .. 32 s
    recorded = joint_states(runs[0] / "bag")
    p0 = _end_effector(recorded[0])
    from uvms_mission.trajectories import LinearPoly
    path = LinearPoly([0.0, 8.0, 16.0, 24.0, 32.0], [p0[0] + d for d in (0.0, 2.2, 0.0, 2.2, 0.0)])
    errors = [np.hypot(*(frame[("end_effectors", 0)][0, :2] - [path.at(stamp / 1e9).position, p0[1]]))
              for stamp, frame in markers.items()]
    assert max(errors) <= 1e-3, max(errors)
    vehicle = markers[0][("vehicles", 0)][0]
    np.testing.assert_allclose(vehicle, [(2.65 - 1.0) / 2, 0.0, 0.0], atol=1e-9)   # box centre, vehicle at rest
    # The target is the latest q_d sample stamped before the frame: at most two steps (20 ms) behind its
    # stamp, at a task speed of at most 1.875 * 2.2 m / 8 s = 0.52 m/s.
    assert max(abs(markers[s][("task_target", 0)][0, 0] - path.at(s / 1e9).position) for s in markers if s) < 0.011


def test_the_recorded_robot_description_moves_like_the_recorded_markers(runs: list[Path]) -> None:
    description = recorded_description(runs[0] / "bag")
    recorded, markers = joint_states(runs[0] / "bag"), recorded_markers(runs[0] / "bag")
    for stamp in list(markers)[::40]:
        (end,) = urdf_positions(description, dict(zip(JOINTS, recorded[stamp])), ["m1_link_3"])
        np.testing.assert_allclose(end, markers[stamp][("end_effectors", 0)][0], atol=1e-9)


def test_two_runs_record_the_same_scene_markers(runs: list[Path], composed: Path) -> None:
    first, second, together = (recorded_markers(r / "bag") for r in (*runs, composed))
    assert sorted(first) == sorted(second) == sorted(together)
    for other in (second, together):
        assert all(first[s].keys() == other[s].keys() and all(np.array_equal(first[s][k], other[s][k])
                                                               for k in first[s]) for s in first)


def test_two_runs_record_identicaljoint_states(runs: list[Path]) -> None:
    first, second = (joint_states(r / "bag") for r in runs)
    assert sorted(first) == sorted(second)
    assert all(np.array_equal(first[s], second[s]) for s in first)


@pytest.mark.parametrize("layout", ["separate", "composed"])
def test_bag_holds_every_topic_with_schema_qos_and_one_message_per_tick(runs: list[Path], composed: Path,
                                                                       layout: str) -> None:
    info = bag_info((runs[0] if layout == "separate" else composed) / "bag")
    assert info.complete
    topics = {t.name: t for t in info.topics}
    expected = {"/clock": TICKS + 1, "/uvms/joint_states": TICKS + 1, "/uvms/task_reference": TICKS + 1,
                "/uvms/reference_joint_states": TICKS, "/uvms/guidance_status": TICKS,
                "/uvms/active_chain": 1, "/uvms/operating_state": 1, "/uvms/scene_markers": 321,
                "/robot_description": 1}
    for name, count in expected.items():
        assert topics[name].message_count == count, (name, topics[name].message_count)
        assert topics[name].type_name, name
        profiles = yaml.safe_load(topics[name].offered_qos_profiles)
        assert profiles and profiles[0]["reliability"] == "reliable", name
    for name in ("/uvms/active_chain", "/uvms/operating_state", "/robot_description"):
        assert yaml.safe_load(topics[name].offered_qos_profiles)[0]["durability"] == "transient_local"


def test_summary_reports_the_run(runs: list[Path]) -> None:
    summary = json.loads((runs[0] / "summary.json").read_text())
    assert summary["ok"] and summary["ticks"] == TICKS
    assert summary["max_task_error"] < 1e-3 and summary["max_closure_residual"] < 1e-3
    assert summary["held_ticks"] == 0 and summary["real_time_factor"] > 1.0
    assert summary["operating_states"] == ["revision 1: uvms1: stationary"]
    assert "real-time factor" in (runs[0] / "summary.txt").read_text()


@pytest.mark.parametrize(("package", "executable"), [("uvms_guidance", "guidance_node"),
                                                   ("uvms_mission", "mission_node"), ("uvms_sim", "sim_node"),
                                                   ("uvms_mission", "recorder_node"),
                                                   ("uvms_bringup", "suite_container")])
def test_killing_any_node_mid_run_ends_the_run_with_a_clear_message(tmp_path: Path, package: str,
                                                                    executable: str) -> None:
    layout = ["--compose"] if executable == "suite_container" else []
    process = start_main_job(tmp_path, *layout)
    try:
        deadline = time.monotonic() + 60
        victim = node_pid(process, package, executable, deadline)
        assert victim is not None, f"{executable} never started"
        # Well into the run: the recorder has flushed a chunk (its metadata counts are rewritten at each).
        assert wait_for_recorded(tmp_path / "bag" / "metadata.yaml", 1000, deadline), \
            "the run recorded no 1000 messages before the deadline"
        subprocess.run(["kill", "-KILL", str(victim)], check=True)
        stdout, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            process.communicate(timeout=30)
    assert process.returncode == 1
    assert f"node {package}/{executable} died mid-run (killed by SIGKILL)" in stdout, stdout + stderr
    info = bag_info(tmp_path / "bag")  # readable, complete or not (a killed recorder leaves no index)
    counts = {t.name: t.message_count for t in info.topics}
    assert 0 < counts["/uvms/joint_states"] < TICKS + 1
    assert info.complete == (executable != "recorder_node")


def test_killing_the_whole_process_group_leaves_a_bag_that_recovers(tmp_path: Path) -> None:
    """SIGKILL to the main job and every node at once (a power cut of the computer, ``kill -9 -PGID``): the bag
    reads up to near the kill, and ``bag recover`` makes it complete and indexed again."""
    job = start_main_job(tmp_path, "--no-review", new_session=True)
    try:
        assert wait_for_recorded(tmp_path / "bag" / "metadata.yaml", 1000, time.monotonic() + 90), \
            "the run recorded no 1000 messages before the deadline"
        os.killpg(job.pid, signal.SIGKILL)
        job.communicate(timeout=30)
    finally:
        if job.poll() is None:
            job.kill()
            job.communicate(timeout=30)
    assert job.returncode == -signal.SIGKILL
    # Killed processes may linger as zombies until reaped; none of the group may still run.
    listing = subprocess.run(["ps", "-o", "pid=,stat=", "-g", str(job.pid)], capture_output=True, text=True).stdout
    running = [line for line in listing.splitlines() if not line.split()[1].startswith("Z")]
    assert not running, f"processes of the group still running: {running}"
    cut = bag_info(tmp_path / "bag")
    assert not cut.complete
    readable = {t.name: t.message_count for t in cut.topics}
    assert 1000 <= sum(readable.values()) < 5 * TICKS
    recovered = subprocess.run([sys.executable, "-m", "uvms_mission.bag", "recover", str(tmp_path / "bag")],
                               capture_output=True, text=True, timeout=60)
    assert recovered.returncode == 0, recovered.stdout + recovered.stderr
    info = bag_info(tmp_path / "bag")
    assert info.complete and {t.name: t.message_count for t in info.topics} == readable
    assert len(joint_states(tmp_path / "bag")) == readable["/uvms/joint_states"]
