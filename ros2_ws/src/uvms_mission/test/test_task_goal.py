"""Task goals in the library: every rejection with its reason, the goal's generators, preemption and cancel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms_core.scenario import load_scenario, parse_scenario, resolve_scenario_file
from uvms_mission.mission_core import MissionSupervisor
from uvms_mission.task_goal import REJECTIONS, GoalRejected, GoalTracker, TaskGoal, check_goal, pose_goal

SCENARIOS = resolve_scenario_file("package://uvms_core/scenarios")
LIBRARY = [resolve_scenario_file("package://uvms_core/chains")]
STEP_NS = 10_000_000


def _mission(name: str = "7.1.1.yaml") -> MissionSupervisor:
    return MissionSupervisor(load_scenario(SCENARIOS / name))


def _initial(mission: MissionSupervisor) -> dict[str, float]:
    return mission.built.positions()


def _goal(mission: MissionSupervisor, dx: float, dy: float, duration: float = 3.0, **fields) -> TaskGoal:
    """q_t1, q_t2 (the end effector's x, y) moved by (dx, dy) m from where the scenario starts them."""
    x0 = _initial(mission)
    return TaskGoal(("q_t1", "q_t2"), (duration,), ((x0["q_t1"] + dx, x0["q_t2"] + dy),), **fields)


def _sample(mission: MissionSupervisor, t: float) -> dict[str, tuple[float, float]]:
    """(q_d, q̇_d) of every primary at ``t`` (s, on the tick grid)."""
    sample = mission.samples([round(t * 1e9)])[0]
    return {n: (p, v) for n, p, v in zip(sample.names, sample.positions, sample.velocities)}


REJECTED = [
    ("malformed", lambda m, x: TaskGoal(("q_t1", "q_t1"), (1.0,), ((x, x),)), "name a variable twice"),
    ("malformed", lambda m, x: TaskGoal(("q_t1",), (1.0,), ((x,),), generator="cubic"), "is not one of"),
    ("malformed", lambda m, x: TaskGoal(("q_t1",), (2.0, 1.0), ((x,), (x,))), "strictly increasing"),
    ("unknown_variable", lambda m, x: TaskGoal(("q_z9",), (1.0,), ((x,),)), "['q_z9'] are not variables"),
    ("not_imposed", lambda m, x: TaskGoal(("q_m2",), (1.0,), ((1.0,),)), "['q_m2'] are not imposed by the task"),
    ("not_finite", lambda m, x: TaskGoal(("q_t1",), (1.0,), ((math.nan,),)), "must be finite numbers"),
    ("not_finite", lambda m, x: TaskGoal(("q_t1",), (math.inf,), ((x,),)), "must be finite numbers"),
    ("in_the_past", lambda m, x: TaskGoal(("q_t1",), (1.0,), ((x,),), start=4.0), "before the mission's next tick"),
    ("after_the_run", lambda m, x: TaskGoal(("q_t1",), (30.0,), ((x,),)), "after the mission's last tick"),
    ("out_of_reach", lambda m, x: TaskGoal(("q_t1",), (1.0,), ((x + 6.0,),)), "the circuits do not close"),
    ("out_of_reach", lambda m, x: TaskGoal(("q_t1",), (1.0, 2.0), ((x,), (x + 6.0,))), "waypoint 2 of 2"),
]


def _pose(x: float, y: float, heading: float) -> np.ndarray:
    """A planar pose (4×4): at (x, y) m, turned ``heading`` rad about z."""
    c, s = math.cos(heading), math.sin(heading)
    return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


REJECTED.append(("unknown_frame", lambda m, x: pose_goal(m, "camera", (1.0,), (_pose(x, 0.0, 0.0),)),
                 "frame_id 'camera' is not world or a link of the robot description"))


@pytest.mark.parametrize("rejection, build, reason", REJECTED, ids=[f"{r}-{i}" for i, (r, _, _) in enumerate(REJECTED)])
def test_each_rejection_class_has_its_reason(rejection: str, build, reason: str) -> None:
    mission = _mission()
    with pytest.raises(GoalRejected) as raised:
        check_goal(build(mission, _initial(mission)["q_t1"]), mission, 5.0)
    assert raised.value.rejection == rejection and rejection in REJECTIONS
    assert reason in str(raised.value)


def test_every_rejection_class_is_tested() -> None:
    assert {rejection for rejection, _, _ in REJECTED} == set(REJECTIONS)


def test_the_action_form_must_have_one_value_per_variable_and_time() -> None:
    with pytest.raises(GoalRejected, match="positions holds 3 values; 2 times × 2 variables need 4"):
        TaskGoal.from_flat(["q_t1", "q_t2"], [1.0, 2.0], [0.0, 0.0, 0.0])
    goal = TaskGoal.from_flat(["q_t1", "q_t2"], [1.0, 2.0], [1.0, 2.0, 3.0, 4.0])
    assert goal.positions == ((1.0, 2.0), (3.0, 4.0)) and goal.generator == "linear_poly"


def test_a_limit_refuses_a_goal_the_circuits_could_close() -> None:
    """§7.1.1 with q_m2 limited to [1.5, 2.6] rad: stretching the arm 1.6 m needs q_m2 = 1.23."""
    text = (SCENARIOS / "7.1.1.yaml").read_text().replace(
        "    variables: [q_m1, q_m2, q_m3]\n", "    variables: [q_m1, q_m2, q_m3]\n    limits: {q_m2: [1.5, 2.6]}\n")
    mission = MissionSupervisor(parse_scenario(text, str(SCENARIOS / "variant.yaml"), LIBRARY))
    check_goal(_goal(mission, 0.1, 0.0), mission, None)
    with pytest.raises(GoalRejected) as raised:
        check_goal(_goal(mission, 1.6, 0.0), mission, None)
    assert raised.value.rejection == "out_of_reach"
    assert "q_m2 would be" in raised.value.reason and "beyond its limits [1.5, 2.6]" in raised.value.reason


def test_a_reachable_goal_starts_at_the_next_tick_and_leaves_the_scene_as_it_was() -> None:
    mission = _mission()
    before = mission.scene.positions
    assert check_goal(_goal(mission, 0.8, -0.5), mission, 2.0) == pytest.approx(2.01)
    assert check_goal(_goal(mission, 0.8, -0.5, start=6.0), mission, 2.0) == 6.0
    np.testing.assert_array_equal(mission.scene.positions, before)


def test_only_a_vehicle_some_state_frees_counts_for_the_reach() -> None:
    """7.1.1 keeps its vehicle stationary in every state, 7.1.2b-hybrid's mobile state frees q_v1, q_v2."""
    assert _mission().movable_variables() == ["q_m1", "q_m2", "q_m3"]
    assert _mission("7.1.2b-hybrid.yaml").movable_variables() == ["q_v1", "q_v2", "q_m1", "q_m2", "q_m3"]
    far = _goal(_mission(), 3.0, 0.0)
    with pytest.raises(GoalRejected, match="out_of_reach"):
        check_goal(far, _mission(), None)
    hybrid = _mission("7.1.2b-hybrid.yaml")
    check_goal(_goal(hybrid, 3.0, 0.0), hybrid, None)


def test_a_goal_is_entered_from_the_reference_and_reaches_its_waypoint() -> None:
    mission = _mission()
    x0 = _initial(mission)
    before = _sample(mission, 2.0)
    tracker = mission.start_goal(_goal(mission, 0.8, -0.5), 2.0)
    assert (tracker.start, tracker.end) == (2.0, 5.0)
    at_start = _sample(mission, 2.0)
    for name in ("q_t1", "q_t2"):
        assert at_start[name] == pytest.approx(before[name], abs=1e-12)   # no jump in q_d nor q̇_d
    end = _sample(mission, 5.0)
    assert end["q_t1"][0] == pytest.approx(x0["q_t1"] + 0.8, abs=1e-12)
    assert end["q_t2"][0] == pytest.approx(x0["q_t2"] - 0.5, abs=1e-12)
    assert end["q_t1"][1] == 0.0 and _sample(mission, 20.0)["q_t1"][0] == end["q_t1"][0]  # held after
    assert _sample(mission, 5.0)["q_t3"] == before["q_t3"]                               # not in the goal


def test_a_preempting_goal_keeps_the_reference_velocity_continuous() -> None:
    mission = _mission()
    mission.start_goal(_goal(mission, 0.8, -0.5), 2.0)
    moving = _sample(mission, 3.5)
    assert abs(moving["q_t1"][1]) > 0.1
    mission.start_goal(_goal(mission, -0.3, 0.4, duration=2.0), 3.5)
    after = _sample(mission, 3.5)
    assert after["q_t1"] == pytest.approx(moving["q_t1"], abs=1e-12)
    speeds = np.array([[_sample(mission, 3.5 + 0.01 * k)[n][1] for n in ("q_t1", "q_t2")] for k in range(60)])
    assert np.abs(np.diff(speeds, axis=0)).max() < 0.05   # m/s per 10-ms tick: no step at the switch


def test_a_cancel_holds_where_the_goal_stops_also_after_a_resume() -> None:
    mission = _mission()
    goal = _goal(mission, 0.8, -0.5)
    mission.start_goal(goal, 2.0)
    mission.cancel_goal(goal, 3.0)
    stopped = _sample(mission, 3.1)
    assert stopped["q_t1"][1] == 0.0 and _sample(mission, 4.0)["q_t1"] == stopped["q_t1"]
    assert mission.resume(4.0)
    assert _sample(mission, 8.0)["q_t1"][0] == pytest.approx(stopped["q_t1"][0], abs=1e-12)


def test_the_task_error_is_measured_through_the_arm() -> None:
    """With the arm where the scenario starts it and q_d moved 1 cm by a goal, e = 1 cm."""
    mission = _mission()
    x0 = _initial(mission)
    mission.start_goal(TaskGoal(("q_t1",), (1.0,), ((x0["q_t1"] + 0.01,),)), 0.0)
    mission.observe(["q_m1", "q_m2", "q_m3"], [x0["q_m1"], x0["q_m2"], x0["q_m3"]], 1.0)
    np.testing.assert_allclose(mission.task_errors(["q_t1", "q_t2"], 1.0), [0.01, 0.0], atol=1e-12)


def test_the_tracker_reports_progress_and_ends_later_by_a_hold() -> None:
    tracker = GoalTracker(TaskGoal(("q_t1",), (4.0,), ((0.0,),)), 2.0, 6.0)
    assert [tracker.progress(t) for t in (1.0, 4.0, 7.0)] == [0.0, 0.5, 1.0]
    tracker.observe(np.array([0.002, -0.003]))
    tracker.observe(np.array([0.001, 0.0]))
    assert (tracker.last_error, tracker.max_error) == (0.001, 0.003)
    tracker.delay(1.5)
    assert not tracker.reached(6.0) and tracker.reached(7.5)


def test_a_pose_goal_is_the_task_chain_coordinates_of_the_pose() -> None:
    """§7.1.1's task chain is (x, y, heading) of the end effector: a world pose maps to them, a pose in
    the first arm link's frame is placed there first, and a heading is unwrapped next to the current."""
    mission = _mission()
    x0 = _initial(mission)
    world = pose_goal(mission, "world", (2.0,), (_pose(x0["q_t1"] + 0.3, x0["q_t2"] + 0.4, -3 * math.pi / 2),))
    assert world.variables == ("q_t1", "q_t2", "q_t3")
    np.testing.assert_allclose(world.positions[0], [x0["q_t1"] + 0.3, x0["q_t2"] + 0.4, math.pi / 2], atol=1e-12)
    link = mission.scene.link_pose("m1:1")
    local = pose_goal(mission, "m1_link_1", (2.0,), (_pose(0.5, 0.2, 0.1),))
    placed = link @ _pose(0.5, 0.2, 0.1)
    np.testing.assert_allclose(local.positions[0][:2], placed[:2, 3], atol=1e-12)
    assert check_goal(world, mission, None) == 0.0
    with pytest.raises(GoalRejected, match="not_finite"):
        pose_goal(mission, "world", (2.0,), (_pose(math.nan, 0.0, 0.0),))


def test_a_pose_goal_drives_only_the_coordinates_the_task_imposes() -> None:
    """3d-ur5-stationary imposes the whole end-effector pose; a variant imposing its position only
    takes the position of a pose goal and leaves the orientation to guidance."""
    whole = MissionSupervisor(load_scenario(SCENARIOS / "3d-ur5-stationary.yaml"))
    end = whole.scene.link_pose("t")
    goal = pose_goal(whole, "", (1.0,), (end,))
    names = ("q_t1", "q_t2", "q_t3", "q_t4", "q_t5", "q_t6")
    assert goal.variables == names
    np.testing.assert_allclose(goal.positions[0], [whole.built.positions()[n] for n in names], atol=1e-9)
    text = (SCENARIOS / "3d-ur5-stationary.yaml").read_text().replace(
        "primary: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6]", "primary: [q_t1, q_t2, q_t3]")
    position = MissionSupervisor(parse_scenario(text, str(SCENARIOS / "variant.yaml"), LIBRARY))
    goal = pose_goal(position, "world", (1.0,), (end,))
    assert goal.variables == ("q_t1", "q_t2", "q_t3")
    np.testing.assert_allclose(goal.positions[0], end[:3, 3], atol=1e-9)
