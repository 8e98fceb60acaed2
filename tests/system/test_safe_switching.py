"""Smooth switching keeps what the switch exists for (library runs, read from the joints).

Every check reads the run's joint positions, the same arrays the mission
records, and computes the guarded quantity independently of the library:
the elbow angle itself for the §7.1 arms (the singularity is q_m2 = 0), the
elbow position by the thesis's planar forward kinematics (C.66–C.72) for the
obstacle distance, joint limits from the scenario. The DDS twin of these
checks reads the recorded bags (tests/nodes/test_hybrid_over_dds.py).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from support.guarded import (
    EPISODE_TOLERANCE,
    THESIS_EPISODES,
    VEHICLE_JOINTS,
    elbow_distance,
    elbows,
    within_thesis_episodes,
)
from uvms_core.scenario import load_scenario
from uvms_mission.handover import DEFAULT_LONGEST_STOP
from uvms_mission.mission_run import MissionHistory, run_mission
from uvms_mission.switching_metrics import MOTION_THRESHOLD, largest_velocity_change, moving_intervals

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios"
PLANAR_GUARDED = ["7.1.2b-hybrid", "7.1.4", "7.3.2", "7.1.3", "7.3.1-join", "7.1.1-obstacle"]
JUMP_RATIO = 10.0       # smooth switching's largest velocity change per tick, at least this far below abrupt's
TASK_ERROR_M = 2e-3


@cache
def run(name: str, switching: str = "smooth") -> MissionHistory:
    """One library run per scenario and switching mode per session."""
    return run_mission(load_scenario(SCENARIOS / f"{name}.yaml"), switching)


def vehicle_variables(name: str, system: str) -> list[str]:
    """The vehicle joints of ``system`` that some operating state makes secondary."""
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    vehicle = next(c for c in scenario.chains if c.name == scenario.spec.systems[system].vehicle)
    secondary = {v for s in run(name).switches for v in s.became_secondary}
    return [v for v in vehicle.spec.variables if v in secondary]


@pytest.mark.parametrize("name", PLANAR_GUARDED)
def test_no_elbow_crosses_its_singularity(name: str) -> None:
    """Default switching: every §7.1 elbow keeps the sign it starts with at every tick, and the
    run reports no crossing (the check that reports it is exercised in test_a_crossing_is_never_silent)."""
    history = run(name)
    for elbow in elbows(history.variables):
        q = history.column(elbow)
        assert np.all(np.sign(q) == np.sign(q[0])) and np.abs(q).min() > 0.05, (elbow, q.min(), q.max())
    assert history.crossings == []


def test_the_obstacle_distance_stays_above_its_protected_value() -> None:
    """7.1.1-obstacle: the elbow (end of link m1:1) never comes within protect_distance of the pillar,
    by the thesis's planar forward kinematics on the run's joints."""
    history = run("7.1.1-obstacle")
    obstacle = load_scenario(SCENARIOS / "7.1.1-obstacle.yaml").spec.obstacles[0]
    distance = elbow_distance(*(history.column(v) for v in ("q_v1", "q_v2", "q_v3", "q_m1")), obstacle.position)
    assert distance.min() < obstacle.safe_distance            # the guard had something to do
    assert distance.min() > obstacle.protect_distance


@pytest.mark.parametrize("name", ["3d-panda-limits", "3d-two-uvms"])
def test_3d_hybrid_scenes_report_no_crossing(name: str) -> None:
    """The 3D hybrid scenes' protected values (σ_min and the joint-limit margin, checked by
    independent FK of tests/system/independent_fk.py) are never reached by a plan or a measured state."""
    history = run(name)
    assert history.crossings == []
    assert history.episodes()


@pytest.mark.parametrize("name", sorted(THESIS_EPISODES))
def test_vehicles_move_only_within_the_thesis_episodes(name: str) -> None:
    """Each vehicle's joints move only within 0.1 s of the thesis's mobile episodes, and the mission's
    published episodes themselves are within 0.1 s of the thesis's."""
    history = run(name)
    for system in {s for s, _, _ in THESIS_EPISODES[name]}:
        columns = [history.variables.index(v) for v in VEHICLE_JOINTS[name, system]]
        moving = moving_intervals(history.t, history.q[:, columns])
        published = [(e.start, e.end) for e in history.episodes() if e.system == system]
        thesis = [(a, b) for s, a, b in THESIS_EPISODES[name] if s == system]
        print(f"{name} {system}: published {published}, vehicle moving {moving}, thesis {thesis}")
        assert within_thesis_episodes(name, system, moving), moving
        assert len(published) == len(thesis)
        for (start, end), (thesis_start, thesis_end) in zip(published, thesis):
            assert abs(start - thesis_start) <= EPISODE_TOLERANCE and abs(end - thesis_end) <= EPISODE_TOLERANCE


@pytest.mark.parametrize("name", ["7.1.2b-hybrid", "7.1.4", "7.3.2", "3d-two-uvms"])
def test_leaving_a_mobile_state_stops_the_vehicle_within_the_longest_stop(name: str) -> None:
    """After every episode's end the vehicle joints are at rest within DEFAULT_LONGEST_STOP (0.1 s)."""
    history = run(name)
    dt = history.t[1] - history.t[0]
    for episode in (e for e in history.episodes() if e.end is not None):
        columns = [history.variables.index(v) for v in vehicle_variables(name, episode.system)]
        speed = np.abs(np.diff(history.q[:, columns], axis=0) / dt).max(axis=1)
        after = history.t[:-1] >= episode.end + DEFAULT_LONGEST_STOP - 1e-9
        following = [e.start for e in history.episodes() if e.system == episode.system and e.start > episode.end]
        until = history.t[:-1] < (min(following) if following else np.inf)
        assert speed[after & until].max(initial=0.0) <= MOTION_THRESHOLD, episode


@pytest.mark.parametrize("name", ["7.1.2b-hybrid", "7.1.4", "7.3.2"])
def test_velocity_changes_stay_ten_times_below_abrupt_switching(name: str) -> None:
    """The largest per-tick velocity change of any joint over the whole run (switches included) is at
    least JUMP_RATIO below the abrupt run's, whose largest is its jump at a switch; the task error
    stays within 2 mm."""
    def largest(history: MissionHistory) -> float:
        return largest_velocity_change(history.t, history.q[:, history.joints])[0]

    smooth, abrupt = largest(run(name)), largest(run(name, "abrupt"))
    print(f"{name}: largest velocity change per tick smooth {smooth:.4f}, abrupt {abrupt:.4f} "
          f"(ratio {abrupt / smooth:.1f}); task error smooth {run(name).max_task_error_m:.2e} m")
    assert abrupt >= JUMP_RATIO * smooth
    assert run(name).max_task_error_m <= TASK_ERROR_M


def test_abrupt_switching_is_the_thesis_entry_at_the_threshold() -> None:
    """Abrupt (the thesis) enters where q_m2 itself falls below 0.1 rad; smooth earlier, so that its
    stop ends by the threshold."""
    abrupt, smooth = run("7.1.2b-hybrid", "abrupt"), run("7.1.2b-hybrid")
    k = int(round(abrupt.switches[0].t / (abrupt.t[1] - abrupt.t[0])))
    assert abrupt.column("q_m2")[k] < 0.1 <= abrupt.column("q_m2")[k - 1]
    assert smooth.switches[0].t < abrupt.switches[0].t


@pytest.mark.parametrize("switching", ["smooth", "abrupt"])
def test_the_7_1_4_path_gives_the_thesis_two_episodes(switching: str) -> None:
    """§7.1.4 reports mobile 5.55-7.98 s and 10.67-13.10 s; the designed closed path gives both within 0.2 s."""
    history = run("7.1.4", switching)
    episodes = [(e.start, e.end) for e in history.episodes()]
    print(f"7.1.4 {switching}: {episodes}")
    assert len(episodes) == 2
    for (start, end), (thesis_start, thesis_end) in zip(episodes, [(5.55, 7.98), (10.67, 13.10)]):
        assert abs(start - thesis_start) <= 0.2 and abs(end - thesis_end) <= 0.2
    q_t = history.q[:, [history.variables.index(v) for v in ("q_t1", "q_t2", "q_t3")]]
    assert np.abs(q_t[-1] - q_t[0]).max() <= 1e-9          # a closed path
