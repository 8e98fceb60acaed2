"""Message arrays are bounded by the scene (uvms_core.messages.oversized, scenario.limits.variable_bound)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from uvms_core.messages import JOINT_STATE_ARRAYS, oversized, oversized_active_chain
from uvms_core.scenario import load_scenario
from uvms_core.scenario.limits import variable_bound

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def test_the_variable_bound_counts_the_chains_a_run_may_add() -> None:
    assert variable_bound(load_scenario(SCENARIOS / "7.1.1.yaml").spec) == 9
    obstacle = load_scenario(SCENARIOS / "7.1.1-obstacle.yaml")
    assert variable_bound(obstacle.spec) == len(obstacle.variables()) + 3   # its obstacle chain (planar: 3)
    join = load_scenario(SCENARIOS / "7.3.1-join.yaml")
    assert variable_bound(join.spec) == len(join.variables()) + sum(len(j.grasp.variables) for j in join.spec.joins)


def test_an_array_longer_than_the_scene_is_named_without_reading_it() -> None:
    fine = SimpleNamespace(name=["a"] * 9, position=[0.0] * 9, velocity=[], effort=[])
    assert oversized(fine, JOINT_STATE_ARRAYS, 9) == ""
    huge = SimpleNamespace(name=["a"] * 1_000_000, position=[0.0] * 9, velocity=[], effort=[0.0] * 10)
    assert oversized(huge, JOINT_STATE_ARRAYS, 9) == ("name has 1000000, effort has 10 entries, more than 9 "
                                                      "(the scene's variables)")


def test_active_chain_arrays_hold_one_entry_per_variable_and_circuits_one_row_each() -> None:
    fields = dict.fromkeys(("variable_names", "subchain_of_variable", "subchain_names", "active_subchains",
                            "primary_mask", "weights", "clik_gains", "initial_weights", "added_chain_names",
                            "added_chain_kinds", "added_chain_bases", "added_chain_ends", "added_chain_mounts"),
                           [0] * 9)
    chain = SimpleNamespace(**fields, circuit_matrix=[0] * 81)
    assert oversized_active_chain(chain, 9) == ""
    chain.added_chain_mounts = [0] * 10
    assert "added_chain_mounts has 10 entries, more than 9" in oversized_active_chain(chain, 9)
    chain.added_chain_mounts, chain.circuit_matrix = [0] * 9, [0] * 82
    assert "circuit_matrix has 82 entries, more than 81" in oversized_active_chain(chain, 9)
