"""Physics of the dynamic plant: statics, free decay, energy, allocation, faults, variable maps, parameters."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from uvms_core.scenario import ScenarioError, load_scenario, parse_scenario, resolve_scenario_file
from uvms_core.scene_builder import build_scene
from uvms_sim.dynamics.parameters import (
    PlantParameterError,
    plant_parameters,
    read_plant_file,
    scenario_plant_parameters,
)
from uvms_sim.dynamics.plant import DynamicPlant
from uvms_sim.dynamics.thrusters import ThrusterBank, allocation_matrix
from uvms_sim.kinematic_plant import PlantInputError

SCENARIOS = resolve_scenario_file("package://uvms_core/scenarios")  # the installed uvms_core scenarios
LIBRARY = [resolve_scenario_file("package://uvms_core/chains")]
VEHICLE_ONLY = """
version: 1
name: vehicle only
screw_system: spatial
time: {step: 0.01, duration: 1.0}
chains:
  - {name: v1, library: vehicle_6dof, variables: [x, y, z, yaw, pitch, roll], initial: [1.0, -2.0, -5.0, 0.3, 0.0, 0.0]}
systems:
  uvms1: {vehicle: v1, states: {hold: {primary: [x, y, z, yaw, pitch, roll]}}, initial_state: hold}
task: {x: {generator: const}, y: {generator: const}, z: {generator: const}, yaw: {generator: const},
       pitch: {generator: const}, roll: {generator: const}}
"""
NEUTRAL = {"vehicle": {"volume": 13.5 / 1000.0}}  # B = ρ g ∇ = m g (ρ = 1000 kg/m³); r_b 1 cm above r_g


def vehicle_plant(overrides: dict) -> DynamicPlant:
    scenario = parse_scenario(VEHICLE_ONLY, str(SCENARIOS / "vehicle_only.yaml"), LIBRARY)
    return DynamicPlant(build_scene(scenario), plant_parameters(overrides))


def test_neutral_buoyancy_with_cob_above_cog_stays_at_rest() -> None:
    plant = vehicle_plant(NEUTRAL)
    start = np.array(plant.positions)
    plant.coast(5.0)
    assert plant.params.weight == pytest.approx(plant.params.buoyancy)
    assert np.abs(np.array(plant.positions) - start).max() < 1e-12
    assert np.abs(plant.velocities).max() < 1e-12


@pytest.mark.parametrize("quadratic", [0.0, 190.0])
def test_heave_free_decay_matches_the_closed_form(quadratic: float) -> None:
    """m' ẇ = −d_l w − d_q |w| w, m' = m + Z_ẇ: w(t) = a w₀ e^{−at} / (a + b w₀ (1 − e^{−at})),
    a = d_l/m', b = d_q/m' (b = 0: the exponential)."""
    damping = {"quadratic_damping": [141.0, 217.0, quadratic, 1.19, 0.47, 1.5]}
    plant = vehicle_plant({"vehicle": {**NEUTRAL["vehicle"], **damping}})
    w0, mass = 0.5, 13.5 + 18.68
    a, b = 33.0 / mass, quadratic / mass
    plant.set_state(velocities={"z": w0})
    worst = 0.0
    for k in range(1, 21):
        plant.coast(0.1)
        t = 0.1 * k
        exact = a * w0 * math.exp(-a * t) / (a + b * w0 * (1.0 - math.exp(-a * t)))
        worst = max(worst, abs(plant.velocities[2] - exact) / exact)
    # first-order integrator at h = 1 ms: relative error ~ λ h t / 2, λ = (d_l + 2 d_q w₀)/m′ ≤ 6.9 1/s
    assert worst < 5e-3
    assert np.abs(np.array(plant.velocities)[[0, 1, 3, 4, 5]]).max() < 1e-12  # pure heave stays pure


def _ur5_plant(overrides: dict) -> DynamicPlant:
    return DynamicPlant(build_scene(load_scenario(SCENARIOS / "3d-ur5-stationary.yaml")), plant_parameters(overrides))


KICK = {"q_v1": 0.2, "q_v2": -0.1, "q_v3": 0.1, "q_v4": 0.2, "q_v5": 0.1, "q_v6": -0.3, "q_m1": 0.5, "q_m3": -0.4}


def _coasting_energy(plant: DynamicPlant) -> np.ndarray:
    """Mechanical energy (J) every 0.1 s over 2 s of coasting (thrust and torques off) after a kick."""
    plant.set_state(velocities=KICK)
    energy = [plant.energy()]
    for _ in range(20):
        plant.coast(0.1)
        energy.append(plant.energy())
    return np.array(energy)


def test_energy_is_conserved_without_damping_and_decreases_with_it() -> None:
    undamped = {"vehicle": {**NEUTRAL["vehicle"], "linear_damping": [0.0] * 6, "quadratic_damping": [0.0] * 6},
                "arms": {"joint_damping": 0.0}}
    energy = _coasting_energy(_ur5_plant(undamped))
    assert np.ptp(energy) / energy[0] < 2e-3  # conserved to the integrator's O(h) tolerance
    energy = _coasting_energy(_ur5_plant(NEUTRAL))
    assert np.all(np.diff(energy) <= 1e-9 * energy[0])
    assert energy[-1] < 0.5 * energy[0]


def test_allocation_reproduces_a_feasible_wrench_and_saturates_visibly_outside() -> None:
    params = plant_parameters().thrusters
    bank = ThrusterBank(params, np.arange(6))
    wrench = np.array([20.0, -10.0, 30.0, 1.0, -0.5, 2.0])
    command = bank.allocate(wrench)
    assert np.allclose(bank.matrix @ command, wrench, atol=1e-9) and not bank.saturated.any()
    command = bank.allocate(np.array([300.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
    assert bank.saturated[:4].all() and np.abs(command).max() == pytest.approx(40.0)
    assert (bank.matrix @ command)[0] == pytest.approx(4 * 40.0 * math.sqrt(0.5))  # the surge capacity, not 300 N
    bank.step(command, 0.5)
    assert bank.saturation_time[:4] == pytest.approx([0.5] * 4)


def test_allocation_matrix_of_the_default_layout() -> None:
    """FLU body frame: the four horizontal thrusters give surge, sway and yaw, the vertical ones
    heave (up), roll and pitch; |N| per horizontal thruster = 0.7071 (0.156 + 0.111) m."""
    t = allocation_matrix(plant_parameters().thrusters)
    assert np.allclose(t[2, :4], 0.0) and np.allclose(t[2, 4:], 1.0)
    assert np.allclose(np.abs(t[5, :4]), 0.1888, atol=1e-4) and np.allclose(t[5, 4:], 0.0)
    assert np.linalg.matrix_rank(t) == 6


def test_a_failed_thruster_produces_no_thrust() -> None:
    bank = ThrusterBank(plant_parameters().thrusters, np.arange(6))
    bank.fail(2)
    wrench = np.array([10.0, 5.0, -20.0, 0.5, 0.5, -1.0])
    command = bank.allocate(wrench)
    assert command[2] == 0.0 and np.allclose(bank.matrix @ command, wrench, atol=1e-9)  # the other seven suffice
    bank.step(np.full(8, 30.0), 1.0)
    assert bank.thrust[2] == 0.0 and bank.thrust[0] > 0.0
    plant = _ur5_plant({"thrusters": {"failures": [{"thruster": 5, "at": 0.05}]}})
    names, target = plant.names, plant.positions
    target[2] += 0.05  # ask for heave: the vertical thrusters work
    for _ in range(20):
        plant.apply_reference(names, target, 0.01)
    thrust = plant.thrusts()[0]
    assert thrust[5] == 0.0 and np.abs(thrust[[4, 6, 7]]).min() > 0.1
    assert plant.failed_thrusters == ["v1.5"]


def test_euler_angles_and_pinocchio_configuration_round_trip() -> None:
    plant = _ur5_plant({})
    uvms = plant.uvms
    rng = np.random.default_rng(3)
    built = build_scene(load_scenario(SCENARIOS / "3d-ur5-stationary.yaml"))
    for _ in range(20):
        positions = dict(zip(uvms.variables, rng.uniform(-1.4, 1.4, len(uvms.variables))))
        q = uvms.configuration(positions)
        back = uvms.positions(q, positions)
        assert max(abs(back[n] - positions[n]) for n in positions) < 1e-12
        rates = dict(zip(uvms.variables, rng.normal(size=len(uvms.variables))))
        v = uvms.velocity(q, rates)
        assert max(abs(uvms.rates(q, v)[n] - rates[n]) for n in rates) < 1e-12
        # the rates are those of the positions: integrate ν over a short time and difference
        ahead = uvms.positions(pin.integrate(uvms.model, q, 1e-6 * v), positions)
        assert max(abs((ahead[n] - positions[n]) / 1e-6 - rates[n]) for n in rates) < 1e-4
        # same poses as the kinematic scene: the arm's tip in the world
        built.scene.set_positions({built.scene_name[n]: p for n, p in positions.items()})
        pin.framesForwardKinematics(uvms.model, uvms.data, q)
        tip = uvms.data.oMf[uvms.arms[0].tip_frame].homogeneous
        assert np.abs(tip - built.scene.link_pose("m1")).max() < 1e-12
    yaw = {**positions, "q_v4": math.pi - 0.01}
    wrapped = uvms.positions(uvms.configuration({**yaw, "q_v4": math.pi + 0.01}), yaw)
    assert wrapped["q_v4"] == pytest.approx(math.pi + 0.01)  # continuous through ±π


def test_plant_interface_reports_like_the_kinematic_plant() -> None:
    plant = DynamicPlant(build_scene(load_scenario(SCENARIOS / "7.1.1.yaml")))
    names = plant.names
    assert names == ["q_v1", "q_v2", "q_v3", "q_m1", "q_m2", "q_m3"]
    report = plant.apply_reference([*names, "q_t1", "zz"], [*plant.positions, 4.0, 1.0], 0.01)
    assert report.unknown == ["zz"] and report.applied == names
    plant.lock("q_m2")
    before = plant.positions[4]
    target = plant.positions
    target[4] += 0.3
    report = plant.apply_reference(names, target, 0.01)
    assert report.locked == ["q_m2"] and plant.positions[4] == before and plant.locked == ["q_m2"]
    with pytest.raises(PlantInputError, match="not finite for \\['q_m1'\\]"):
        plant.apply_reference(["q_m1"], [math.nan], 0.01)
    with pytest.raises(PlantInputError, match="vehicle variables have no brake"):
        plant.lock("q_v1")


@pytest.mark.parametrize(("overrides", "message"), [
    ({"vehicle": {"mass": -1.0}}, r"plant\.vehicle\.mass: must be positive, got -1"),
    ({"vehicle": {"added_mass": [1.0, 2.0]}}, r"plant\.vehicle\.added_mass: must be a list of 6 numbers"),
    ({"vehicle": {"linear_damping": [1.0, -2.0, 0, 0, 0, 0]}}, r"plant\.vehicle\.linear_damping\[1\]: must be >= 0"),
    ({"vehicle": {"inertia": [0.26, ".nan", 0.37]}}, r"plant\.vehicle\.inertia\[1\]: must be a number"),
    ({"environment": {"water_density": float("nan")}}, r"plant\.environment\.water_density: must be finite"),
    ({"thrusters": {"max_thrust": 0.0}}, r"plant\.thrusters\.max_thrust: must be positive"),
    ({"thrusters": {"maxthrust": 10.0}}, r"plant\.thrusters\.maxthrust: is not a parameter here"),
    ({"thrusters": {"failures": [{"thruster": 8, "at": 1.0}]}},
     r"plant\.thrusters\.failures\[0\]\.thruster: must be a thruster index 0\.\.7"),
    ({"thrusters": {"directions": [[1.0, 1.0, 0.0]] * 8}}, r"plant\.thrusters\.directions\[0\]: must be a unit vector"),
    ({"control": {"joint_bandwidth": True}}, r"plant\.control\.joint_bandwidth: must be a number"),
])
def test_bad_parameters_name_their_key_path(overrides: dict, message: str) -> None:
    with pytest.raises(PlantParameterError, match=message):
        plant_parameters(overrides)


def test_a_bad_parameter_file_is_refused_with_its_path(tmp_path: Path) -> None:
    broken = tmp_path / "broken.yaml"
    broken.write_text("vehicle: [1, 2\n")
    with pytest.raises(PlantParameterError, match="plant: cannot read .*broken.yaml"):
        read_plant_file(broken)
    partial = tmp_path / "partial.yaml"
    partial.write_text("internal_step: 0.001\n")
    with pytest.raises(PlantParameterError, match=r"plant\.vehicle: is missing"):
        plant_parameters(defaults=partial)


def _with_plant(tmp_path: Path, plant: str):
    mine = tmp_path / "mine.yaml"
    mine.write_text(f"extends: {SCENARIOS / '7.1.1.yaml'}\nplant: {plant}\n")
    return load_scenario(mine)


def test_a_scenarios_plant_section_overrides_the_default_set(tmp_path: Path) -> None:
    scenario = _with_plant(tmp_path, "{model: dynamic, parameters: {thrusters: {failures: [{thruster: 2, at: 10.0}]},"
                                     " control: {vehicle_bandwidth: 3.0}}}")
    parameters = scenario_plant_parameters(scenario, {"control": {"joint_bandwidth": 30.0}})
    assert scenario.spec.plant.model == "dynamic"
    assert [(f.thruster, f.at) for f in parameters.thrusters.failures] == [(2, 10.0)]
    assert (parameters.control.vehicle_bandwidth, parameters.control.joint_bandwidth) == (3.0, 30.0)
    assert parameters.vehicle.mass == plant_parameters().vehicle.mass  # the rest from the default file


def test_a_bad_plant_section_names_the_scenario_and_the_key(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"mine\.yaml: plant\.parameters\.vehicle\.mass: must be positive"):
        scenario_plant_parameters(_with_plant(tmp_path, "{model: dynamic, parameters: {vehicle: {mass: -1}}}"))
    with pytest.raises(ScenarioError, match=r"mine\.yaml: plant\.file: cannot read .*nothere\.yaml"):
        scenario_plant_parameters(_with_plant(tmp_path, "{model: dynamic, file: nothere.yaml}"))
    with pytest.raises(ScenarioError, match=r"plant\.model: Input should be 'kinematic' or 'dynamic'"):
        _with_plant(tmp_path, "{model: wet}")
