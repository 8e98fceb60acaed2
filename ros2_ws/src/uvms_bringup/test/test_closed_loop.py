"""Mission + guidance with the dynamic plant in the loop (library level, no ROS).

Bounds, each about 3-5x the measured figure of docs/dynamic-plant.md (deterministic runs; the
margin covers floating-point and library-version differences, not behaviour changes):

- task (end-effector) error: the kinematic loop's is ~1e-5 m. The dynamic plant adds the
  tracking lag of the joint servos (three poles at -40 rad/s: a triple-integrator loop follows
  ramps exactly, so the lag is driven by the path's acceleration, ~3 a / w^2 ~ 0.5 mm per joint
  on the 0.2 m/s^2 quintic strokes, times the arm's lever) and of the vehicle (4 rad/s) against
  the arm's reaction: 5 mm on the thesis scene, 2 cm on the UR5 scene whose vehicle moves.
- reference-actual vehicle gap: the vehicle holds (or follows) its pose against the arm's
  reactions without saturating a thruster: 1 mm on the thesis scene, 1 cm on the UR5 scene.
- 0.2 m/s current (unknown to the controller, ramped in over 2 s, ~8 N of surge drag): the
  integral terms reject it; the end effector stays within 1 cm, the vehicle within 1 cm.
- section 7.1.2b: the mobile state asks for more surge than a BlueROV2 has (see its test).
"""

from __future__ import annotations

import numpy as np

from uvms_bringup.closed_loop import ClosedLoopHistory, run_closed_loop
from uvms_core.scenario import load_scenario, resolve_scenario_file
from uvms_sim.dynamics.parameters import plant_parameters
from uvms_sim.dynamics.plant import DynamicPlant
from uvms_sim.kinematic_plant import KinematicPlant

SCENARIOS = resolve_scenario_file("package://uvms_core/scenarios")  # the installed uvms_core scenarios
CURRENT = {"environment": {"current": {"velocity": [0.2, 0.0, 0.0], "ramp_time": 2.0}}}
_RUNS: dict[tuple[str, bool], tuple[ClosedLoopHistory, DynamicPlant]] = {}


def run(scenario: str, current: bool = False) -> tuple[ClosedLoopHistory, DynamicPlant]:
    """One closed-loop run per (scenario, current), shared by the tests of this module."""
    key = (scenario, current)
    if key not in _RUNS:
        params = plant_parameters(CURRENT if current else None)
        _RUNS[key] = run_closed_loop(load_scenario(SCENARIOS / scenario), lambda built: DynamicPlant(built, params))
    return _RUNS[key]


def kinematic(built) -> KinematicPlant:
    chains = built.scenario.chains
    hardware = [v for c in chains if not c.virtual for v in c.spec.variables]
    positions = built.positions()
    return KinematicPlant(hardware, [positions[v] for v in hardware],
                          ignored=[v for c in chains if c.virtual for v in c.spec.variables])


def test_the_loop_with_the_kinematic_plant_is_the_library_mission_run() -> None:
    history, _ = run_closed_loop(load_scenario(SCENARIOS / "7.1.1.yaml"), kinematic)
    assert history.max_task_error_m < 1e-5 and history.max_vehicle_gap_m == 0.0 and history.held_ticks == 0


def test_7_1_1_straight_line_with_the_dynamic_plant() -> None:
    history, plant = run("7.1.1.yaml")
    assert history.held_ticks == 0
    assert history.max_task_error_m < 0.005 and history.max_task_error_rad < 0.002
    assert history.max_vehicle_gap_m < 0.001 and history.max_vehicle_gap_rad < 0.001
    assert plant.saturation_times() == {} and plant.torque_limited == []
    arm = [history.variables.index(v) for v in ("q_m1", "q_m2", "q_m3")]
    assert np.ptp(history.actual[:, arm], axis=0).min() > 0.3  # the arm really did the 2.2 m strokes


def test_7_1_2b_hybrid_with_the_dynamic_plant() -> None:
    """Stationary until q_m2 nears its singularity (the thesis: 7.00 s); the mobile state then needs
    ~0.8 m/s of surge within 1 s (the kinematic run's vehicle rate), more than the BlueROV2's
    four horizontal T200 (≈ 113 N) give the 6.8 m UVMS: the thrusters saturate and the plant says so."""
    history, plant = run("7.1.2b-hybrid.yaml")
    assert history.held_ticks == 0
    first_switch = history.revisions[1][0]
    assert 6.9 <= first_switch <= 7.1
    before = history.t[:-1] < first_switch - 0.5  # the last 0.5 s: joint rates grow as q_m2 -> 0
    assert history.task_error_m[before].max() < 0.005
    assert history.gap(history.vehicle_linear)[:-1][before].max() < 0.001
    saturated = plant.saturation_times()
    assert set(saturated) == {"v1.0", "v1.1", "v1.2", "v1.3"}  # the horizontal thrusters only
    assert 1.0 < min(saturated.values()) and max(saturated.values()) < 5.0  # during the episodes only
    assert history.max_task_error_m < 0.6  # bounded through the episodes (measured 0.47 m)
    assert history.task_error_m[history.t[:-1] > 24.0].max() < 0.005  # and recovered (measured 0.9 mm)


def test_3d_ur5_mobile_with_the_dynamic_plant() -> None:
    history, plant = run("3d-ur5-mobile.yaml")
    assert history.held_ticks == 0
    assert history.max_task_error_m < 0.02 and history.max_task_error_rad < 0.01
    assert history.max_vehicle_gap_m < 0.01 and history.max_vehicle_gap_rad < 0.005
    assert plant.saturation_times() == {}
    moved = np.ptp(history.actual[:, :3], axis=0)
    assert moved.max() > 0.2  # the vehicle really shared the motion (mobile state)


def test_a_0_2_m_per_s_current_is_compensated() -> None:
    history, plant = run("3d-ur5-stationary.yaml", current=True)
    assert history.held_ticks == 0
    assert history.max_task_error_m < 0.01 and history.max_task_error_rad < 0.005
    assert history.task_error_m[history.t[:-1] > 10.0].max() < 0.002  # integral action has caught up
    assert history.max_vehicle_gap_m < 0.01
    assert plant.saturation_times() == {}
