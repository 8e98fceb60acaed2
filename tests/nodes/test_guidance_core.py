"""Guidance's tick without DDS: a solve, and the safe hold on bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from uvms_msgs.msg import GuidanceStatus

from support.ros_env import REPO
from uvms_guidance import guidance_core
from uvms_guidance.guidance_core import ChainConfig, GuidanceCore, GuidanceInputError
from uvms_guidance.lockstep import ReferenceBuffer
from uvms_mission.mission_core import MissionPlan
from uvms_mission.scene_builder import load_and_build

SCENARIO = str(REPO / "config" / "scenarios" / "7.1.1.yaml")
STEP = 10_000_000


@pytest.fixture
def setup() -> tuple[GuidanceCore, MissionPlan, ReferenceBuffer]:
    plan = MissionPlan(load_and_build(SCENARIO))
    built = load_and_build(SCENARIO)
    core = GuidanceCore(built.scene, built.variables, built.scene_name, "euler")
    chain = plan.active_chain()
    core.configure(ChainConfig.from_columns(chain.revision, chain.variable_names, chain.primary_mask,
                                            chain.weights, chain.clik_gains))
    buffer = ReferenceBuffer()
    for sample in plan.samples_for_tick(0):
        buffer.add(sample.stamp_ns, sample.names, sample.positions, sample.velocities)
    return core, plan, buffer


def _actual(core: GuidanceCore) -> tuple[list[str], list[float]]:
    names = ["q_v1", "q_v2", "q_v3", "q_m1", "q_m2", "q_m3"]
    positions = dict(zip(core.variables, core.scene.positions.tolist()))
    return names, [positions[n] for n in names]


def test_flags_are_the_message_constants() -> None:
    assert (guidance_core.FLAG_DAMPED, guidance_core.FLAG_RANK_DEFICIENT, guidance_core.FLAG_HOLD,
            guidance_core.FLAG_STALE_INPUT, guidance_core.FLAG_NONFINITE_INPUT) == (
        GuidanceStatus.FLAG_DAMPED, GuidanceStatus.FLAG_RANK_DEFICIENT, GuidanceStatus.FLAG_HOLD,
        GuidanceStatus.FLAG_STALE_INPUT, GuidanceStatus.FLAG_NONFINITE_INPUT)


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


def test_mission_plan_publishes_the_partition_and_samples() -> None:
    plan = MissionPlan(load_and_build(SCENARIO))
    chain = plan.active_chain()
    assert chain.revision == 1 and chain.screw_system_dimension == 3 and chain.circuit_count == 1
    assert chain.subchain_of_variable[:3] == ["v1"] * 3 and chain.active_subchains == ["v1", "m1", "t"]
    assert [n for n, p in zip(chain.variable_names, chain.primary_mask) if p] == plan.primary
    assert len(chain.circuit_matrix) == len(chain.variable_names)
    assert [s.stamp_ns for s in plan.samples_for_tick(0)] == [0, STEP]
    assert [s.stamp_ns for s in plan.samples_for_tick(5)] == [6 * STEP]
    assert plan.samples_for_tick(plan.ticks) == []
