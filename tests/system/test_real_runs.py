"""The review of bags recorded by real runs of the main job, checked against the raw messages.

One module-scoped set of runs: short copies (``time.duration`` cut) of §7.1.1 (task chain closes
the circuit, vehicle still), §7.1.2b hybrid (the vehicle turns; operating-state switches) and §7.4.1
(two vehicles, four grasps, an imposed object pose). Each runs the installed executables over DDS in a private
ROS domain, so other runs on the machine cannot cross-talk into the bag.
"""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from support.ros_env import INSTALL, SCENARIO_DIR, require_built_workspace
from uvms_core.scenario import load_scenario
from uvms_core.scene_builder import build_scene
from uvms_mission.bag import decode_messages
from uvms_mission.review import compare, review

from .synthetic import REPO, planar_end_effector, truncate

pytestmark = pytest.mark.dds

RUN_SUITE = INSTALL / "uvms_bringup" / "lib" / "uvms_bringup" / "run_suite"
# scenario file and shortened duration (s); §7.1.2b keeps its mobile episode (7 s to about 7.75 s)
RUNS = {"7.1.1": ("7.1.1.yaml", 4.0), "7.1.2b": ("7.1.2b-hybrid.yaml", 8.5), "7.4.1": ("7.4.1.yaml", 3.0)}
IMAGES = {"task.png", "joints.png", "trajectories.png", "scene.png", "guidance.png", "animation.gif"}
RUN_TIMEOUT = 120.0                          # s of wall time per run


def messages(run: Path) -> dict[str, list[Any]]:
    """Decoded messages per topic, in log order (mcap-ros2-support, independent of the review's decoder)."""
    out: dict[str, list[Any]] = defaultdict(list)
    for record, message in decode_messages(run / "bag"):
        out[record.topic].append(message)
    return out


def stamp_ns(message: Any) -> int:
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def wrap(angle: float) -> float:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def kpis(run: Path) -> dict[str, dict[str, Any]]:
    return json.loads((run / "review" / "kpis.json").read_text())["kpis"]


@pytest.fixture(scope="module")
def real_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Run folders of the three short runs, each reviewed (with animation) into ``<run>/review``."""
    require_built_workspace()
    root = tmp_path_factory.mktemp("real")
    (root / "chains").symlink_to(REPO / "ros2_ws" / "src" / "uvms_core" / "chains")
    (root / "scenarios").mkdir()
    runs = {}
    for name, (file, duration) in RUNS.items():
        scenario = root / "scenarios" / f"{name}-short.yaml"
        scenario.write_text(f"extends: {SCENARIO_DIR / file}\ntime: {{duration: {duration}}}\n")
        run = root / name
        result = subprocess.run([str(RUN_SUITE), "--scenario", str(scenario), "--output", str(run), "--no-review",
                                 "--timeout", str(RUN_TIMEOUT)], capture_output=True, text=True,
                                timeout=RUN_TIMEOUT + 30)
        assert result.returncode == 0, f"run {name} failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
        review(run)
        runs[name] = run
    return runs


def test_task_error_is_measured_by_closure_of_the_scene(real_runs: dict[str, Path]) -> None:
    """§7.1.1: q_a of the task chain is the arm's end-effector pose (closed-form planar FK here)."""
    raw = messages(real_runs["7.1.1"])
    actual = {stamp_ns(m): dict(zip(m.name, m.position)) for m in raw["/uvms/joint_states"]}
    assert not any(name.startswith("q_t") for q in actual.values() for name in q)   # the sim sends hardware only
    norms = {}
    for desired in raw["/uvms/task_reference"]:
        q = actual[stamp_ns(desired)]
        pose = planar_end_effector(np.array([q["q_v1"], q["q_v2"], q["q_v3"]]),
                                   np.array([q["q_m1"], q["q_m2"], q["q_m3"]]))
        q_a = {**q, "q_t1": pose[0], "q_t2": pose[1], "q_t3": pose[2]}
        errors = [wrap(v - q_a[n]) if n in ("q_v3", "q_t3") else v - q_a[n]
                  for n, v in zip(desired.name, desired.position)]
        norms[stamp_ns(desired)] = float(np.linalg.norm(errors))
    found = kpis(real_runs["7.1.1"])
    assert max(norms.values()) > 1e-7        # the defect: it read 0 when q_t was looked up in the joint states
    assert found["task_error_max"]["value"] == pytest.approx(max(norms.values()), rel=1e-8)
    assert found["task_error_rms"]["value"] == pytest.approx(np.sqrt(np.mean(np.square(list(norms.values())))),
                                                             rel=1e-8)
    assert "note" not in found["task_error_max"]
    assert_guidance_agrees(raw, norms)


def assert_guidance_agrees(raw: dict[str, list[Any]], norms: dict[int, float]) -> None:
    """Guidance measures q_a the same way (Eq. 7.3) in its own process: its task error of every tick it
    answered (all but the last instant) is the one computed here."""
    reported = {stamp_ns(m): m.task_error for m in raw["/uvms/guidance_status"]}
    assert len(reported) == len(norms) - 1 and set(reported) < set(norms)
    assert [reported[k] for k in sorted(reported)] == pytest.approx([norms[k] for k in sorted(reported)], abs=1e-12)


def grasp_scene_task_errors(raw: dict[str, list[Any]], scenario: Path) -> dict[int, float]:
    """‖wrap(q_d − q_a)‖ per task-reference stamp of a grasp scene: q_a of the grasp chains by the scene's
    closure coordinates with the object at q_d; the object pose itself is imposed (not in the norm)."""
    built = build_scene(load_scenario(scenario))
    scene, start = built.scene, built.scene.positions.copy()
    actual = {stamp_ns(m): dict(zip(m.name, m.position)) for m in raw["/uvms/joint_states"]}
    grasps = [c.name for c in built.scenario.chains if c.type == "grasp"]
    norms = {}
    for desired in raw["/uvms/task_reference"]:
        scene.set_positions(start)
        scene.set_positions({built.scene_name[n]: v for n, v in actual[stamp_ns(desired)].items()})
        scene.set_positions({built.scene_name[n]: v for n, v in zip(desired.name, desired.position)
                             if n.startswith("q_t")})
        q_a = dict(actual[stamp_ns(desired)])
        for grasp in grasps:
            spec = next(c for c in built.scenario.chains if c.name == grasp).spec
            q_a.update(zip(spec.variables, scene.closure_coordinates(grasp)))
        revolute = dict(zip(built.variables, scene.revolute_mask))
        errors = [wrap(v - q_a[n]) if revolute[n] else v - q_a[n] for n, v in zip(desired.name, desired.position)
                  if not n.startswith("q_t")]
        norms[stamp_ns(desired)] = float(np.linalg.norm(errors))
    return norms


def test_grasp_scene_measures_the_grasps_and_not_the_imposed_object(real_runs: dict[str, Path]) -> None:
    run = real_runs["7.4.1"]
    raw = messages(run)
    status = raw["/uvms/guidance_status"]
    norms = grasp_scene_task_errors(raw, Path(raw["/uvms/active_chain"][-1].scenario_file))
    found = kpis(run)
    assert found["task_error_max"]["value"] == pytest.approx(max(norms.values()), rel=1e-8)
    assert found["task_error_max"]["value"] > 0
    assert_guidance_agrees(raw, norms)
    assert "q_t1, q_t2, q_t3: imposed, not measured" in found["task_error_max"]["note"]
    per_variable = found["task_error_max"]["detail"]
    assert per_variable["q_t1"] is None and per_variable["q_r11_1"] > 0
    # The hardware realises guidance's q_r exactly here, so the closure of the recorded joints with the
    # virtual chains at q_r is guidance's own closure residual.
    assert found["closure_residual_fk_max"]["value"] == pytest.approx(max(m.closure_residual for m in status), rel=1e-9)
    assert 0 < found["grasp_position_error_max"]["value"] < 1e-3


def test_real_time_factor_comes_from_the_run_complete_diagnostic(real_runs: dict[str, Path]) -> None:
    for run in real_runs.values():
        finals = [{kv.key: kv.value for kv in s.values} for m in messages(run)["/diagnostics"] for s in m.status
                  if s.message.startswith("run complete")]
        assert len(finals) == 1
        found = kpis(run)["real_time_factor"]
        assert found["value"] == pytest.approx(float(finals[0]["real_time_factor"]), rel=1e-12)
        assert found["detail"]["wall_time_s"] == pytest.approx(float(finals[0]["wall_time"]), rel=1e-12)


def test_guidance_and_switch_kpis_match_the_raw_messages(real_runs: dict[str, Path]) -> None:
    for run in real_runs.values():
        raw = messages(run)
        status = raw["/uvms/guidance_status"]
        solved = np.array([m.solve_time for m in status if not m.flags & 4])
        states = [tuple(s.state for s in m.systems) for m in raw["/uvms/operating_state"]]
        found = kpis(run)
        assert found["solve_time_median"]["value"] == pytest.approx(np.median(solved) * 1e3, rel=1e-12)
        assert found["solve_time_p99"]["value"] == pytest.approx(np.percentile(solved, 99) * 1e3, rel=1e-12)
        assert found["condition_number_max"]["value"] == pytest.approx(max(m.condition_number for m in status))
        assert found["guidance_held_ticks"]["value"] == sum(bool(m.flags & 4) for m in status) == 0
        assert found["state_switches"]["value"] == sum(a != b for a, b in zip(states, states[1:]))


def test_switch_kpis_match_the_operating_state_messages(real_runs: dict[str, Path]) -> None:
    """§7.1.2b: switch times from the operating-state stamps, velocity jumps from consecutive joint states."""
    raw = messages(real_runs["7.1.2b"])
    states = [(stamp_ns(m) * 1e-9, tuple(s.state for s in m.systems)) for m in raw["/uvms/operating_state"]]
    switches = [t for (t, state), (_t, before) in zip(states[1:], states) if state != before]
    times = np.array([stamp_ns(m) for m in raw["/uvms/joint_states"]]) * 1e-9
    velocities = np.array([m.velocity for m in raw["/uvms/joint_states"]])
    jumps = [max(float(np.max(np.abs(velocities[k] - velocities[k - 1])))
                 for k in range(1, len(times)) if abs(times[k] - t) <= 0.05 + 1e-6) for t in switches]
    found = kpis(real_runs["7.1.2b"])
    assert found["state_switches"]["value"] == len(switches)
    assert [entry["time"] for entry in found["state_switches"]["detail"]] == pytest.approx(switches, abs=1e-9)
    assert [entry["velocity_jump"] for entry in found["state_switches"]["detail"]] == pytest.approx(jumps)
    assert found["velocity_jump_at_switch_max"]["value"] == (pytest.approx(max(jumps)) if jumps else None)


def test_vehicle_motion_of_a_turning_vehicle(real_runs: dict[str, Path]) -> None:
    """§7.1.2b: the vehicle turns on the spot (q_v3 imposed), so it moves (turns) without travelling."""
    for name in ("7.1.1", "7.1.2b"):
        joints = messages(real_runs[name])["/uvms/joint_states"]
        times = np.array([stamp_ns(m) for m in joints]) * 1e-9
        pose = np.array([[dict(zip(m.name, m.position))[n] for n in ("q_v1", "q_v2", "q_v3")] for m in joints])
        dt = np.diff(times)
        travel = np.hypot(*np.diff(pose[:, :2], axis=0).T)
        moving = (travel > 0.01 * dt) | (np.abs(np.diff(pose[:, 2])) > 0.01 * dt)
        found = kpis(real_runs[name])
        assert found["vehicle_travel"]["value"] == pytest.approx(np.sum(travel), abs=1e-12)
        assert found["vehicle_time_moving"]["value"] == pytest.approx(np.sum(dt[moving]), abs=1e-9)
    assert kpis(real_runs["7.1.2b"])["vehicle_time_moving"]["value"] > 1.0
    assert kpis(real_runs["7.1.1"])["vehicle_time_moving"]["value"] == 0


def test_report_of_a_real_run_embeds_every_image_and_every_file_exists(real_runs: dict[str, Path]) -> None:
    for run in real_runs.values():
        folder = run / "review"
        text = (folder / "report.html").read_text()
        tags = re.findall(r'<img src="data:image/(\w+);base64,([^"]+)" data-file="([^"]+)"', text)
        assert {name for _kind, _data, name in tags} == IMAGES
        for kind, data, name in tags:
            assert base64.b64decode(data) == (folder / name).read_bytes() and kind == name.rsplit(".", 1)[1]
        for link in re.findall(r'href="([^"]+)"', text):
            assert (folder / link).is_file()
        assert "<strong>warning" not in text


def test_compare_two_real_runs(real_runs: dict[str, Path], tmp_path: Path) -> None:
    a, b = real_runs["7.1.1"], real_runs["7.1.2b"]
    output, differences = compare(a, b, tmp_path / "cmp")
    first, second = kpis(a), kpis(b)
    for name in ("task_error_max", "vehicle_time_moving", "solve_time_median", "real_time_factor"):
        assert differences[name]["b_minus_a"] == pytest.approx(second[name]["value"] - first[name]["value"]), name
    assert differences["vehicle_time_moving"]["b_minus_a"] > 1.0
    saved = json.loads((output / "compare.json").read_text())
    assert saved["kpis"]["task_error_max"]["b_minus_a"] == pytest.approx(differences["task_error_max"]["b_minus_a"])
    assert 'data-file="compare.png"' in (output / "compare.html").read_text()


def test_a_real_bag_cut_short_still_reviews(real_runs: dict[str, Path], tmp_path: Path) -> None:
    """A recorder killed mid-run leaves a file without summary: what was written before reviews."""
    cut = truncate(real_runs["7.4.1"], tmp_path / "killed", 0.5)
    shutil.rmtree(cut / "review")
    result = review(cut, animation=False)
    raw = messages(cut)
    full = len(messages(real_runs["7.4.1"])["/uvms/joint_states"])
    assert 0 < len(raw["/uvms/joint_states"]) < full and "/diagnostics" not in raw
    document = json.loads(result.kpi_json.read_text())
    assert document["complete"] is False
    found = document["kpis"]
    assert found["real_time_factor"]["value"] is None
    assert found["real_time_factor"]["note"] == ("not available: no 'run complete' diagnostic in the bag "
                                                 "(the recording was cut short)")
    kept = {stamp_ns(m) for m in raw["/uvms/joint_states"]} & {stamp_ns(m) for m in raw["/uvms/task_reference"]}
    norms = grasp_scene_task_errors(messages(real_runs["7.4.1"]), Path(raw["/uvms/active_chain"][-1].scenario_file))
    assert found["task_error_max"]["value"] == pytest.approx(max(norms[k] for k in kept), rel=1e-8)
