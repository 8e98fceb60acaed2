"""The operating-state model: guards with hysteresis, faults, composition, revision, reconfiguration."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms_core.scenario import load_scenario, parse_scenario, resolve_scenario_file
from uvms_mission.operating_states import (
    ChainChange,
    Hysteresis,
    OperatingStateError,
    OperatingStateMachine,
    count_switches,
)
from uvms_mission.trajectories import Const, LinearPoly
from variants import elbow_guard_variant

SCENARIOS = resolve_scenario_file("package://uvms_core/scenarios")  # the installed uvms_core scenarios
LIBRARY = [resolve_scenario_file("package://uvms_core/chains")]

# 7.1.2b-hybrid with a q_m2 lock at 5 s as well: a singularity guard and a fault on one system.
LOCK_AND_SINGULARITY = f"""
extends: {SCENARIOS / "7.1.2b-hybrid.yaml"}
systems:
  uvms1:
    states:
      joint_fault:
        primary: []
        weights: {{q_v1: 10.0, q_v2: 1000.0}}
events:
  - name: q_m2_near_singularity
    system: uvms1
    state: mobile
    enter: {{variable: q_m2, below: 0.1}}
    leave: {{variable: q_m2, above: 0.71}}
    ramp: {{variable: q_m2, target: 0.78, duration: 1.0}}
faults:
  - {{at: 5.0, lock: q_m3, system: uvms1, state: joint_fault}}
"""


def _signals(**values: float) -> dict[str, float]:
    base = {"q_m1": -0.17, "q_m2": 2.09, "q_m3": -0.35}
    base.update(values)
    return base


@pytest.fixture()
def hybrid() -> OperatingStateMachine:
    return OperatingStateMachine(load_scenario(SCENARIOS / "7.1.2b-hybrid.yaml"))


def test_hysteresis_band_holds_the_guard() -> None:
    guard = Hysteresis(enter=0.1, leave=0.71, enter_below=True)
    assert not guard.next(False, 0.2) and guard.next(False, 0.09)
    assert guard.next(True, 0.5) and guard.next(True, 0.71) and not guard.next(True, 0.72)
    rising = Hysteresis(enter=2.0, leave=1.5, enter_below=False)
    assert rising.next(False, 2.1) and rising.next(True, 1.6) and not rising.next(True, 1.4)


def test_hysteresis_refuses_an_empty_band_and_bad_signals() -> None:
    with pytest.raises(OperatingStateError, match="hysteresis"):
        Hysteresis(enter=0.5, leave=0.4, enter_below=True)
    with pytest.raises(OperatingStateError, match="finite"):
        Hysteresis(0.1, 0.7, True).next(False, math.nan)


def test_signal_oscillating_around_a_threshold_switches_once_per_band_crossing() -> None:
    """A noisy signal around the entry threshold: one switch in, none back, however often it crosses."""
    rng = np.random.default_rng(6)
    t = np.arange(0.0, 20.0, 0.01)
    noisy = 0.1 + 0.05 * np.sin(2 * np.pi * 3.0 * t) + 0.02 * rng.standard_normal(t.size)
    assert np.count_nonzero(np.diff(np.sign(noisy - 0.1))) > 100  # crosses the threshold very often
    guard = Hysteresis(enter=0.1, leave=0.71, enter_below=True)
    assert count_switches(guard, noisy) == 1
    # A signal sweeping the whole band switches once per crossing of the band: 5 periods from 0.4
    # rising give 5 entries (below 0.1) and 4 exits (above 0.71; the last rise stops at 0.4).
    sweep = 0.4 + 0.5 * np.sin(2 * np.pi * 0.25 * t)
    assert count_switches(guard, sweep) == 9
    # Without a band (leave just above enter) the same noisy signal chatters.
    assert count_switches(Hysteresis(0.1, 0.1 + 1e-9, True), noisy) > 100


def test_event_enters_with_ramp_and_leaves_with_revision(hybrid: OperatingStateMachine) -> None:
    assert hybrid.revision == 0 and hybrid.current.states["uvms1"].state == "stationary"
    assert hybrid.current.primary == ("q_v1", "q_v2", "q_v3", "q_t1", "q_t2", "q_t3")
    quiet = hybrid.update(6.99, _signals(q_m2=0.12))
    assert not quiet.changed and quiet.revision == 0
    entered = hybrid.update(7.0, _signals(q_m2=0.09))
    assert entered.changed and entered.revision == 1
    assert entered.switched_systems == ("uvms1",)
    state = entered.states["uvms1"]
    assert (state.state, state.since) == ("mobile", 7.0) and "q_m2" in state.reason
    assert entered.primary == ("q_v3", "q_m2", "q_t1", "q_t2", "q_t3")
    assert entered.became_primary == ("q_m2",) and entered.became_secondary == ("q_v1", "q_v2")
    assert entered.weights == {"q_v1": 100.0, "q_v2": 100.0}
    ramp = entered.generators["q_m2"]
    assert isinstance(ramp, LinearPoly)
    assert ramp.at(7.0).position == pytest.approx(0.09) and ramp.at(8.0).position == pytest.approx(0.78)
    inside = hybrid.update(7.5, _signals(q_m2=0.6))          # inside the band: no change
    assert not inside.changed and inside.revision == 1
    left = hybrid.update(7.75, _signals(q_m2=0.72))
    assert left.changed and left.revision == 2 and left.states["uvms1"].state == "stationary"
    assert left.became_primary == ("q_v1", "q_v2") and left.became_secondary == ("q_m2",)
    assert left.generators == {} and left.weights == {}


def test_scheduled_fault_locks_at_the_value_then(hybrid: OperatingStateMachine) -> None:
    machine = OperatingStateMachine(load_scenario(SCENARIOS / "7.1.3.yaml"))
    assert not machine.update(18.99, _signals(q_m2=1.9)).changed
    locked = machine.update(19.0, _signals(q_m2=1.8335))
    assert locked.states["uvms1"].state == "joint_fault" and "q_m2" in locked.states["uvms1"].reason
    lock = locked.generators["q_m2"]
    assert isinstance(lock, Const) and lock.at(25.0).position == pytest.approx(1.8335)
    assert locked.current["q_m2"].velocity == 0.0            # a locked joint is at rest
    assert set(locked.became_secondary) == {"q_v1", "q_v2", "q_v3"}
    assert not machine.update(25.0, _signals(q_m2=1.8335)).changed   # permanent, no re-lock


def test_plant_reported_fault_applies_at_the_next_tick(hybrid: OperatingStateMachine) -> None:
    machine = OperatingStateMachine(load_scenario(SCENARIOS / "7.1.3.yaml"))
    machine.report_fault(3.004, "q_m2", 2.0)
    update = machine.update(3.01, _signals(q_m2=2.0))
    assert update.changed and update.states["uvms1"].state == "joint_fault"
    assert update.generators["q_m2"].at(9.0).position == pytest.approx(2.0)
    with pytest.raises(OperatingStateError, match="not a joint"):
        machine.report_fault(4.0, "q_t1", 0.0)
    with pytest.raises(OperatingStateError, match="no operating state"):
        hybrid.report_fault(4.0, "q_m1", 0.0)                 # 7.1.2b has no fault state for it


def test_lock_and_singularity_compose_without_undoing_each_other() -> None:
    machine = OperatingStateMachine(parse_scenario(LOCK_AND_SINGULARITY, str(SCENARIOS / "x.yaml"), LIBRARY))
    locked = machine.update(5.0, _signals(q_m2=0.5, q_m3=-0.4))
    assert locked.states["uvms1"].state == "joint_fault"
    assert "q_m3" in locked.primary and "q_v1" not in locked.primary   # the held lock, vehicle secondary
    both = machine.update(6.0, _signals(q_m2=0.05, q_m3=-0.4))
    state = both.states["uvms1"]
    assert state.state == "joint_fault"                       # fault dominates the singularity event
    assert state.conditions == ("lock_q_m3", "q_m2_near_singularity")
    assert {"q_m2", "q_m3"} <= set(both.primary)             # lock kept, ramped q_m2 added
    assert both.became_primary == ("q_m2",) and "q_m3" not in both.generators
    assert both.revision == 2
    cleared = machine.update(7.0, _signals(q_m2=0.8, q_m3=-0.4))
    assert "q_m3" in cleared.primary and "q_m2" not in cleared.primary   # the event left, the lock stays
    assert cleared.states["uvms1"].state == "joint_fault" and cleared.revision == 3


def test_missing_signals_are_an_error(hybrid: OperatingStateMachine) -> None:
    with pytest.raises(OperatingStateError, match="q_m2"):
        hybrid.update(0.0, {"q_m1": 0.0})


def test_reconfiguration_requests_bump_the_revision(hybrid: OperatingStateMachine) -> None:
    change = ChainChange("add", "o1", "pillar near link 2", kind="obstacle", end="m1:2",
                         variables=("q_o1", "q_o2", "q_o3"))
    hybrid.add_chain(change)
    added = hybrid.update(1.0, _signals())
    assert added.changed and added.revision == 1 and added.chain_changes == (change,)
    assert not hybrid.update(1.01, _signals()).changed
    with pytest.raises(OperatingStateError, match="already exists"):
        hybrid.add_chain(change)
    hybrid.remove_chain("o1", "pillar passed")
    removed = hybrid.update(2.0, _signals())
    assert removed.revision == 2 and removed.chain_changes[0].action == "remove"
    with pytest.raises(OperatingStateError, match="not added"):
        hybrid.remove_chain("m1", "no")


def test_smooth_machine_enters_ahead_of_the_threshold_by_the_stop_it_needs() -> None:
    """anticipate: q_m2 = 0.18 falling at 1.5 rad/s needs T = 0.225 s to stop within 10 rad/s², which
    would end at 0.011; the stop is shortened to end half way to the protected 0 (T = 0.12 s, at 0.09),
    below the 0.1 threshold: the state is entered now, and q_m2's ramp starts with that stop. Without
    anticipate (the thesis) the same tick keeps the stationary state."""
    scenario = load_scenario(SCENARIOS / "7.1.2b-hybrid.yaml")
    thesis, smooth = OperatingStateMachine(scenario), OperatingStateMachine(scenario, anticipate=True)
    rates = {"q_m2": -1.5}
    assert not thesis.update(6.9, _signals(q_m2=0.18), rates).changed
    update = smooth.update(6.9, _signals(q_m2=0.18), rates)
    assert update.states["uvms1"].state == "mobile" and update.entered == ("q_m2",)
    ramp = update.generators["q_m2"]
    assert ramp.at(6.9).velocity == pytest.approx(-1.5)
    assert ramp.at(6.9 + 0.12).position == pytest.approx(0.09) and ramp.at(6.9 + 0.12).velocity == pytest.approx(0)
    assert ramp.at(7.9).position == pytest.approx(0.78)
    assert not smooth.update(7.0, _signals(q_m2=0.3), {"q_m2": 1.5}).changed  # rising: nothing to anticipate
    assert update.planned_crossings == ()


def test_a_ramp_that_reaches_the_protected_value_is_reported_at_the_switch() -> None:
    """A ramp target below the protected q_m2 = 0 plans a crossing: the update says so (abrupt and smooth)."""
    scenario = parse_scenario(elbow_guard_variant(target=-0.2, protect=0.0), str(SCENARIOS / "variant.yaml"),
                              LIBRARY)
    for anticipate in (False, True):
        update = OperatingStateMachine(scenario, anticipate).update(7.0, _signals(q_m2=0.09), {"q_m2": -1.0})
        (line,) = update.planned_crossings
        assert "q_m2_near_singularity" in line and "must stay above 0" in line


def test_protect_must_lie_beyond_the_entry_threshold() -> None:
    with pytest.raises(ValueError, match="protects a value 'above' a smaller one"):
        parse_scenario(elbow_guard_variant(protect=0.2), str(SCENARIOS / "variant.yaml"), LIBRARY)


def test_an_operator_request_keeps_a_state_until_released(hybrid: OperatingStateMachine) -> None:
    assert hybrid.state_request_problem("uvms1", "mobile") == ""
    hybrid.request_state(1.0, "uvms1", "mobile")
    kept = hybrid.update(1.0, _signals())
    assert kept.changed and kept.states["uvms1"].state == "mobile"
    assert kept.states["uvms1"].reason == "operator request: keep mobile"
    assert kept.became_secondary == ("q_v1", "q_v2") and kept.weights == {"q_v1": 100.0, "q_v2": 100.0}
    assert not hybrid.update(2.0, _signals()).changed
    hybrid.request_state(3.0, "uvms1", "")
    released = hybrid.update(3.0, _signals())
    assert released.changed and released.states["uvms1"].state == "stationary"
    assert released.became_primary == ("q_v1", "q_v2")


def test_a_guard_outranks_an_operator_request_and_refuses_it_while_it_holds(hybrid: OperatingStateMachine) -> None:
    hybrid.update(7.0, _signals(q_m2=0.09))                               # the singularity guard: mobile
    problem = hybrid.state_request_problem("uvms1", "stationary")
    assert problem.startswith("uvms1 is mobile because of q_m2_near_singularity (") and \
        problem.endswith("a guard outranks an operator request")
    assert hybrid.state_request_problem("uvms1", "mobile") == ""          # what the guard wants anyway
    hybrid.request_state(7.5, "uvms1", "stationary")                      # asked all the same: it waits
    assert hybrid.update(7.5, _signals(q_m2=0.6)).states["uvms1"].state == "mobile"
    cleared = hybrid.update(7.75, _signals(q_m2=0.72))
    assert cleared.states["uvms1"].state == "stationary"
    assert cleared.states["uvms1"].reason == "operator request: keep stationary"


def test_an_operator_request_names_a_system_and_a_state_of_the_scenario(hybrid: OperatingStateMachine) -> None:
    assert hybrid.state_request_problem("uvms9", "mobile") == \
        "'uvms9' is not a system of the scenario (systems: ['uvms1'])"
    assert hybrid.state_request_problem("uvms1", "docked") == \
        "'docked' is not a state of uvms1 (states: ['mobile', 'stationary'])"
    with pytest.raises(OperatingStateError, match="'docked' is not a state of uvms1"):
        hybrid.request_state(1.0, "uvms1", "docked")
