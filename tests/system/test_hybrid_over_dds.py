"""Every chapter-7 scenario through the three nodes over DDS, against the library-only run (issue 6).

The main job runs each scenario (lockstep, no review); the test reads the bag
and compares it with :func:`uvms_mission.mission_run.run_mission` of the same
file: recorded joints, the published operating-state changes (times, states,
reasons) and guidance's status (no hold, Davies residual, task error). The
runs take ~25 s of wall time each, so two go at once, each on its own DDS
domain. The scene view, an observer whose checks do not depend on the
scenario's kinematics, runs in the scenes of :data:`VIEWED` (a run changing
its chain, a 3D scene of two vehicles) and is left out of the others
(``--no-view``), where its process would only slow two runs on two cores.
"""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from support.guarded import THESIS_EPISODES, VEHICLE_JOINTS, elbow_distance, elbows, within_thesis_episodes
from support.ros_env import INSTALL, SCENARIO_DIR, require_built_workspace
from support.scene_markers import recorded_description, recorded_markers, urdf_positions
from support.suite_runs import deviation_from_library
from uvms_core.guidance_core import FLAG_GUARD_CROSSING, FLAG_HOLD
from uvms_core.scenario import load_scenario
from uvms_mission.bag import decode_messages, read_messages
from uvms_mission.mission_run import MissionHistory, run_mission
from uvms_mission.review import review
from uvms_mission.switching_metrics import moving_intervals

from .independent_fk import SceneFK

pytestmark = pytest.mark.dds

SCENARIOS = ("7.1.2a", "7.1.2b-wpinv", "7.1.2b-hybrid", "7.1.3", "7.1.4", "7.2.1", "7.3.1", "7.3.2", "7.4.1",
             "7.1.1-obstacle", "7.3.1-join", "3d-ur5-mobile", "3d-two-uvms", "3d-panda-limits")
VIEWED = ("7.3.1-join", "3d-two-uvms")
RUN_SUITE = INSTALL / "uvms_bringup" / "lib" / "uvms_bringup" / "run_suite"
PARALLEL = 2


@dataclass
class Recorded:
    """What a DDS run's bag holds, by tick stamp (ns)."""

    joints: dict[int, dict[str, float]]
    states: list[tuple[int, list[tuple[str, str, str]]]]   # (stamp, [(system, state, reason)])
    status: list[tuple[float, float, int, float]]  # (task_error, velocity_residual, flags, closure_residual)
    revisions: list[int]


def _read(bag: Path) -> Recorded:
    recorded = Recorded({}, [], [], [])
    for message, decoded in decode_messages(bag):
        if message.topic == "/uvms/joint_states":
            stamp = decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec
            recorded.joints[stamp] = dict(zip(decoded.name, decoded.position))
        elif message.topic == "/uvms/operating_state":
            stamp = decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec
            recorded.states.append((stamp, [(s.system, s.state_name, s.reason) for s in decoded.systems]))
        elif message.topic == "/uvms/guidance_status":
            recorded.status.append((decoded.task_error, decoded.velocity_residual, decoded.flags,
                                    decoded.closure_residual))
        elif message.topic == "/uvms/active_chain":
            recorded.revisions.append(decoded.revision)
    return recorded


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One main-job run per scenario, PARALLEL at a time, each on a domain of its own (run_suite's --domain
    auto); each must exit 0."""
    require_built_workspace()
    folders = {name: tmp_path_factory.mktemp(name) for name in SCENARIOS}
    pending = list(SCENARIOS)
    while pending:
        batch, pending = pending[:PARALLEL], pending[PARALLEL:]
        started = {}
        for name in batch:
            command = [str(RUN_SUITE), "--scenario", str(SCENARIO_DIR / f"{name}.yaml"),
                       "--output", str(folders[name]), "--no-review", *([] if name in VIEWED else ["--no-view"])]
            with open(folders[name] / "output.log", "w") as log:  # a file, not a pipe nobody reads meanwhile
                started[name] = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
        for name, process in started.items():
            process.wait(timeout=300)
            output = (folders[name] / "output.log").read_text()
            assert process.returncode == 0, f"{name}: {output[-3000:]}"
    return folders


@pytest.fixture(scope="module")
def library() -> dict[str, MissionHistory]:
    """The library-only run of every scenario (smooth switching, the mission node's default)."""
    return {name: run_mission(load_scenario(SCENARIO_DIR / f"{name}.yaml")) for name in SCENARIOS}


@pytest.mark.parametrize("name", SCENARIOS)
def test_dds_run_matches_the_library_run(name: str, runs: dict[str, Path], library: dict[str, MissionHistory]) -> None:
    recorded, history = _read(runs[name] / "bag"), library[name]
    step_ns = round(load_scenario(SCENARIO_DIR / f"{name}.yaml").spec.time.step * 1e9)
    assert sorted(recorded.joints) == [k * step_ns for k in range(len(history.t))]
    worst = deviation_from_library(recorded.joints, history, step_ns)
    assert worst <= 1e-9, worst


@pytest.mark.parametrize("name", SCENARIOS)
def test_published_state_changes_are_the_library_switches(name: str, runs: dict[str, Path],
                                                          library: dict[str, MissionHistory]) -> None:
    recorded, history = _read(runs[name] / "bag"), library[name]
    step = history.t[1] - history.t[0]
    published = recorded.states[1:]  # the first is the initial state, latched at start
    assert recorded.states[0][0] == 0
    assert all(reason == "initial state" for _, _, reason in recorded.states[0][1])
    assert [round(stamp * 1e-9 / step) for stamp, _ in published] == [round(s.t / step) for s in history.switches]
    for (_, systems), switch in zip(published, history.switches):
        assert {system: state for system, state, _ in systems} == dict(switch.states)
        for system, _, reason in systems:
            assert reason.startswith(switch.reasons[system]), (reason, switch.reasons[system])
    assert recorded.revisions == list(range(1, len(history.switches) + 2))


@pytest.mark.parametrize("name", SCENARIOS)
def test_guidance_never_holds_and_tracks_the_task(name: str, runs: dict[str, Path]) -> None:
    status = np.array(_read(runs[name] / "bag").status)
    assert len(status) == len(_read(runs[name] / "bag").joints) - 1
    assert not np.any(status[:, 2].astype(int) & FLAG_HOLD), "a tick held"
    assert not np.any(status[:, 2].astype(int) & FLAG_GUARD_CROSSING), "a plan reached a protected value"
    assert status[:, 1].max() <= 1e-6                                     # ‖N q̇‖, closure law (3.26)
    assert status[:, 0].max() <= 2e-3                                     # ‖q_d − q_a‖ over the primaries
    # Position closure of every circuit after the step: the task tracking error, nothing else.
    assert status[:, 3].max() <= 2e-3


def test_thesis_episodes_over_dds(runs: dict[str, Path]) -> None:
    """§7.1.2 hybrid: one mobile episode 7.0 → 7.75 s; §7.3.2: per-UVMS episodes (thesis figures ± 0.1 s)."""
    def episodes(name: str) -> list[tuple[str, str, float]]:
        changes = []
        for stamp, systems in _read(runs[name] / "bag").states:
            changes += [(system, state, stamp * 1e-9) for system, state, _ in systems]
        return changes

    def mobile_intervals(name: str) -> dict[str, list[tuple[float, float]]]:
        last: dict[str, tuple[str, float]] = {}
        out: dict[str, list[tuple[float, float]]] = {}
        for system, state, t in episodes(name):
            before = last.get(system)
            if before and before[0] == "mobile" and state != "mobile":
                out.setdefault(system, []).append((before[1], t))
            if not before or before[0] != state:
                last[system] = (state, t)
        return out

    (start, end), = mobile_intervals("7.1.2b-hybrid")["uvms1"]
    assert abs(start - 7.0) <= 0.1 and abs(end - 7.75) <= 0.1
    cooperative = mobile_intervals("7.3.2")
    for (start, end), (thesis_start, thesis_end) in zip(cooperative["uvms2"], [(17.81, 20.24), (25.66, 28.09)],
                                                         strict=True):
        assert abs(start - thesis_start) <= 0.1 and abs(end - thesis_end) <= 0.1
    (start, end), = cooperative["uvms1"]
    assert abs(start - 31.32) <= 0.1 and abs(end - 33.76) <= 0.1


def test_review_renders_a_3d_run_with_the_errors_of_the_issue(runs: dict[str, Path], tmp_path: Path) -> None:
    """3d-two-uvms over DDS: end-effector and grasp errors by the review's forward kinematics of the
    recorded joints (≤ 1e-3 m, ≤ 1e-3 rad), and every figure of the report written."""
    result = review(runs["3d-two-uvms"] / "bag", tmp_path, SCENARIO_DIR / "3d-two-uvms.yaml",
                    animation=False)
    kpis = {k.name: k.value for k in result.kpis}
    assert kpis["ee_position_error_max"] <= 1e-3 and kpis["ee_orientation_error_max"] <= 1e-3
    assert kpis["grasp_position_error_max"] <= 1e-3
    html = (tmp_path / "report.html").read_text()
    for image in ("task.png", "joints.png", "trajectories.png", "scene.png", "guidance.png"):
        assert (tmp_path / image).stat().st_size > 0 and image in html


def test_abrupt_switching_over_dds_is_the_library_abrupt_run(tmp_path: Path) -> None:
    """--switching abrupt reaches the mission: 7.1.2b-hybrid matches run_mission(abrupt) and its velocity
    jump at the switches is the thesis's, over 10x the smooth run's."""
    require_built_workspace()
    scenario = SCENARIO_DIR / "7.1.2b-hybrid.yaml"
    result = subprocess.run([str(RUN_SUITE), "--scenario", str(scenario), "--output", str(tmp_path), "--no-review",
                             "--switching", "abrupt"], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    abrupt, smooth = run_mission(load_scenario(scenario), "abrupt"), run_mission(load_scenario(scenario), "smooth")
    joints = _read(tmp_path / "bag").joints
    worst = deviation_from_library(joints, abrupt, 10_000_000)
    assert worst <= 1e-9, worst
    assert abrupt.max_velocity_jump > 10 * smooth.max_velocity_jump


def _stream(bag: Path, topic: str) -> list[bytes]:
    return [message.data for message in read_messages(bag) if message.topic == topic]


def test_a_composed_hybrid_run_records_the_streams_of_separate_processes(runs: dict[str, Path],
                                                                        tmp_path: Path) -> None:
    """7.1.2b-hybrid with --compose (mission, guidance and sim on one executor): the model changes mid-run
    (new chain revisions, step k's samples sent again) give the recorded messages of separate processes,
    bit for bit."""
    scenario = SCENARIO_DIR / "7.1.2b-hybrid.yaml"
    result = subprocess.run([str(RUN_SUITE), "--scenario", str(scenario), "--output", str(tmp_path), "--no-review",
                             "--compose"], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    for topic in ("/uvms/joint_states", "/uvms/task_reference", "/uvms/reference_joint_states",
                  "/uvms/active_chain", "/uvms/operating_state"):
        composed, separate = _stream(tmp_path / "bag", topic), _stream(runs["7.1.2b-hybrid"] / "bag", topic)
        assert composed == separate, f"{topic}: {len(composed)} composed against {len(separate)} separate"
    assert len(_read(tmp_path / "bag").revisions) == 3  # the chain did change during the run


PLANAR_GUARDED = ("7.1.2b-hybrid", "7.1.4", "7.3.2", "7.1.3", "7.3.1-join", "7.1.1-obstacle")


@pytest.mark.parametrize("name", PLANAR_GUARDED)
def test_recorded_elbows_never_cross_their_singularity(name: str, runs: dict[str, Path]) -> None:
    """Default (smooth) switching, read from the bag's /uvms/joint_states: every §7.1 elbow keeps its
    sign, at least 0.05 rad from the singularity q_m2 = 0, at every recorded tick."""
    joints = _read(runs[name] / "bag").joints
    names = elbows(next(iter(joints.values())))
    assert names
    for elbow in names:
        q = np.array([joints[stamp][elbow] for stamp in sorted(joints)])
        assert np.all(np.sign(q) == np.sign(q[0])) and np.abs(q).min() > 0.05, (elbow, q.min(), q.max())


@pytest.mark.parametrize("name", sorted(THESIS_EPISODES))
def test_recorded_vehicles_move_only_within_the_thesis_episodes(name: str, runs: dict[str, Path]) -> None:
    """The bag's vehicle joints move (faster than 1e-6 per s) only within 0.1 s of the thesis's episodes."""
    joints = _read(runs[name] / "bag").joints
    stamps = sorted(joints)
    t = np.array(stamps) * 1e-9
    for system in {s for s, _, _ in THESIS_EPISODES[name]}:
        q = np.array([[joints[stamp][v] for v in VEHICLE_JOINTS[name, system]] for stamp in stamps])
        moving = moving_intervals(t, q)
        assert within_thesis_episodes(name, system, moving), (system, moving)


def _recorded_rows(name: str, runs: dict[str, Path]) -> list[dict[str, float]]:
    joints = _read(runs[name] / "bag").joints
    return [joints[stamp] for stamp in sorted(joints)]


def test_recorded_3d_guards_stay_on_their_safe_side(runs: dict[str, Path]) -> None:
    """3D hybrid scenes, by independent FK (Pinocchio on the URDF/DH model) of the bag's joints: each
    3d-two-uvms arm's σ_min stays above its protected 0.02, every 3d-panda-limits joint inside its limits."""
    fk = SceneFK(load_scenario(SCENARIO_DIR / "3d-two-uvms.yaml"))
    for arm in ("m1", "m2"):
        names = fk.chains[arm].spec.variables
        sigma = [fk.arms[arm].singular_values(np.array([row[v] for v in names]))[-1]
                 for row in _recorded_rows("3d-two-uvms", runs)]
        assert min(sigma) > 0.02, (arm, min(sigma))
    panda = SceneFK(load_scenario(SCENARIO_DIR / "3d-panda-limits.yaml"))
    lower, upper = panda.arms["m1"].limits
    names = panda.chains["m1"].spec.variables
    q = np.array([[row[v] for v in names] for row in _recorded_rows("3d-panda-limits", runs)])
    assert np.minimum(q - lower, upper - q).min() > 0.0


def test_recorded_elbow_keeps_clear_of_the_obstacle(runs: dict[str, Path]) -> None:
    """7.1.1-obstacle, by the thesis's planar FK of the bag's joints: the elbow comes within the guard's
    safe distance of the pillar but never within its protected distance."""
    obstacle = load_scenario(SCENARIO_DIR / "7.1.1-obstacle.yaml").spec.obstacles[0]
    rows = _recorded_rows("7.1.1-obstacle", runs)
    distance = elbow_distance(*(np.array([row[v] for row in rows]) for v in ("q_v1", "q_v2", "q_v3", "q_m1")),
                              obstacle.position)
    assert obstacle.protect_distance < distance.min() < obstacle.safe_distance


@pytest.mark.parametrize("name", VIEWED)
def test_the_recorded_scene_is_the_urdf_at_the_recorded_joints(name: str, runs: dict[str, Path]) -> None:
    """Every recorded marker array: each arm's end effector where the recorded URDF puts it at the joints
    recorded at its stamp (1e-9), one array per 0.1 s of the run."""
    bag = runs[name] / "bag"
    markers, joints = recorded_markers(bag), _read(bag).joints
    duration = load_scenario(SCENARIO_DIR / f"{name}.yaml").spec.time.duration
    assert sorted(markers) == [k * 100_000_000 for k in range(round(duration * 10) + 1)]
    arms = [c for c in load_scenario(SCENARIO_DIR / f"{name}.yaml").chains
            if not c.virtual and c.spec.base not in (None, "world")]
    description = recorded_description(bag)
    for stamp in list(markers)[::25]:
        ends = urdf_positions(description, joints[stamp], [f"{arm.name}_link_{len(arm.spec.variables)}"
                                                           for arm in arms])
        for k, end in enumerate(ends):
            np.testing.assert_allclose(markers[stamp][("end_effectors", k)][0], end, atol=1e-9)
