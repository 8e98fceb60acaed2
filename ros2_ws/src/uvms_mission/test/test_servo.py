"""The twist servo: twists as task-chain rates, shaped rates, timeout, refusals, and a closed chain servoed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms_core.scenario import load_scenario, resolve_scenario_file
from uvms_mission.mission_core import MissionSupervisor
from uvms_mission.mission_run import MissionStepper
from uvms_mission.servo import ServoError, ServoLimits, ServoStep, TwistServo, twist_rates
from uvms_mission.trajectories import TrajectorySample

SCENARIOS = resolve_scenario_file("package://uvms_core/scenarios")
PLANAR_ROWS = (2, 3, 4)


def _mission(name: str = "7.1.1.yaml") -> MissionSupervisor:
    return MissionSupervisor(load_scenario(SCENARIOS / name))


def test_a_twist_at_the_end_effector_becomes_the_task_chain_rates() -> None:
    """§7.1.1's task chain is x, y and the heading of the end effector: a turn about the end effector's
    own origin moves no coordinate but the heading (the ω × p term of the screw about the origin)."""
    scene = _mission().scene
    np.testing.assert_allclose(twist_rates(scene, "t", (0.1, -0.2, 0.0), (0.0, 0.0, 0.0), PLANAR_ROWS),
                               [0.1, -0.2, 0.0], atol=1e-12)
    np.testing.assert_allclose(twist_rates(scene, "t", (0.0, 0.0, 0.0), (0.0, 0.0, 0.3), PLANAR_ROWS),
                               [0.0, 0.0, 0.3], atol=1e-12)
    with pytest.raises(ServoError, match=r"the twist moves \['linear.z'\]"):
        twist_rates(scene, "t", (0.0, 0.0, 0.1), (0.0, 0.0, 0.0), PLANAR_ROWS)


def test_the_shaped_rate_ramps_at_the_acceleration_limit_and_stops_after_the_timeout() -> None:
    servo = TwistServo(ServoLimits(timeout=0.2, max_velocity=0.5, max_acceleration=2.0), 0.01)
    servo.command(1.0, 1.0, {"q_t1": 0.1})
    state, t, rates = TrajectorySample(0.0, 0.0), 1.0, []
    while servo.active and t < 3.0:
        generators = servo.generators(t, {"q_t1": state}, 32.0)
        if not generators:
            break
        step = generators["q_t1"].at(t + 0.01)
        state, t = TrajectorySample(step.position, step.velocity), round(t + 0.01, 9)
        rates.append(step.velocity)
    assert rates[0] == pytest.approx(0.02) and max(rates) == pytest.approx(0.1)   # 2 m/s² × 10 ms per tick
    assert not servo.active and state.velocity == pytest.approx(0.0, abs=1e-12)
    assert t == pytest.approx(1.0 + 0.2 + 0.06, abs=0.011)   # the timeout, then 50 ms of braking
    # At 0.1 m/s for 0.2 s less half the 50-ms ramp, plus half the 50-ms stop: 0.1 × 0.2 = 0.02 m.
    assert state.position == pytest.approx(0.02, abs=2e-3)


def test_a_servo_step_stops_on_its_own_when_no_tick_follows() -> None:
    step = ServoStep(0.0, 1.0, 0.1, 0.12, 0.01, 2.0, 10.0)
    assert step.at(0.01).velocity == pytest.approx(0.12) and step.at(0.01).position == pytest.approx(1.0011)
    assert step.at(0.07).velocity == pytest.approx(0.0) and step.at(5.0).position == step.at(0.08).position
    assert step.at(5.0).position == pytest.approx(1.0011 + 0.12 * 0.06 / 2)


@pytest.mark.parametrize("stamp, rates, reason", [
    (0.5, {"q_t1": 0.1}, "0.5 s before the mission's t = 1 s"),
    (1.5, {"q_t1": 0.1}, "0.5 s after the mission's t = 1 s"),
    (1.0, {"q_t1": 0.6}, "above max_velocity 0.5"),
])
def test_stale_future_and_fast_commands_are_refused(stamp: float, rates: dict, reason: str) -> None:
    servo = TwistServo(ServoLimits(), 0.01)
    with pytest.raises(ServoError, match=reason):
        servo.command(1.0, stamp, rates)
    assert not servo.active


def test_the_mission_refuses_a_bad_frame_a_non_finite_twist_and_a_held_task() -> None:
    mission = _mission()
    with pytest.raises(ServoError, match="frame_id 'camera' is not world or a link of the robot description"):
        mission.servo_command(1.0, None, "camera", (0.1, 0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(ServoError, match="finite"):
        mission.servo_command(1.0, None, "world", (math.nan, 0.0, 0.0), (0.0, 0.0, 0.0))
    mission.hold(1.0)
    with pytest.raises(ServoError, match="the task is held"):
        mission.servo_command(1.0, None, "world", (0.1, 0.0, 0.0), (0.0, 0.0, 0.0))


def test_a_servoed_object_held_by_two_arms_moves_along_the_twist_and_the_grasps_stay_closed() -> None:
    """§7.2.1 (one vehicle, two arms holding the piece): 0.05 m/s along world x for 2 s from 26 s, while
    the scenario's task rests in x and y; the piece moves 0.1 m within 2 %, and both grasps' circuits,
    closed through the arms, stay within 1e-3 of their imposed values."""
    stepper = MissionStepper(load_scenario(SCENARIOS / "7.2.1.yaml"))
    column = {v: k for k, v in enumerate(stepper.variables)}
    t, k, x = 0.0, 0, {}
    grasp_errors = []
    while t < 29.0:
        if 26.0 - 1e-9 <= t <= 28.0 + 1e-9:
            stepper.supervisor.servo_command(t, t, "world", (0.05, 0.0, 0.0), (0.0, 0.0, 0.0))
        stepper.tick(t)
        k += 1
        t = round(k * stepper.dt, 9)
        x[t] = stepper.positions()[column["q_t1"]]
        if t >= 26.0:
            for grasp in ("r1", "r2"):
                actual = stepper.scene.closure_coordinates(grasp)
                imposed = stepper.positions()[stepper.scene.chain_slice(grasp)]
                grasp_errors.append(float(np.abs(actual - imposed).max()))
    moved = x[28.0] - x[26.0]
    assert moved == pytest.approx(0.05 * 2.0, rel=0.02)
    assert max(grasp_errors) <= 1e-3
    assert not stepper.supervisor.servo.active and x[29.0] == pytest.approx(x[28.6], abs=1e-12)   # held


def test_a_twist_in_a_link_frame_is_turned_into_world_axes() -> None:
    """0.1 m/s along the x axis of §7.1.1's first arm link is 0.1 m/s along that axis in the world."""
    mission = _mission()
    axis = mission.scene.link_pose("m1:1")[:2, 0]
    mission.servo_command(0.0, None, "m1_link_1", (0.1, 0.0, 0.0), (0.0, 0.0, 0.0))
    target = mission.servo.target
    np.testing.assert_allclose([target["q_t1"], target["q_t2"], target["q_t3"]], [*(0.1 * axis), 0.0], atol=1e-12)
    assert abs(axis[1]) > 0.1                                     # the link is turned: a real rotation
