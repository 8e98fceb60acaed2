"""The outcome rule of a run that reached its end (uvms_core.outcome)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from uvms_core.outcome import (
    COMPLETE,
    COMPLETED_WITH_FAULTS,
    EXIT_COMPLETED_WITH_FAULTS,
    ErrorStatus,
    HoldEpisode,
    hold_episodes,
    holds_after_first_solve,
    judged,
    largest,
    run_faults,
)
from uvms_core.scenario import BoundsSpec, ScenarioError, load_scenario

DEFAULT_SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "7.1.1.yaml"


def test_the_largest_error_keeps_a_non_finite_value() -> None:
    assert largest([1e-6, 3e-6, 2e-6]) == 3e-6
    assert math.isnan(largest([]))
    assert largest([1e-6, math.inf, 2.0]) == math.inf
    assert math.isnan(largest([1e-6, math.nan, 2.0]))  # a NaN is never hidden by a later finite value


def test_a_clean_run_is_complete() -> None:
    assert run_faults(0, 0, 1e-5, 1e-5, 0.02, 0.01, []) == []
    assert judged([]) == (COMPLETE, 0)


def test_every_fault_is_named() -> None:
    faults = run_faults(3, 2, math.nan, 0.5, 0.02, 0.01, [ErrorStatus("uvms_sim", "reference rejected")])
    assert faults == ["3 ticks held (FLAG_HOLD)",
                      "2 ticks planned a reference that reaches a protected value (FLAG_GUARD_CROSSING)",
                      "max task error not measured is not within the scenario's bound 0.02",
                      "max closure residual 0.5 is not within the scenario's bound 0.01",
                      "1 ERROR statuses on /diagnostics from uvms_sim"]
    assert judged(faults) == (COMPLETED_WITH_FAULTS, EXIT_COMPLETED_WITH_FAULTS)
    assert run_faults(0, 0, math.inf, 0.0, 0.02, 0.01, []) == [
        "max task error inf is not within the scenario's bound 0.02"]


def test_held_ticks_group_into_episodes() -> None:
    ticks = [(0.0, False, ""), (0.01, True, "a"), (0.02, True, "b"), (0.03, False, ""), (0.04, True, "c")]
    assert hold_episodes(ticks) == [HoldEpisode(0.01, 0.02, 2, "a"), HoldEpisode(0.04, 0.04, 1, "c")]
    assert hold_episodes(ticks)[0].describe() == "t = 0.01-0.02 s (2 ticks): a"


def test_bounds_default_and_are_validated(tmp_path: Path) -> None:
    assert load_scenario(DEFAULT_SCENARIO).spec.bounds == BoundsSpec(task=0.02, closure=0.01)
    declared = tmp_path / "declared.yaml"
    declared.write_text(f"extends: {DEFAULT_SCENARIO}\nbounds: {{task: 0.001}}\n")
    assert load_scenario(declared).spec.bounds == BoundsSpec(task=0.001, closure=0.01)
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"extends: {DEFAULT_SCENARIO}\nbounds: {{task: -1.0}}\n")
    with pytest.raises(ScenarioError, match="bounds.task"):
        load_scenario(bad)


def test_realtime_holds_count_from_the_first_solved_tick() -> None:
    assert holds_after_first_solve([True, True, False, False, True, False, True]) == 2
    assert holds_after_first_solve([True, True]) == 2  # never solved: every hold counts
