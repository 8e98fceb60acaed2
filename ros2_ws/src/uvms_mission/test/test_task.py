"""The task follows the partition: kept, dropped and new primary variables."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_core.scenario import ScenarioError, load_scenario, parse_scenario, resolve_scenario_file
from uvms_mission.task import Task, TickTable, generator_from_spec
from uvms_mission.trajectories import Const, Handoff, LinearPoly, TrajectorySample

SCENARIOS = resolve_scenario_file("package://uvms_core/scenarios")  # the installed uvms_core scenarios
LIBRARY = [resolve_scenario_file("package://uvms_core/chains")]
INITIAL = {"q_v1": 0.0, "q_v2": 0.0, "q_v3": 0.0, "q_m1": -0.17, "q_m2": 2.09, "q_m3": -0.35,
           "q_t1": 3.9356, "q_t2": 3.6821, "q_t3": 1.5708}


@pytest.fixture()
def spec():
    return load_scenario(SCENARIOS / "7.1.2b-hybrid.yaml").spec


def _task(spec, switching: str = "smooth") -> Task:
    primary = ["q_t1", "q_t2", "q_t3", "q_v1", "q_v2", "q_v3"]
    return Task(spec, INITIAL, primary, switching=switching, transition_time=0.5)


def test_file_generators_drive_the_initial_primaries(spec) -> None:
    task = _task(spec)
    reference = task.reference(4.0)
    assert set(reference) == {"q_t1", "q_t2", "q_t3", "q_v1", "q_v2", "q_v3"}
    # q_t1 is relative: 2.2 m out in 8 s (quintic), so at 4 s it is half way.
    assert reference["q_t1"].position == pytest.approx(INITIAL["q_t1"] + 1.1)
    assert reference["q_t2"] == TrajectorySample(INITIAL["q_t2"], 0.0, 0.0)
    tau = 0.4  # 4 s into the 10 s yaw segment
    assert reference["q_v3"].position == pytest.approx(0.78 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5))


def test_repartition_keeps_drops_and_enters_smoothly(spec) -> None:
    task = _task(spec)
    kept = task.generator("q_t1")
    current = {"q_m2": TrajectorySample(0.099, -0.4, 0.0)}
    ramp = LinearPoly([7.0, 8.0], [0.099, 0.78])
    new = task.set_primary(["q_t1", "q_t2", "q_t3", "q_v3", "q_m2"], 7.0, current, {"q_m2": ramp})
    assert new == ["q_m2"]
    assert task.primary == ["q_t1", "q_t2", "q_t3", "q_v3", "q_m2"]
    assert task.generator("q_t1") is kept
    with pytest.raises(KeyError):
        task.generator("q_v1")
    at_switch = task.reference(7.0)["q_m2"]
    assert (at_switch.position, at_switch.velocity) == pytest.approx((0.099, -0.4))
    assert isinstance(task.generator("q_m2"), Handoff)
    after = task.reference(7.6)["q_m2"]
    assert (after.position, after.velocity) == pytest.approx((ramp.at(7.6).position, ramp.at(7.6).velocity))


def test_abrupt_switching_starts_the_new_generator_as_is(spec) -> None:
    task = _task(spec, switching="abrupt")
    ramp = LinearPoly([7.0, 8.0], [0.099, 0.78])
    task.set_primary(["q_t1", "q_t2", "q_t3", "q_v3", "q_m2"], 7.0, {"q_m2": TrajectorySample(0.099, -0.4)},
                     {"q_m2": ramp})
    at_switch = task.reference(7.0)["q_m2"]
    assert (at_switch.position, at_switch.velocity) == (0.099, 0.0)  # the velocity jumps from -0.4 to 0


def test_variable_back_to_primary_holds_where_it_is_and_comes_to_rest(spec) -> None:
    task = _task(spec)
    task.set_primary(["q_t1", "q_t2", "q_t3", "q_v3"], 7.0, {})
    state = TrajectorySample(0.42, 0.05, 0.0)
    task.set_primary(["q_t1", "q_t2", "q_t3", "q_v3", "q_v1"], 7.8, {"q_v1": state})
    start, settled = task.reference(7.8)["q_v1"], task.reference(8.3)["q_v1"]
    assert (start.position, start.velocity) == pytest.approx((0.42, 0.05))
    assert settled.velocity == pytest.approx(0.0, abs=1e-12)
    assert task.reference(20.0)["q_v1"].position == pytest.approx(settled.position)


def test_missing_current_state_is_an_error(spec) -> None:
    task = _task(spec)
    with pytest.raises(KeyError, match="q_m2"):
        task.set_primary(["q_t1", "q_m2"], 7.0, {})


def test_bad_options_are_rejected(spec) -> None:
    with pytest.raises(ValueError, match="switching must be"):
        Task(spec, INITIAL, ["q_t1"], switching="jerky")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="transition_time must be a positive number"):
        Task(spec, INITIAL, ["q_t1"], transition_time=0.0)


def test_const_generator_defaults_to_the_initial_value(spec) -> None:
    generator = generator_from_spec(spec.task["q_v1"], 1.25, 32.0)
    assert isinstance(generator, Const) and generator.at(10.0).position == 1.25


def test_tick_table_equals_the_generators_on_and_off_the_grid(spec) -> None:
    task = _task(spec)
    task.set_primary(["q_t1", "q_t2", "q_t3"], 3.0, {})  # the vehicle turns secondary at t = 3 s
    table = TickTable(task, 0.01, 300, 1200)
    assert table.names == ["q_t1", "q_t2", "q_t3"]
    for t in (3.0, 3.01, 4.57, 12.0, 4.005, 2.0, 12.5):  # grid rows, an RK4 half step, outside the grid
        positions, velocities = table.at(t)
        reference = task.reference(t)
        assert positions.tolist() == pytest.approx([reference[v].position for v in table.names], abs=1e-15)
        assert velocities.tolist() == pytest.approx([reference[v].velocity for v in table.names], abs=1e-15)


def test_7_4_1_is_the_thesis_sequence_every_segment_at_rest_at_its_waypoint_time() -> None:
    """§7.4.1: per coordinate a spline over 0-30 s then a quintic over 30-45 s (the turn: quintic, then
    constant); each segment starts and ends at its waypoint, at rest, at the waypoint's time (1e-6),
    and the structure is still between 30 s and the last segment's start (x, turn)."""
    spec = load_scenario(SCENARIOS / "7.4.1.yaml").spec
    for variable in ("q_t1", "q_t2", "q_t3"):
        task_spec = spec.task[variable]
        assert task_spec.generator == "segments"
        generator = generator_from_spec(task_spec, 0.0, spec.time.duration)
        for segment in task_spec.segments:
            for time, position in ((segment.times[0], segment.positions[0]),
                                   (segment.times[-1], segment.positions[-1])):
                state = generator.at(time)
                assert abs(state.position - position) <= 1e-6 and abs(state.velocity) <= 1e-6, (variable, time)
        assert [s.generator for s in task_spec.segments][0] == ("linear_poly" if variable == "q_t3" else "spline")
    x = generator_from_spec(spec.task["q_t1"], 0.0, spec.time.duration)
    assert x.at(37.5).position == pytest.approx(1.5, abs=1e-9) and abs(x.at(37.5).velocity) <= 1e-9


def test_segments_must_join_where_the_previous_ends() -> None:
    text = f"""extends: {SCENARIOS / "7.4.1.yaml"}
task:
  q_t1:
    generator: segments
    segments:
      - {{generator: spline, times: [0.0, 10.0, 30.0], positions: [0.0, 0.5, 1.5]}}
      - {{generator: linear_poly, times: [30.0, 45.0], positions: [1.4, 1.5]}}
"""
    with pytest.raises(ScenarioError, match="segment 1 must start where segment 0 ends"):
        parse_scenario(text, str(SCENARIOS / "variant.yaml"), LIBRARY)


def _path(task: Task, variable: str, start: float, end: float, step: float = 0.001) -> np.ndarray:
    times = np.arange(start, end, step)
    return np.array([[task.reference(t)[variable].position, task.reference(t)[variable].velocity] for t in times])


@pytest.mark.parametrize("switching", ["smooth", "abrupt"])
def test_an_operator_hold_stops_every_primary_smoothly_where_its_motion_takes_it(spec, switching: str) -> None:
    task = _task(spec, switching)
    before = task.reference(4.0)
    assert before["q_t1"].velocity > 0.4                         # half way out, at speed
    assert task.hold(4.0) and not task.hold(4.5)                 # a second hold changes nothing
    assert task.held_since == 4.0
    path = _path(task, "q_t1", 4.0, 6.0)
    assert path[0] == pytest.approx([before["q_t1"].position, before["q_t1"].velocity])   # no jump at the hold
    assert np.max(np.abs(np.diff(path[:, 1]))) <= task.stop_acceleration * 0.001 + 1e-9  # bounded deceleration
    stopped = int(task.longest_stop / 0.001) + 1
    assert np.all(path[stopped:, 1] == 0.0) and np.ptp(path[stopped:, 0]) == 0.0      # at rest, held
    assert 0.0 < path[-1, 0] - before["q_t1"].position < before["q_t1"].velocity * task.longest_stop


def test_resume_goes_on_with_the_task_where_the_hold_stopped_it(spec) -> None:
    task = _task(spec)
    original = _task(spec)
    task.hold(4.0)
    assert task.resume(9.0) and not task.resume(9.5)             # resuming twice changes nothing
    at_resume = task.reference(9.0)["q_t1"]
    assert at_resume.velocity == pytest.approx(0.0, abs=1e-12)    # from rest, where the hold left it
    for t in (9.6, 10.0, 12.0):                                   # after the handoff: the task 5 s later
        assert task.reference(t)["q_t1"].position == pytest.approx(original.reference(t - 5.0)["q_t1"].position)
    path = _path(task, "q_t1", 8.9, 9.7)
    assert np.max(np.abs(np.diff(path[:, 0]))) < 0.002            # continuous through the resume


def test_a_variable_that_becomes_primary_while_held_is_held_and_resumes_later(spec) -> None:
    task = _task(spec)
    task.hold(4.0)
    task.set_primary([*task.primary, "q_m2"], 5.0, {"q_m2": TrajectorySample(0.5, 0.2)})
    held = _path(task, "q_m2", 5.3, 6.0)
    assert np.all(held[:, 1] == 0.0) and np.ptp(held[:, 0]) == 0.0
    assert task.generator("q_v3") is not None and task.resume(6.0)
    assert task.reference(6.0)["q_m2"].position == pytest.approx(held[-1, 0])
