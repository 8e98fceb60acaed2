"""Guidance's and the mission's tick scheduling without ROS (uvms_core.guidance_scheduler, lockstep.MissionSchedule)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from uvms_core.guidance_core import FLAG_HOLD, FLAG_INVALID_INPUT, FLAG_STALE_INPUT, GuidanceCore
from uvms_core.guidance_scheduler import ChainVerdict, GuidanceScheduler, ScheduledTick
from uvms_core.lockstep import MissionSchedule
from uvms_core.scenario import resolve_scenario_file
from uvms_core.scene_builder import load_and_build
from uvms_mission.mission_core import MissionSupervisor, tick_sample_stamps

SCENARIO = str(resolve_scenario_file("package://uvms_core/scenarios/7.1.1.yaml"))
STEP_NS = 10_000_000
STALE = 0.1  # s


@pytest.fixture()
def plan_and_schedule() -> tuple[MissionSupervisor, GuidanceScheduler]:
    """The mission's supervisor and guidance's scheduler of §7.1.1 on scenes of their own, at wall time 0."""
    built = load_and_build(SCENARIO)
    plan = MissionSupervisor(built.scenario, built=built)
    core = GuidanceCore.from_built(load_and_build(SCENARIO))
    return plan, GuidanceScheduler(core, 0.01, 3200, STALE, now=0.0)


def _joints(plan: MissionSupervisor) -> tuple[list[str], list[float]]:
    names = plan.scenario.hardware_variables()
    positions = dict(zip(plan.variables, plan.scene.positions.tolist()))
    return names, [positions[n] for n in names]


def _offer_samples(plan: MissionSupervisor, schedule: GuidanceScheduler, k: int, resend: bool = False) -> None:
    for sample in plan.samples(tick_sample_stamps(k, STEP_NS, "euler", resend)):
        assert schedule.offer_sample(sample.stamp_ns, sample.revision, sample.names, sample.positions,
                                     sample.velocities) == ""


def _ticks(actions: list) -> list[ScheduledTick]:
    return [a for a in actions if isinstance(a, ScheduledTick)]


def test_the_first_chain_is_adopted_as_it_arrives(plan_and_schedule) -> None:
    plan, schedule = plan_and_schedule
    assert schedule.offer_chain(plan.active_chain()) == [ChainVerdict(1, plan.scenario.spec.name)]
    assert schedule.core.config is not None and schedule.core.config.revision == 1


def test_a_lockstep_step_runs_once_all_its_inputs_are_in_and_once_only(plan_and_schedule) -> None:
    plan, schedule = plan_and_schedule
    names, positions = _joints(plan)
    schedule.offer_joint_states(0, names, positions, now=0.0)
    assert schedule.lockstep_tick(0.0) == []                 # no chain yet
    schedule.offer_chain(plan.active_chain())
    assert schedule.lockstep_tick(0.0) == []                 # no samples yet
    _offer_samples(plan, schedule, 0)
    ticks = _ticks(schedule.lockstep_tick(0.0))
    assert [t.k for t in ticks] == [0] and not ticks[0].outcome.held
    assert schedule.lockstep_tick(0.0) == []                 # answered: not again
    schedule.offer_joint_states(STEP_NS, names, ticks[0].outcome.positions[:len(names)], now=0.01)
    assert schedule.lockstep_tick(0.01) == []                # step 1's sample at t_2 is not in yet
    _offer_samples(plan, schedule, 1)
    assert [t.k for t in _ticks(schedule.lockstep_tick(0.01))] == [1]


def test_a_refused_sample_holds_its_step_at_once(plan_and_schedule) -> None:
    plan, schedule = plan_and_schedule
    schedule.offer_chain(plan.active_chain())
    schedule.offer_joint_states(0, *_joints(plan), now=0.0)
    sample = plan.samples([0])[0]
    refused = schedule.offer_sample(0, sample.revision, sample.names, [float("nan")] * len(sample.names),
                                    sample.velocities)
    assert "task reference stamped 0 s refused" in refused
    (tick,) = _ticks(schedule.lockstep_tick(0.0))
    assert tick.outcome.held and tick.outcome.flags == FLAG_HOLD | FLAG_INVALID_INPUT
    assert "was refused" in tick.outcome.message


def test_a_new_revision_waits_for_its_chain_and_is_adopted_at_its_boundary(plan_and_schedule) -> None:
    plan, schedule = plan_and_schedule
    first = plan.active_chain()
    schedule.offer_chain(first)
    schedule.offer_joint_states(0, *_joints(plan), now=0.0)
    for sample in plan.samples([0, STEP_NS]):                # samples of a revision 2 whose chain is not in
        schedule.offer_sample(sample.stamp_ns, 2, sample.names, sample.positions, sample.velocities)
    assert schedule.lockstep_tick(0.0) == []
    actions = schedule.offer_chain(replace(first, revision=2)) + schedule.lockstep_tick(0.0)
    assert [type(a) for a in actions] == [ChainVerdict, ScheduledTick]
    assert actions[0] == ChainVerdict(2, first.scenario_name) and schedule.core.config.revision == 2


def test_a_chain_of_other_variables_is_refused_and_every_step_holds_with_the_reason(plan_and_schedule) -> None:
    plan, schedule = plan_and_schedule
    chain = plan.active_chain()
    (verdict,) = schedule.offer_chain(replace(chain, variable_names=["x_other", *chain.variable_names[1:]]))
    assert verdict.problem.startswith("active chain revision 1 refused:")
    schedule.offer_joint_states(0, *_joints(plan), now=0.0)
    _offer_samples(plan, schedule, 0)
    (tick,) = _ticks(schedule.lockstep_tick(0.0))
    assert tick.outcome.held and tick.outcome.message == verdict.problem


def test_realtime_stale_joint_states_hold_once_per_episode(plan_and_schedule) -> None:
    plan, schedule = plan_and_schedule
    schedule.offer_chain(plan.active_chain())
    schedule.offer_joint_states(0, *_joints(plan), now=0.0)
    _offer_samples(plan, schedule, 0)
    assert [t.k for t in _ticks(schedule.realtime_tick(0.01))] == [0]
    assert schedule.staleness_check(0.05) == []              # 0.05 s old: fresh
    (hold,) = _ticks(schedule.staleness_check(0.2))          # 0.2 s old: stale
    assert hold.outcome.flags == FLAG_HOLD | FLAG_STALE_INPUT and "0.200 s old" in hold.outcome.message
    assert "older than stale_timeout" in hold.episode
    assert schedule.staleness_check(0.25) == []              # reported once until new joint states come
    assert _ticks(schedule.realtime_tick(0.3))[0].outcome.flags & FLAG_STALE_INPUT  # the timer still holds


def test_realtime_missing_samples_hold_after_stale_timeout(plan_and_schedule) -> None:
    plan, schedule = plan_and_schedule                       # the scheduler started at wall time 0
    schedule.offer_chain(plan.active_chain())
    schedule.offer_joint_states(0, *_joints(plan), now=0.05)
    assert schedule.realtime_tick(0.08) == []                # waits for the mission's samples
    (hold,) = _ticks(schedule.realtime_tick(0.12))           # 0.12 s since the start, joints 0.07 s old
    assert hold.outcome.flags == FLAG_HOLD | FLAG_STALE_INPUT
    assert "no task reference at t = 0 s" in hold.outcome.message


def test_the_mission_schedule_classifies_joint_state_stamps() -> None:
    schedule = MissionSchedule(STEP_NS, 100)
    assert schedule.on_joint_states(5 * STEP_NS + 1).action == "between"
    first = schedule.on_joint_states(3 * STEP_NS)
    assert (first.action, first.k, first.joining, first.skipped) == ("tick", 3, True, True)
    assert schedule.on_joint_states(3 * STEP_NS).action == "resend"
    assert schedule.on_joint_states(2 * STEP_NS).action == "behind"
    step = schedule.on_joint_states(4 * STEP_NS)
    assert (step.action, step.joining, step.skipped) == ("tick", False, False)
    assert schedule.on_joint_states(6 * STEP_NS).skipped
    assert schedule.on_joint_states(7 * STEP_NS, stopped=True).action == "ignored"
    assert schedule.on_joint_states(100 * STEP_NS).action == "ignored" and schedule.last_tick == 6
