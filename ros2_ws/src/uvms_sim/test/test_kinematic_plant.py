"""The kinematic plant follows references and rejects bad ones whole."""

from __future__ import annotations

import math

import pytest

from uvms_sim.kinematic_plant import FaultSchedule, KinematicPlant, PlantInputError


def test_follows_named_references_and_reports_velocity() -> None:
    plant = KinematicPlant(["q_v1", "q_m1"], [0.0, 1.0])
    report = plant.apply_reference(["q_m1"], [1.5], step=0.01)
    assert report.applied == ["q_m1"] and report.unknown == []
    assert plant.positions == [0.0, 1.5]
    assert plant.velocities == pytest.approx([0.0, 50.0])


def test_unknown_names_are_reported_not_applied() -> None:
    plant = KinematicPlant(["q_v1"], [0.0])
    report = plant.apply_reference(["q_v1", "q_x9"], [0.2, 3.0], step=0.1)
    assert report.unknown == ["q_x9"]
    assert plant.positions == [0.2]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_reference_is_rejected_and_plant_unchanged(bad: float) -> None:
    plant = KinematicPlant(["a", "b"], [0.1, 0.2])
    with pytest.raises(PlantInputError, match="not finite for \\['b'\\]"):
        plant.apply_reference(["a", "b"], [0.5, bad], step=0.01)
    assert plant.positions == [0.1, 0.2]


def test_length_mismatch_is_rejected() -> None:
    plant = KinematicPlant(["a"], [0.0])
    with pytest.raises(PlantInputError, match="1 names but 2 positions"):
        plant.apply_reference(["a"], [0.0, 1.0], step=0.01)


@pytest.mark.parametrize("step", [0.0, -0.01, math.nan])
def test_bad_step_is_rejected(step: float) -> None:
    plant = KinematicPlant(["a"], [0.0])
    with pytest.raises(PlantInputError, match="step must be a positive finite time"):
        plant.apply_reference(["a"], [1.0], step=step)


def test_bad_construction_names_the_parameter() -> None:
    with pytest.raises(PlantInputError, match="joint_names has 2 entries but initial_positions has 1"):
        KinematicPlant(["a", "b"], [0.0])
    with pytest.raises(PlantInputError, match="repeats \\['a'\\]"):
        KinematicPlant(["a", "a"], [0.0, 0.0])
    with pytest.raises(PlantInputError, match="initial_positions are not finite"):
        KinematicPlant(["a"], [math.nan])


def test_first_order_lag_follows_the_exact_discretisation() -> None:
    plant = KinematicPlant(["a", "b"], [0.0, 0.0], time_constants={"a": 0.1})
    plant.apply_reference(["a", "b"], [1.0, 1.0], 0.01)
    assert plant.positions[0] == pytest.approx(1.0 - math.exp(-0.1))
    assert plant.positions[1] == 1.0


def test_rate_limit_clips_and_is_reported() -> None:
    plant = KinematicPlant(["a", "b"], [0.0, 0.0], rate_limits={"a": 2.0})
    report = plant.apply_reference(["a", "b"], [1.0, -1.0], 0.01)
    assert plant.positions == [pytest.approx(0.02), -1.0]
    assert report.rate_limited == ["a"]
    assert plant.apply_reference(["a"], [0.03], 0.01).rate_limited == []


def test_locked_joint_stays_and_its_reference_is_reported() -> None:
    plant = KinematicPlant(["a", "b"], [0.5, 0.0])
    plant.lock("a")
    report = plant.apply_reference(["a", "b"], [1.0, 1.0], 0.01)
    assert plant.positions == [0.5, 1.0] and report.locked == ["a"] and plant.locked == ["a"]
    with pytest.raises(PlantInputError, match="no such joint"):
        plant.lock("zz")


def test_ignored_names_are_not_unknown() -> None:
    plant = KinematicPlant(["a"], [0.0], ignored=["q_t1"])
    assert plant.apply_reference(["a", "q_t1", "x"], [1.0, 2.0, 3.0], 0.01).unknown == ["x"]


def test_bad_actuator_parameters_are_refused() -> None:
    with pytest.raises(PlantInputError, match="does not have"):
        KinematicPlant(["a"], [0.0], time_constants={"b": 0.1})
    with pytest.raises(PlantInputError, match="positive"):
        KinematicPlant(["a"], [0.0], rate_limits={"a": 0.0})


def test_fault_schedule_fires_each_lock_once_at_its_time() -> None:
    schedule = FaultSchedule([(19.0, "q_m2"), (1.0, "q_m1")], ["q_m1", "q_m2"])
    assert schedule.due(0.99) == []
    assert schedule.due(1.0) == ["q_m1"]
    assert schedule.due(30.0) == ["q_m2"]
    assert schedule.due(31.0) == []
    with pytest.raises(PlantInputError, match="does not have"):
        FaultSchedule([(1.0, "q_x")], ["q_m1"])
