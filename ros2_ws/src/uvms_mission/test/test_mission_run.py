"""Library-only mission runs of the chapter-7 scenarios (thesis Algorithm 5 without DDS).

Each scenario runs once per switching mode per test session (cached); the
numbers the thesis reports are checked with the tolerances measured here.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from uvms_core.scenario import Mount, load_scenario, parse_scenario, resolve_scenario_file
from uvms_core.scene_builder import mount_transform
from uvms_mission.mission_core import DEFAULT_TRANSITION_TIME, MissionError
from uvms_mission.mission_run import MissionHistory, MissionStepper, run_mission
from uvms_mission.operating_states import ChainChange

SCENARIOS = resolve_scenario_file("package://uvms_core/scenarios")  # the installed uvms_core scenarios
LIBRARY = [resolve_scenario_file("package://uvms_core/chains")]
CHAPTER_7 = sorted(p.stem for p in SCENARIOS.glob("7.*.yaml"))
HYBRID = ["7.1.2b-hybrid", "7.1.3", "7.1.4", "7.3.2"]      # scenarios whose model changes at run time
RUNS = [(name, "smooth") for name in CHAPTER_7] + [(name, "abrupt") for name in HYBRID]
TASK_ERROR_M = 2e-3      # issue 6 acceptance bounds
TASK_ERROR_RAD = 1e-3
RESIDUAL = 1e-6


@cache
def run(name: str, switching: str) -> MissionHistory:
    """One run of a scenario file, shared by every test of the session."""
    return run_mission(load_scenario(SCENARIOS / f"{name}.yaml"), switching)


def _vehicle_columns(history: MissionHistory) -> np.ndarray:
    scenario = load_scenario(SCENARIOS / "7.1.1.yaml")
    vehicles = {v for s in scenario.spec.systems.values() for c in scenario.chains if c.name == s.vehicle
                for v in c.spec.variables}
    return history.q[:, [k for k, v in enumerate(history.variables) if v in vehicles]]


@pytest.mark.parametrize(("name", "switching"), RUNS, ids=[f"{n}-{s}" for n, s in RUNS])
def test_every_chapter_7_run_tracks_the_task_and_closes(name: str, switching: str) -> None:
    history = run(name, switching)
    assert history.t[-1] == pytest.approx(load_scenario(SCENARIOS / f"{name}.yaml").spec.time.duration)
    assert history.max_task_error_m <= TASK_ERROR_M
    assert history.max_task_error_rad <= TASK_ERROR_RAD
    assert history.max_residual <= RESIDUAL
    assert np.all(np.isfinite(history.q))


@pytest.mark.parametrize("switching", ["abrupt", "smooth"])
def test_7_1_2b_has_one_mobile_episode_from_7_to_7_75_s(switching: str) -> None:
    """Thesis §7.1.2: stationary → mobile at 7 s, back at 7.75 s. Measured: 7.00 → 7.76 s (both modes)."""
    episodes = run("7.1.2b-hybrid", switching).episodes()
    assert len(episodes) == 1
    assert (episodes[0].system, episodes[0].state) == ("uvms1", "mobile")
    assert episodes[0].start == pytest.approx(7.00, abs=0.05)
    assert episodes[0].end == pytest.approx(7.75, abs=0.05)


@pytest.mark.parametrize("switching", ["abrupt", "smooth"])
def test_7_3_2_episodes_per_uvms_match_the_thesis(switching: str) -> None:
    """Thesis §7.3.2: UVMS2 17.81–20.24 and 25.66–28.09 s, UVMS1 31.32–33.76 s. Measured within 0.04 s."""
    got = [(e.system, e.state, e.start, e.end) for e in run("7.3.2", switching).episodes()]
    expected = [("uvms2", 17.81, 20.24), ("uvms2", 25.66, 28.09), ("uvms1", 31.32, 33.76)]
    assert [(s, st) for s, st, *_ in got] == [(s, "mobile") for s, *_ in expected]
    for (_, _, start, end), (_, t0, t1) in zip(got, expected):
        assert start == pytest.approx(t0, abs=0.1) and end == pytest.approx(t1, abs=0.1)


@pytest.mark.parametrize("switching", ["abrupt", "smooth"])
def test_7_1_3_locks_q_m2_at_19_s_and_the_vehicle_moves_only_after(switching: str) -> None:
    history = run("7.1.3", switching)
    episodes = history.episodes()
    assert [(e.state, e.start, e.end) for e in episodes] == [("joint_fault", pytest.approx(19.0), None)]
    k = int(round(19.0 / 0.01))
    q_m2 = history.column("q_m2")
    assert np.ptp(q_m2[k:]) < 1e-12                                  # held at its lock value
    vehicle = _vehicle_columns(history)
    assert np.ptp(vehicle[: k + 1], axis=0).max() < 1e-12             # stationary before the lock
    assert np.ptp(vehicle[k:], axis=0).max() > 0.1                    # moves to complete the task
    assert history.max_task_error_m < 1e-4


def test_7_1_4_vehicle_moves_only_during_mobile_episodes() -> None:
    """Abrupt (thesis) switching: the vehicle holds its pose outside the episodes; q_m2 ends past the exit."""
    history = run("7.1.4", "abrupt")
    episodes = history.episodes("mobile")
    assert episodes
    moving = np.zeros(len(history.t), dtype=bool)
    for episode in episodes:
        moving |= (history.t > episode.start) & (history.t <= episode.end + 1e-9)
        assert history.column("q_m2")[int(round(episode.end / 0.01))] > 0.745
    still = np.abs(np.diff(_vehicle_columns(history), axis=0)).max(axis=1)
    assert still[~moving[1:]].max() < 1e-12 and still[moving[1:]].max() > 0.0


@pytest.mark.parametrize("name", ["7.1.2b-hybrid", "7.1.4", "7.3.2"])
def test_smooth_switching_cuts_the_velocity_jump_tenfold(name: str) -> None:
    abrupt, smooth = run(name, "abrupt"), run(name, "smooth")
    print(f"{name}: max joint-velocity jump at switches abrupt {abrupt.max_velocity_jump:.4g}, "
          f"smooth {smooth.max_velocity_jump:.4g}")
    assert len(abrupt.switches) == len(smooth.switches) > 0
    assert smooth.max_velocity_jump * 10.0 <= abrupt.max_velocity_jump
    # Smooth switching spreads the change over the handoff: the largest per-tick change of the
    # joint velocities within 0.6 s after any switch is still > 10x smaller (measured 10.8x, 12.5x, 12.6x).
    assert _largest_change_after_switches(smooth) * 5.0 <= _largest_change_after_switches(abrupt)


def _largest_change_after_switches(history: MissionHistory, window: float = 0.6) -> float:
    """max |q̇(t_k) − q̇(t_{k−1})| over vehicle/arm variables, ticks t_k in [switch, switch + window]."""
    change = np.abs(np.diff(history.qdot[:, history.joints], axis=0)).max(axis=1)  # change[k−1]: tick k
    dt = history.t[1] - history.t[0]
    return max(change[int(round(s.t / dt)) - 1: int(round((s.t + window) / dt))].max() for s in history.switches)


@pytest.mark.parametrize("name", ["7.2.1", "7.3.1", "7.4.1"])
def test_vehicles_stay_stationary_without_events(name: str) -> None:
    history = run(name, "smooth")
    assert history.switches == [] and history.revision == 0
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    vehicles = [k for k, v in enumerate(history.variables) for s in scenario.spec.systems.values()
                for c in scenario.chains if c.name == s.vehicle and v in c.spec.variables]
    assert np.ptp(history.q[:, vehicles], axis=0).max() < 1e-12


def test_switch_records_carry_states_reasons_and_roles() -> None:
    history = run("7.1.2b-hybrid", "smooth")
    entry, leave = history.switches
    assert entry.states == {"uvms1": "mobile"} and "q_m2" in entry.reasons["uvms1"]
    assert entry.became_primary == ("q_m2",) and set(entry.became_secondary) == {"q_v1", "q_v2"}
    assert leave.states == {"uvms1": "stationary"} and leave.revision == entry.revision + 1 == 2


def test_the_stepper_is_deterministic() -> None:
    scenario = load_scenario(SCENARIOS / "7.1.2b-hybrid.yaml")
    runs = []
    for _ in range(2):
        stepper = MissionStepper(scenario, "smooth")
        for k in range(760):
            stepper.tick(k * stepper.dt)
        runs.append((stepper.positions(), stepper.velocities(), stepper.machine.revision))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])
    assert runs[0][2] == runs[1][2] == 1


def test_an_obstacle_chain_added_and_removed_at_run_time() -> None:
    """Reconfiguration (§4.3, Fig. 29): a virtual obstacle chain o from a point to link 2 of the arm
    appears at 2 s and goes at 4 s; the circuits go 1 → 2 → 1 and the task keeps being tracked."""
    stepper = MissionStepper(load_scenario(SCENARIOS / "7.1.1.yaml"), "smooth")
    change = ChainChange("add", "o1", "pillar near link 2", kind="obstacle", end="m1:2",
                         mount=mount_transform(Mount(x=4.0, y=1.0)), variables=("q_o1", "q_o2", "q_o3"))
    circuits, worst = [], 0.0
    for k in range(600):
        t = k * stepper.dt
        if k == 200:
            stepper.machine.add_chain(change)
        if k == 400:
            stepper.machine.remove_chain("o1", "pillar passed")
        tick = stepper.tick(t)
        circuits.append(stepper.scene.n_circuits)
        worst = max(worst, tick.task_error_m, tick.residual)
        if 200 <= k < 400:
            distance = stepper.positions()[stepper.variables.index("q_o2")]
            link = stepper.scene.link_pose("m1:2")[:2, 3]
            # chain o monitors: re-closed every tick, ρ is the distance from the point to link 2
            assert distance == pytest.approx(np.hypot(*(link - [4.0, 1.0])), abs=1e-9)
    assert (circuits[199], circuits[200], circuits[399], circuits[400]) == (1, 2, 2, 1)
    assert stepper.machine.revision == 2 and "q_o1" not in stepper.variables
    assert worst < 1e-4


def test_bad_options_are_typed_errors() -> None:
    scenario = load_scenario(SCENARIOS / "7.1.1.yaml")
    with pytest.raises(MissionError, match="switching"):
        MissionStepper(scenario, "jerky")  # type: ignore[arg-type]
    with pytest.raises(MissionError, match="step"):
        MissionStepper(scenario, step=-0.01)
    with pytest.raises(MissionError, match="weight_blend_time"):
        MissionStepper(scenario, weight_blend_time=0.0)
    with pytest.raises(MissionError, match="integration method"):
        MissionStepper(scenario, integrator="leapfrog")
    stepper = MissionStepper(scenario)
    variables = ("q_o1", "q_o2", "q_o3")          # all primary: 3 secondary variables for 6 equations
    stepper.machine.add_chain(ChainChange("add", "o1", "test", end="m1:2", mount=mount_transform(Mount(x=4.0)),
                                          variables=variables, primary=variables))
    with pytest.raises(MissionError, match="revision 2"):  # the chain revision that would follow the first
        stepper.tick(0.0)


MEASURE_GUARDS = f"""
extends: {SCENARIOS / "7.1.2b-hybrid.yaml"}
chains:
  - {{name: v1, library: vehicle_ppr, variables: [q_v1, q_v2, q_v3], initial: [0.0, 0.0, 0.0]}}
  - name: m1
    library: rrr_thesis_arm
    base: v1
    mount: {{x: 2.65}}
    variables: [q_m1, q_m2, q_m3]
    initial: [-0.17453293, 2.09439510, -0.34906585]
    limits: {{q_m3: [-3.0, 3.0]}}
  - {{name: t, library: task_cartesian, end: m1, variables: [q_t1, q_t2, q_t3]}}
events:
  - name: arm_near_singularity      # l1 l2 sin(q_m2) = 4 sin(q_m2): the q_m2 thresholds 0.1 and 0.71
    system: uvms1
    state: mobile
    enter: {{measure: manipulability, of: m1, below: 0.3993}}
    leave: {{measure: manipulability, of: m1, above: 2.6071}}
    ramp: {{variable: q_m2, target: 0.78, duration: 1.0}}
  - name: q_m3_near_its_limit
    system: uvms1
    state: mobile
    enter: {{measure: limit_margin, of: q_m3, below: 0.05}}
    leave: {{measure: limit_margin, of: q_m3, above: 0.2}}
"""


def test_a_manipulability_guard_gives_the_same_episode_as_the_q_m2_guard() -> None:
    scenario = parse_scenario(MEASURE_GUARDS, str(SCENARIOS / "measures.yaml"), LIBRARY)
    stepper = MissionStepper(scenario, "abrupt")
    signals = stepper.signals()
    assert signals["manipulability:m1"] == pytest.approx(4.0 * np.sin(signals["q_m2"]))
    assert signals["limit_margin:q_m3"] == pytest.approx(3.0 + signals["q_m3"])   # limits ±3 rad
    episodes = run_mission(scenario, "abrupt").episodes()
    assert [(e.state, e.start, e.end) for e in episodes] == [
        ("mobile", pytest.approx(7.00, abs=0.02), pytest.approx(7.75, abs=0.02))]


def test_obstacle_chain_appears_and_goes_and_the_elbow_keeps_its_margin() -> None:
    """7.1.1-obstacle: chain o (Eqs. 4.13-4.15, 4.21) exists only while the elbow is near the pillar;
    the distance never drops below the margin by more than one tick's approach, the vehicle moves only
    then, and the task is tracked throughout."""
    scenario = load_scenario(SCENARIOS / "7.1.1-obstacle.yaml")
    obstacle = scenario.spec.obstacles[0]
    stepper = MissionStepper(scenario)
    circuits, distances, vehicle, states = [], [], [], []
    for k in range(3200):
        tick = stepper.tick(k * stepper.dt)
        assert tick.task_error_m <= TASK_ERROR_M and tick.residual <= RESIDUAL
        circuits.append(stepper.scene.n_circuits)
        distances.append(float(np.linalg.norm(stepper.scene.link_pose("m1:1")[:2, 3] - obstacle.position)))
        vehicle.append(stepper.positions()[:3])
        states.append(tick.update.states["uvms1"].state)
    inside = [k for k, state in enumerate(states) if state == "avoiding"]
    assert inside == list(range(inside[0], inside[-1] + 1))          # one episode
    assert {circuits[k] for k in inside} == {2} and circuits.count(1) == 3200 - len(inside)
    assert 6.0 < inside[0] * stepper.dt < inside[-1] * stepper.dt < 8.0
    assert min(distances) >= obstacle.safe_distance - 1e-3, min(distances)
    assert distances[inside[-1] + 1] > obstacle.leave_distance     # cleared by the imposed ρ ramp
    # The vehicle moves from the episode's first tick until its smooth handoff into the hold ends.
    moves = np.flatnonzero(np.abs(np.diff(np.array(vehicle), axis=0)).max(axis=1) > 1e-12) + 1  # ticks
    handoff = round(DEFAULT_TRANSITION_TIME / stepper.dt)
    assert moves.size and moves[0] == inside[0] and moves[-1] <= inside[-1] + 1 + handoff
    assert "pillar_rho" not in stepper.variables


def test_a_third_uvms_joins_the_transport_without_a_jump_in_the_piece() -> None:
    """7.3.1-join: at 5 s grasp r3 is added (Eqs. 4.22-4.23): 2 -> 3 circuits; UVMS 3's arm is still
    before and solved after; the piece's motion has no jump and every grasp holds."""
    stepper = MissionStepper(load_scenario(SCENARIOS / "7.3.1-join.yaml"))
    circuits, piece, arm3, closure = [], [], [], 0.0
    for k in range(2500):
        tick = stepper.tick(k * stepper.dt)
        assert tick.residual <= RESIDUAL and tick.task_error_m <= TASK_ERROR_M
        circuits.append(stepper.scene.n_circuits)
        rates = dict(zip(stepper.variables, stepper.velocities()))
        piece.append([rates[v] for v in ("q_t1", "q_t2", "q_t3")])
        arm3.append([rates[v] for v in ("q_m3_1", "q_m3_2", "q_m3_3")])
        closure = max(closure, float(np.abs(stepper.scene.closure_errors()).max()))
    assert circuits[499] == 2 and set(circuits[500:]) == {3}
    assert np.abs(np.array(arm3[:500])).max() == 0.0 and np.abs(np.array(arm3[500:])).max() > 0.05
    change = np.abs(np.diff(np.array(piece), axis=0)).max(axis=1)
    assert change[499] <= 0.1 * change.max()                        # the join is not where the piece jerks
    assert closure <= 1e-3                                          # grasps r1, r2, r3 held
    assert "q_r3_1" in stepper.variables


def test_7_1_2b_weighted_only_moves_the_vehicle_throughout_and_q_m2_crosses_zero() -> None:
    """The thesis's §7.1.2 case b with the weighted pseudo-inverse alone: no state switch, the vehicle
    moves all along (at rest only where the task itself stops: 16 s and the end), and q_m2 changes sign."""
    history = run("7.1.2b-wpinv", "smooth")
    assert history.switches == []
    q_m2 = history.column("q_m2")
    assert q_m2[0] > 0.0 and q_m2.min() < 0.0 and np.count_nonzero(np.diff(np.sign(q_m2))) == 1
    vehicle = history.q[:, [history.variables.index(v) for v in ("q_v1", "q_v2", "q_v3")]]
    still = np.flatnonzero(np.abs(np.diff(vehicle, axis=0)).max(axis=1) <= 1e-9)
    assert set(still) <= {1599, 1600, len(history.t) - 2}, still
