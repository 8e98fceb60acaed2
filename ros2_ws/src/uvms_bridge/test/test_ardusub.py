"""ArduSub via MAVROS: the raw setpoint's fields, the submode each type mask selects, the pitch/roll warning."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from uvms_bridge.ardusub import (
    IGNORE_PZ,
    IGNORE_VZ,
    POSE_TYPE_MASK,
    RAW_TYPE_MASK,
    TWIST_TYPE_MASK,
    SubmodeLog,
    guided_submode,
    guided_target,
    heading,
    level_rotation,
)
from uvms_bridge.attitude import LEVEL_TOLERANCE, AttitudeWatch
from uvms_bridge.config import BridgeConfigError, HardwareChain, parse_bridge_config
from uvms_bridge.frames import rotation_from_euler
from uvms_bridge.mapping import BridgeMapping

SPATIAL = HardwareChain("v1", "vehicle_spatial", ("x", "y", "z", "yaw", "pitch", "roll"), (0.0,) * 6)
PLANAR = HardwareChain("v1", "vehicle_planar", ("x", "y", "yaw"), (0.0, 0.0, 0.0))
DEG = math.pi / 180.0


def raw_params(**overrides: object) -> dict[str, object]:
    params: dict[str, object] = {
        "vehicles.v1.world": "enu", "vehicles.v1.body": "flu",
        "vehicles.v1.world_frame_id": "map", "vehicles.v1.body_frame_id": "base_link",
        "vehicles.v1.setpoint_topic": "/mavros/setpoint_raw/local", "vehicles.v1.odometry_topic": "/odom",
    }
    params.update({f"vehicles.v1.{k}": v for k, v in overrides.items()})
    return params


def vehicle(chain: HardwareChain = SPATIAL, **overrides: object):
    return BridgeMapping(parse_bridge_config(raw_params(**overrides), [chain])).vehicles[0]


# --------------------------------------------------------------------------- the PositionTarget the bridge sends


def test_raw_setpoint_carries_position_velocity_yaw_and_yaw_rate_in_enu() -> None:
    raw = vehicle().raw_setpoint([1.0, 2.0, -3.0, 30 * DEG, 0.0, 0.0], [0.1, 0.2, -0.3, 0.05, 0.0, 0.0])
    assert (raw.frame_id, raw.coordinate_frame, raw.type_mask) == ("map", 1, 448)
    assert raw.type_mask == RAW_TYPE_MASK and guided_submode(raw.type_mask) == "posvel"
    assert raw.position == pytest.approx((1.0, 2.0, -3.0))   # ENU values: MAVROS converts to NED itself
    assert raw.velocity == pytest.approx((0.1, 0.2, -0.3))
    assert (raw.yaw, raw.yaw_rate) == pytest.approx((30 * DEG, 0.05))


def test_raw_setpoint_heading_ignores_pitch_and_follows_the_origin() -> None:
    """Pitched 0.3 rad at heading 0.4: yaw stays 0.4; an origin turned 90° adds 90° and turns the velocity."""
    raw = vehicle().raw_setpoint([0.0, 0.0, 0.0, 0.4, 0.3, 0.0], [0.0] * 6)
    assert raw.yaw == pytest.approx(0.4)
    turned = vehicle(**{"angle_unit": "deg", "origin.yaw": 90.0}).raw_setpoint([1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                                                                             [1.0, 0.0, 0.0, 0.2, 0.0, 0.0])
    assert turned.position == pytest.approx((0.0, 1.0, 0.0))
    assert turned.velocity == pytest.approx((0.0, 1.0, 0.0))
    assert (turned.yaw, turned.yaw_rate) == pytest.approx((math.pi / 2, 0.2))


def test_planar_raw_setpoint_commands_planar_z_and_no_vertical_velocity() -> None:
    raw = vehicle(PLANAR, planar_z=-2.0).raw_setpoint([1.0, 2.0, 0.5], [0.3, 0.4, 0.1])
    assert raw.position == pytest.approx((1.0, 2.0, -2.0))
    assert raw.velocity == pytest.approx((0.3, 0.4, 0.0))
    assert (raw.yaw, raw.yaw_rate) == pytest.approx((0.5, 0.1))
    assert guided_submode(raw.type_mask) == "posvel"   # full mask: no partial z bit that drops the position


def test_every_reference_is_one_raw_setpoint_and_no_pose_or_twist() -> None:
    mapping = BridgeMapping(parse_bridge_config(raw_params(), [SPATIAL]))
    commands = mapping.commands(list(SPATIAL.variables), [0.0] * 6, [0.0] * 6)
    assert len(commands.raws) == 1 and commands.poses == [] and commands.twists == []


@pytest.mark.parametrize(("key", "value", "reason"), [
    ("pose_topic", "/pose", "applies to setpoint: separate only"),
    ("twist_frame", "body", "applies to setpoint: separate only"),
    ("world", "ned", "setpoint: raw needs world: enu and body: flu"),
    ("body", "frd", "setpoint: raw needs world: enu and body: flu"),
    ("setpoint_topic", "", "must name a topic"),
])
def test_raw_mode_refuses_what_it_cannot_send(key: str, value: object, reason: str) -> None:
    with pytest.raises(BridgeConfigError, match=reason):
        parse_bridge_config(raw_params(**{key: value}), [SPATIAL])


def test_separate_mode_refuses_a_setpoint_topic_and_checks_its_twist_frame() -> None:
    with pytest.raises(BridgeConfigError, match="applies to setpoint: raw only"):
        parse_bridge_config(raw_params(setpoint="separate"), [SPATIAL])
    params = raw_params(setpoint="separate", twist_frame="local")
    del params["vehicles.v1.setpoint_topic"]
    with pytest.raises(BridgeConfigError, match="'local' is not a twist frame"):
        parse_bridge_config(params, [SPATIAL])


# --------------------------------------------------------------------------- ArduSub's reading of a target


def test_submode_of_each_mavros_setpoint() -> None:
    assert guided_submode(RAW_TYPE_MASK) == "posvel"
    assert guided_submode(POSE_TYPE_MASK) == "position"     # setpoint_position/local
    assert guided_submode(TWIST_TYPE_MASK) == "velocity"    # setpoint_velocity/cmd_vel
    assert guided_submode(0) is None                        # acceleration not ignored: no such guided submode
    # ArduSub ignores a whole vector when any of its bits is set: ignoring z drops the position
    assert guided_submode(RAW_TYPE_MASK | IGNORE_PZ) == "velocity"
    assert guided_submode(RAW_TYPE_MASK | IGNORE_PZ | IGNORE_VZ) is None


def test_guided_target_keeps_only_what_its_submode_uses() -> None:
    p, v = np.array([1.0, 2.0, 3.0]), np.array([0.1, 0.0, 0.0])
    posvel = guided_target(RAW_TYPE_MASK, p, v, 0.3, 0.1)
    assert posvel.submode == "posvel" and posvel.position.tolist() == p.tolist() and posvel.velocity is not None
    assert (posvel.yaw, posvel.yaw_rate) == (0.3, pytest.approx(0.1))
    pose = guided_target(POSE_TYPE_MASK, p, v, 0.3, 0.1)
    assert (pose.velocity, pose.yaw_rate, pose.yaw) == (None, None, 0.3)
    twist = guided_target(TWIST_TYPE_MASK, p, v, 0.3, 0.1)
    assert (twist.position, twist.yaw) == (None, None) and twist.yaw_rate == pytest.approx(0.1)


def test_submode_log_counts_switches_between_consecutive_targets() -> None:
    steady, fighting = SubmodeLog(), SubmodeLog()
    for _ in range(5):
        assert not steady.add(guided_submode(RAW_TYPE_MASK))
        fighting.add(guided_submode(POSE_TYPE_MASK))
        fighting.add(guided_submode(TWIST_TYPE_MASK))
    fighting.add(None)
    assert (steady.current, steady.switches, steady.counts["posvel"]) == ("posvel", 0, 5)
    assert (fighting.current, fighting.switches, fighting.dropped) == ("velocity", 9, 1)
    assert fighting.values()["switches"] == "9" and "9 switches" in fighting.summary()


def test_level_rotation_keeps_heading_and_zeroes_roll_and_pitch() -> None:
    tilted = rotation_from_euler(0.7, 0.2, -0.1)
    level = level_rotation(heading(tilted), "enu", "flu")
    assert np.allclose(level, rotation_from_euler(0.7, 0.0, 0.0))
    mixed = level_rotation(0.7, "enu", "frd")                # body z down in a z-up world
    assert heading(mixed) == pytest.approx(0.7) and mixed[2, 2] == pytest.approx(-1.0)


# --------------------------------------------------------------------------- pitch and roll the vehicle will not fly


def configs(initial: tuple[float, ...] = (0.0,) * 6, setpoint: str = "raw"):
    chain = HardwareChain("v1", "vehicle_spatial", ("x", "y", "z", "yaw", "pitch", "roll"), initial)
    extra = {"setpoint": "separate", "pose_topic": "/pose"} if setpoint == "separate" else {}
    params = raw_params(**extra)
    if setpoint == "separate":
        del params["vehicles.v1.setpoint_topic"]
    return parse_bridge_config(params, [chain]).vehicles


NAMES = ["x", "y", "z", "yaw", "pitch", "roll"]
PLANNED_PITCH = {"pitch": SimpleNamespace(generator="linear_poly"), "roll": SimpleNamespace(generator="const",
                                                                                            value=None)}


def test_planned_pitch_warns_exactly_once() -> None:
    watch = AttitudeWatch(configs())
    start = watch.at_start(PLANNED_PITCH)
    later = [w for k in range(100) for w in watch.check(NAMES, [0.0, 0.0, 0.0, 0.0, 0.002 * k, 0.0])]
    assert len(start) == 1 and later == []
    assert "pitch pitch planned by a linear_poly generator" in start[0] and "vehicle v1" in start[0]


def test_initial_pitch_or_roll_and_a_tilting_reference_warn_once() -> None:
    assert len(AttitudeWatch(configs((0.0, 0.0, 0.0, 0.0, 0.0, 0.2))).at_start({})) == 1
    watch = AttitudeWatch(configs())
    assert watch.at_start({"pitch": SimpleNamespace(generator="const", value=0.0)}) == []
    level = [0.0, 0.0, -2.0, 1.0, LEVEL_TOLERANCE / 2, 0.0]
    assert watch.check(NAMES, level) == []
    warned = [w for _ in range(3) for w in watch.check(NAMES, [0.0, 0.0, -2.0, 1.0, 0.0, -0.05])]
    assert len(warned) == 1 and "roll roll = -0.05 rad" in warned[0]


def test_separate_mode_and_planar_vehicles_are_not_watched() -> None:
    assert AttitudeWatch(configs((0.0, 0.0, 0.0, 0.0, 0.3, 0.0), "separate")).at_start(PLANNED_PITCH) == []
    planar = parse_bridge_config(raw_params(), [PLANAR]).vehicles
    assert AttitudeWatch(planar).check(["x", "y", "yaw"], [0.0, 0.0, 0.5]) == []
