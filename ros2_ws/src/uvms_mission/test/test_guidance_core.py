"""Guidance's tick without DDS: a solve, and the safe hold on bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from uvms_msgs.msg import GuidanceStatus

from guidance_setup import configured_guidance
from uvms_core import guidance_core
from uvms_core.guidance_core import ChainConfig, GuidanceCore, GuidanceInputError
from uvms_core.lockstep import ReferenceBuffer
from uvms_core.scenario import resolve_scenario_file
from uvms_core.scene_builder import load_and_build
from uvms_mission.mission_core import MissionSupervisor, tick_sample_stamps
from uvms_mission.trajectories import TrajectorySample
from variants import elbow_guard_variant

SCENARIOS = resolve_scenario_file("package://uvms_core/scenarios")  # the installed uvms_core scenarios
SCENARIO = str(SCENARIOS / "7.1.1.yaml")
STEP = 10_000_000


@pytest.fixture
def setup() -> tuple[GuidanceCore, MissionSupervisor, ReferenceBuffer]:
    core, plan = configured_guidance(SCENARIO)
    buffer = ReferenceBuffer()
    for sample in plan.samples(tick_sample_stamps(0, STEP, "euler", resend=False)):
        buffer.add(sample.stamp_ns, sample.revision, sample.names, sample.positions, sample.velocities)
    return core, plan, buffer


def _actual(core: GuidanceCore) -> tuple[list[str], list[float]]:
    names = ["q_v1", "q_v2", "q_v3", "q_m1", "q_m2", "q_m3"]
    positions = dict(zip(core.variables, core.scene.positions.tolist()))
    return names, [positions[n] for n in names]


def test_flags_are_the_message_constants() -> None:
    assert (guidance_core.FLAG_DAMPED, guidance_core.FLAG_RANK_DEFICIENT, guidance_core.FLAG_HOLD,
            guidance_core.FLAG_STALE_INPUT, guidance_core.FLAG_NONFINITE_INPUT, guidance_core.FLAG_INVALID_INPUT,
            guidance_core.FLAG_GUARD_CROSSING) == (
        GuidanceStatus.FLAG_DAMPED, GuidanceStatus.FLAG_RANK_DEFICIENT, GuidanceStatus.FLAG_HOLD,
        GuidanceStatus.FLAG_STALE_INPUT, GuidanceStatus.FLAG_NONFINITE_INPUT, GuidanceStatus.FLAG_INVALID_INPUT,
        GuidanceStatus.FLAG_GUARD_CROSSING)


@pytest.mark.parametrize("protect", [None, 2.5])
def test_a_plan_that_reaches_a_protected_value_is_flagged(protect: float | None, tmp_path) -> None:
    """7.1.2b-hybrid's first tick plans q_m2 ≈ 2.09 rad: clear of the scenario's protected 0, but past a
    protected 2.5 (a variant whose guard sits at 3 rad): FLAG_GUARD_CROSSING and the crossing in the
    message, the reference still planned (not a hold)."""
    scenario = SCENARIOS / "7.1.2b-hybrid.yaml"
    if protect is not None:
        variant = tmp_path / "variant.yaml"
        variant.write_text(elbow_guard_variant(enter=3.0, leave=3.1, target=3.2, protect=protect, name="elbow_guard"))
        scenario = variant
    core, plan = configured_guidance(scenario)
    buffer = ReferenceBuffer()
    for sample in plan.samples(tick_sample_stamps(0, STEP, "euler", resend=False)):
        buffer.add(sample.stamp_ns, sample.revision, sample.names, sample.positions, sample.velocities)
    outcome = core.step(0.0, 0.01, *_actual(core), buffer.reference())
    assert not outcome.held
    if protect is None:
        assert not outcome.flags & guidance_core.FLAG_GUARD_CROSSING and outcome.crossed == ()
    else:
        assert outcome.flags & guidance_core.FLAG_GUARD_CROSSING and outcome.crossed == ("elbow_guard",)
        assert "elbow_guard: q_m2 = 2.0" in outcome.message and "must stay above 2.5" in outcome.message


def test_a_measurement_spike_holds_instead_of_being_planned_from(setup) -> None:
    """A finite glitch (q_m2 at 1e6 rad one tick; §7.1.1 gives the arm no limits) moved faster than
    max_rate: guidance holds the last safe reference into the spike and out of it, then solves again."""
    core, plan, buffer = setup
    names, positions = _actual(core)
    first = core.step(0.0, 0.01, names, positions, buffer.reference())
    assert not first.held
    spike = [1e6 if n == "q_m2" else q for n, q in zip(names, positions)]
    into = core.step(0.01, 0.01, names, spike, buffer.reference())
    assert into.held and into.flags & guidance_core.FLAG_INVALID_INPUT
    assert "actual q_m2 moved" in into.message and "above max_rate 10/s" in into.message
    assert into.positions == first.positions  # the last safe reference
    out = core.step(0.02, 0.01, names, positions, buffer.reference())
    assert out.held and "actual q_m2 moved" in out.message
    with pytest.raises(GuidanceInputError, match="max_rate must be a positive number"):
        GuidanceCore(core.scene, core.scenario_variables, {}, "euler", max_rate=0.0)


def test_a_measured_joint_beyond_its_limits_is_refused() -> None:
    """The Panda's URDF limits reach the scene: a measured joint 0.5 rad past one is a measurement fault."""
    core, plan = configured_guidance(SCENARIOS / "3d-panda-limits.yaml")
    infos = {name: info for name, info in zip(core.variables, core.scene.variable_info)}
    joint = next(n for n, i in infos.items() if math.isfinite(i.upper))
    hardware = [c for c in plan.scenario.chains if not c.virtual]
    names = [v for c in hardware for v in c.spec.variables]
    positions = dict(zip(core.variables, core.scene.positions.tolist()))
    measured = [infos[n].upper + 0.5 if n == joint else positions[n] for n in names]
    never_read = lambda t: pytest.fail("guidance integrated a refused measurement")  # noqa: E731
    outcome = core.step(0.0, 0.01, names, measured, never_read)
    assert outcome.held and outcome.flags & guidance_core.FLAG_INVALID_INPUT
    assert f"actual {joint} = " in outcome.message and "beyond its limits" in outcome.message


def test_a_step_solves_and_reports(setup) -> None:
    core, _, buffer = setup
    outcome = core.step(0.0, 0.01, *_actual(core), buffer.reference())
    assert not outcome.held and outcome.flags == 0
    assert outcome.rank == 3 and math.isfinite(outcome.condition_number)
    assert outcome.closure_residual < 1e-6 and outcome.task_error < 1e-9
    assert outcome.names == core.variables and len(outcome.positions) == len(core.variables)


def test_nan_actual_joints_hold_the_last_safe_reference(setup) -> None:
    core, _, buffer = setup
    safe = core.step(0.0, 0.01, *_actual(core), buffer.reference()).positions
    names, positions = _actual(core)
    positions[4] = math.nan
    outcome = core.step(0.01, 0.01, names, positions, buffer.reference())
    assert outcome.held and outcome.flags == guidance_core.FLAG_HOLD | guidance_core.FLAG_NONFINITE_INPUT
    assert outcome.positions == safe and outcome.velocities == [0.0] * len(safe)
    assert "q_m2" in outcome.message


def test_missing_sample_holds_and_leaves_the_scene_unchanged(setup) -> None:
    core, _, buffer = setup
    before = core.scene.positions.copy()
    outcome = core.step(0.01, 0.01, *_actual(core), buffer.reference())  # no sample at 0.01 + 0.01
    assert outcome.held and "missing task reference sample at t = 0.02" in outcome.message
    np.testing.assert_array_equal(core.scene.positions, before)


def test_active_chain_of_another_scenario_is_refused(setup) -> None:
    core, plan, _ = setup
    chain = plan.active_chain()
    names = list(chain.variable_names)
    names[0] = "x_other"
    with pytest.raises(GuidanceInputError, match="not this scenario's"):
        core.configure(ChainConfig.from_columns(2, names, chain.primary_mask, chain.weights, chain.clik_gains))
    with pytest.raises(GuidanceInputError, match="differ in length"):
        ChainConfig.from_columns(2, chain.variable_names, chain.primary_mask[:-1], chain.weights, chain.clik_gains)


def test_no_chain_holds() -> None:
    built = load_and_build(SCENARIO)
    core = GuidanceCore(built.scene, built.variables, built.scene_name, "euler")
    outcome = core.step(0.0, 0.01, ["q_m1"], [0.0], lambda t: (np.zeros(6), np.zeros(6)))
    assert outcome.held and outcome.message == "no active chain yet"


def test_mission_supervisor_publishes_the_partition_and_samples() -> None:
    built = load_and_build(SCENARIO)
    plan = MissionSupervisor(built.scenario, built=built)
    chain = plan.active_chain()
    assert chain.revision == 1 and chain.screw_system_dimension == 3 and chain.circuit_count == 1
    assert chain.subchain_of_variable[:3] == ["v1"] * 3 and chain.active_subchains == ["v1", "m1", "t"]
    assert [n for n, p in zip(chain.variable_names, chain.primary_mask) if p] == list(plan.primary)
    assert len(chain.circuit_matrix) == len(chain.variable_names)
    assert chain.weight_blend_duration == 0.0 and chain.initial_weights == []
    assert tick_sample_stamps(0, STEP, "euler", resend=False) == [0, STEP]
    assert tick_sample_stamps(5, STEP, "euler", resend=False) == [6 * STEP]
    # After a change of model at t_5 the new primaries need t_5 too.
    assert tick_sample_stamps(5, STEP, "rk4", resend=True) == [5 * STEP, 5 * STEP + STEP // 2, 6 * STEP]
    samples = plan.samples([0, STEP])
    assert [s.revision for s in samples] == [1, 1] and samples[0].names == list(plan.primary)


def test_chain_config_blends_weights_from_the_message_fields() -> None:
    names, mask, gains = ["a", "b"], [True, False], [1.0, 0.0]
    config = ChainConfig.from_columns(3, names, mask, [1.0, 100.0], gains, [1.0e4, 1.0], 2.0, 0.5)
    blend = config.blend
    assert blend.at(2.0) == pytest.approx({"a": 1.0e4, "b": 1.0})
    assert blend.at(2.25) == pytest.approx({"a": 100.0, "b": 10.0})  # geometric mean at the quintic's midpoint
    assert blend.at(2.5) == pytest.approx({"a": 1.0, "b": 100.0}) and blend.done(2.5) and not blend.done(2.4)
    assert ChainConfig.from_columns(3, names, mask, [1.0, 100.0], gains).blend is None
    with pytest.raises(GuidanceInputError, match="1 initial weights for 2 variables"):
        ChainConfig.from_columns(3, names, mask, [1.0, 100.0], gains, [1.0], 2.0, 0.5)
    with pytest.raises(GuidanceInputError, match="initial weights must be positive"):
        ChainConfig.from_columns(3, names, mask, [1.0, 100.0], gains, [0.0, 1.0], 2.0, 0.5)
    with pytest.raises(GuidanceInputError, match="weights must be positive"):
        ChainConfig.from_columns(3, names, mask, [1.0, -1.0], gains)
    with pytest.raises(GuidanceInputError, match="duration"):
        ChainConfig.from_columns(3, names, mask, [1.0, 1.0], gains, [1.0, 1.0], 0.0, math.nan)


def test_euler_secant_is_the_mean_rate_over_the_step() -> None:
    reference = guidance_core.euler_secant(lambda t: (np.array([t * t]), np.array([2.0 * t])), 1.0, 0.1)
    position, velocity = reference(1.0)
    assert position[0] == 1.0 and velocity[0] == pytest.approx(2.1)  # (1.1² − 1²) / 0.1, not q̇_d(1) = 2
    position, velocity = reference(1.1)  # the step's end: the generator's own sample
    assert position[0] == pytest.approx(1.21) and velocity[0] == pytest.approx(2.2)


@pytest.mark.parametrize("scenario", ["7.1.1", "7.3.1", "3d-two-uvms"])
def test_a_guidance_started_mid_run_plans_the_libraries_next_step(scenario: str) -> None:
    """A restarted guidance has its scene at the scenario's start. Its first step at t_k > 0, from the
    measured joints and the mission's samples alone, must give the library run's next hardware positions:
    nothing guidance integrated before t_k (its virtual chains' values) enters the step."""
    from uvms_core.scenario import load_scenario
    from uvms_mission.mission_run import MissionStepper

    file = str(SCENARIOS / f"{scenario}.yaml")
    loaded = load_scenario(file)
    step, k = loaded.spec.time.step, 150
    stepper = MissionStepper(loaded)
    for tick in range(k):
        stepper.tick(tick * step)
    at_k = dict(zip(stepper.variables, stepper.positions().tolist()))
    stepper.tick(k * step)
    next_positions = dict(zip(stepper.variables, stepper.positions().tolist()))
    core, plan = configured_guidance(file)  # a fresh guidance: its scene at the scenario's start
    buffer = ReferenceBuffer()
    step_ns = round(step * 1e9)
    for sample in plan.samples(tick_sample_stamps(k, step_ns, loaded.spec.time.integrator, resend=True)):
        buffer.add(sample.stamp_ns, sample.revision, sample.names, sample.positions, sample.velocities)
    hardware = [v for chain in loaded.chains if not chain.virtual for v in chain.spec.variables]
    start = dict(zip(core.variables, core.scene.positions.tolist()))
    assert max(abs(start[n] - at_k[n]) for n in hardware) > 0.05  # the fresh scene is far from t_k
    outcome = core.step(k * step, step, hardware, [at_k[n] for n in hardware], buffer.reference())
    assert not outcome.held, outcome.message
    planned = dict(zip(outcome.names, outcome.positions))
    assert max(abs(planned[n] - next_positions[n]) for n in hardware) <= 1e-12


def test_a_mission_joining_mid_run_numbers_its_models_above_its_predecessors() -> None:
    from uvms_mission.mission_core import MissionError

    built = load_and_build(SCENARIO)
    plan = MissionSupervisor(built.scenario, built=built)
    plan.join_at(40, {})
    # A predecessor that ran ticks 0..40 changed the model at most 41 times: revision 42 at most.
    assert plan.revision == 43 and plan.active_chain().revision == 43
    assert {s.revision for s in plan.samples([41 * STEP])} == {43}
    changed = MissionSupervisor(built.scenario, built=load_and_build(SCENARIO))
    changed.update = dataclasses.replace(changed.update, revision=1)  # as after one change of model
    with pytest.raises(MissionError, match="only a fresh mission joins"):
        changed.join_at(50, {})


def test_a_mission_joining_mid_run_holds_the_vehicle_where_it_is_measured() -> None:
    """A predecessor left the vehicle stationary 0.4 m from where the scenario starts it (after a mobile
    episode of 7.1.2b-hybrid): the joining mission holds it there, it does not send it back."""
    built = load_and_build(str(SCENARIOS / "7.1.2b-hybrid.yaml"))
    plan = MissionSupervisor(built.scenario, built=built)
    assert "q_v1" in plan.primary  # stationary: the vehicle is imposed
    start = dict(zip(plan.variables, plan.scene.positions.tolist()))
    k = 1166
    measured = {name: TrajectorySample(start[name] + (0.4 if name == "q_v1" else 0.0))
                for name in ("q_v1", "q_v2", "q_v3")}
    plan.join_at(k, measured)
    for tick in (k, k + 1, k + 500):
        (sample,) = plan.samples([tick * STEP])
        imposed = dict(zip(sample.names, sample.positions))
        assert imposed["q_v1"] == pytest.approx(start["q_v1"] + 0.4, abs=1e-12)
        assert imposed["q_v2"] == pytest.approx(start["q_v2"], abs=1e-12)
