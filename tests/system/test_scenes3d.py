"""3D intervention scenes with real manipulators, run through the library mission runner.

Every ``uvms_core/scenarios/3d-*.yaml`` runs once per switching mode per session (cached) and is
checked against forward kinematics written independently of the code under test
(:mod:`system.independent_fk`: Pinocchio models of the URDFs, RPY poses of the virtual
chains): end-effector (task) and grasp errors within 1e-3 m and 1e-3 rad at every tick.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from uvms_core.scenario import Scenario, WaypointGenerator, load_scenario, parse_scenario
from uvms_mission.handover import DEFAULT_LONGEST_STOP
from uvms_mission.mission_core import MissionError
from uvms_mission.mission_run import MissionHistory, MissionStepper, run_mission

from .independent_fk import SceneFK

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios"
SCENES_3D = sorted(p.stem for p in SCENARIOS.glob("3d-*.yaml"))
WITH_EVENTS = ["3d-panda-limits", "3d-two-uvms"]
RUNS = [(name, "smooth") for name in SCENES_3D] + [(name, "abrupt") for name in WITH_EVENTS]
POSITION_ERROR = 1e-3     # m, acceptance bound of the issue
ORIENTATION_ERROR = 1e-3  # rad
RESIDUAL = 1e-6           # ‖N q̇‖ of every solve


@cache
def scenario(name: str) -> Scenario:
    return load_scenario(SCENARIOS / f"{name}.yaml")


@cache
def run(name: str, switching: str = "smooth") -> MissionHistory:
    return run_mission(scenario(name), switching)


def _variables_of(name: str, chain: str) -> list[str]:
    return next(c.spec.variables for c in scenario(name).chains if c.name == chain)


def test_there_are_the_four_issue_scenes_and_the_two_feature_scenes() -> None:
    assert set(SCENES_3D) == {"3d-ur5-stationary", "3d-ur5-mobile", "3d-dual-arm", "3d-two-uvms",
                              "3d-panda-limits", "3d-pitch90"}
    assert all(scenario(name).spec.screw_system == "spatial" for name in SCENES_3D)


@pytest.mark.parametrize(("name", "switching"), RUNS, ids=[f"{n}-{s}" for n, s in RUNS])
def test_every_3d_run_tracks_its_path_and_holds_its_grasps_by_independent_fk(name: str, switching: str) -> None:
    history = run(name, switching)
    worst_m, worst_rad = SceneFK(scenario(name)).worst_errors(history)
    print(f"{name} ({switching}): max end-effector/grasp error {worst_m:.3g} m, {worst_rad:.3g} rad; "
          f"task error reported {history.max_task_error_m:.3g} m, {history.max_task_error_rad:.3g} rad")
    assert np.all(np.isfinite(history.q))
    assert history.t[-1] == pytest.approx(scenario(name).spec.time.duration)
    assert worst_m <= POSITION_ERROR and worst_rad <= ORIENTATION_ERROR
    assert history.max_task_error_m <= POSITION_ERROR and history.max_task_error_rad <= ORIENTATION_ERROR
    assert history.max_residual <= RESIDUAL


@pytest.mark.parametrize("name", SCENES_3D)
def test_the_task_chain_really_follows_the_file_path(name: str) -> None:
    """The primary task variables end at their initial value plus the last relative waypoint, and the
    grasp variables never move (grasps held)."""
    history = run(name)
    spec = scenario(name).spec
    for variable, generator in spec.task.items():
        if not variable.startswith(("q_t", "q_r")):
            continue
        column = history.column(variable)
        if isinstance(generator, WaypointGenerator):
            assert generator.relative
            assert column[-1] - column[0] == pytest.approx(generator.positions[-1], abs=1e-12)
        else:
            assert np.ptp(column) == 0.0


def test_stationary_vehicles_hold_and_a_mobile_vehicle_shares_the_motion() -> None:
    still = run("3d-ur5-stationary")
    for name in ("3d-ur5-stationary", "3d-dual-arm"):
        vehicle = run(name).q[:, [run(name).variables.index(v) for v in _variables_of(name, "v1")]]
        assert np.ptp(vehicle, axis=0).max() == 0.0
    mobile = run("3d-ur5-mobile")
    vehicle = np.ptp(mobile.q[:, [mobile.variables.index(v) for v in _variables_of("3d-ur5-mobile", "v1")]], axis=0)
    # Weights 10 (translation) and 100 (rotation): the hull translates most of the 1 m path and
    # barely turns; the arm's base pan swings more than when the vehicle held still.
    assert vehicle[:3].max() > 0.5 and vehicle[3:].max() < 0.1
    assert np.ptp(mobile.column("q_m1")) > np.ptp(still.column("q_m1"))


@pytest.mark.parametrize("switching", ["smooth", "abrupt"])
def test_each_uvms_goes_mobile_on_its_own_near_its_elbow_singularity(switching: str) -> None:
    """3d-two-uvms: episodes for both systems; σ_min of the arm (Pinocchio Jacobian) is below the
    0.08 entry threshold when an episode starts (abrupt) or no later than that (smooth, which
    anticipates the guard), never below the protected 0.02, and above the 0.16 exit threshold
    when it ends; each vehicle moves only during its own episodes (and, with smooth switching,
    the stop of at most DEFAULT_LONGEST_STOP that follows)."""
    name = "3d-two-uvms"
    history = run(name, switching)
    fk = SceneFK(scenario(name))
    episodes = history.episodes("mobile")
    assert {e.system for e in episodes} == {"uvms1", "uvms2"}
    assert len(episodes) >= 4
    dt = history.t[1] - history.t[0]
    stop = int(round(DEFAULT_LONGEST_STOP / dt)) if switching == "smooth" else 0
    for system, arm, vehicle in (("uvms1", "m1", "v1"), ("uvms2", "m2", "v2")):
        arm_columns = [history.variables.index(v) for v in _variables_of(name, arm)]
        sigma_min = np.array([float(fk.arms[arm].singular_values(row[arm_columns])[-1]) for row in history.q])
        assert sigma_min.min() > 0.02
        moving = np.zeros(len(history.t) - 1, dtype=bool)
        for e in (e for e in episodes if e.system == system):
            start = int(round(e.start / dt))
            assert 0.08 <= sigma_min[start - 1]
            if switching == "abrupt":
                assert sigma_min[start] < 0.08
            end = len(history.t) - 1 if e.end is None else int(round(e.end / dt))
            if e.end is not None:
                assert sigma_min[end] > 0.16
            moving[start:end + stop] = True
        vehicle_columns = [history.variables.index(v) for v in _variables_of(name, vehicle)]
        step = np.abs(np.diff(history.q[:, vehicle_columns], axis=0)).max(axis=1)
        assert step[~moving].max() < 1e-12 and step[moving].max() > 0.0


def test_urdf_joint_limits_are_the_chain_limits_of_the_scenario() -> None:
    """scene_builder adds a URDF arm's limits to the resolved chain (for limit_margin guards); a limit
    given in the scenario overrides the URDF's in the scene."""
    base = scenario("3d-panda-limits")
    stepper = MissionStepper(base)
    lower, upper = SceneFK(base).arms["m1"].limits
    arm = next(c for c in base.chains if c.name == "m1")
    assert [arm.limits[v] for v in arm.spec.variables] == [[lo, hi] for lo, hi in zip(lower, upper)]
    assert stepper.signals()["limit_margin:q_m7"] == pytest.approx(upper[6] - 0.785)
    override = parse_scenario(
        "extends: 3d-panda-limits.yaml\nchains:\n" + _chains_with_limit("{q_m7: [-1.0, 2.0]}"),
        str(SCENARIOS / "override.yaml"), [REPO / "ros2_ws" / "src" / "uvms_core" / "chains"])
    info = {v.name: v for v in MissionStepper(override).scene.variable_info}
    assert (info["m1.panda_joint7"].lower, info["m1.panda_joint7"].upper) == (-1.0, 2.0)
    assert (info["m1.panda_joint6"].lower, info["m1.panda_joint6"].upper) == (lower[5], upper[5])


def _chains_with_limit(limits: str) -> str:
    """The chains of 3d-panda-limits with ``limits`` on the arm (lists replace the base's)."""
    return f"""  - {{name: v1, library: vehicle_6dof, variables: [q_v1, q_v2, q_v3, q_v4, q_v5, q_v6],
     initial: [0.0, 0.0, -5.0, 0.0, 0.0, 0.0]}}
  - {{name: m1, library: panda, base: v1, mount: {{x: 1.0, z: -0.3, roll: 3.141592653589793}},
     variables: [q_m1, q_m2, q_m3, q_m4, q_m5, q_m6, q_m7], initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
     limits: {limits}}}
  - {{name: t, library: task_cartesian, end: m1, variables: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6]}}
"""


def test_the_limit_guard_keeps_every_panda_joint_inside_its_urdf_limits() -> None:
    """Without its event the tool turn drives panda_joint7 past its URDF upper limit (so far that
    guidance refuses the joint's state and the run stops); with it every joint stays at least 0.1 rad
    inside its limits (the smooth handoff overshoots the 0.15 rad entry margin a little) and the turn
    is still completed by the other joints and the vehicle."""
    name = "3d-panda-limits"
    lower, upper = SceneFK(scenario(name)).arms["m1"].limits
    columns = _variables_of(name, "m1")
    free = parse_scenario("extends: 3d-panda-limits.yaml\nevents: []\n"
                          "systems: {uvms1: {states: {mobile: {primary: []}}}}\n",
                          str(SCENARIOS / "no-guard.yaml"), [REPO / "ros2_ws" / "src" / "uvms_core" / "chains"])
    with pytest.raises(MissionError, match=r"actual q_m7 = \S+ is beyond its limits"):
        run_mission(free)
    for switching in ("smooth", "abrupt"):
        guarded = run(name, switching)
        q = guarded.q[:, [guarded.variables.index(v) for v in columns]]
        margin = np.minimum(q - lower, upper - q).min()
        print(f"{name} ({switching}): smallest joint-limit margin {margin:.3f} rad")
        assert margin >= 0.1
        assert [(e.system, e.state) for e in guarded.episodes()] == [("uvms1", "mobile")]
