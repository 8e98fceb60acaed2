"""Bridge parameters: the examples load; a wrong frame, a missing joint, a typo are refused with file, line, key."""

from __future__ import annotations

from pathlib import Path

import pytest

from uvms_bridge.config import BridgeConfigError, HardwareChain, hardware_chains, load_bridge_config
from uvms_core.scenario import load_scenario, resolve_scenario_file
from uvms_core.scene_builder import build_scene

PACKAGE = Path(__file__).resolve().parents[1]  # ros2_ws/src/uvms_bridge
BLUEROV2 = PACKAGE / "config" / "bluerov2_5fn_arm.yaml"


@pytest.fixture(scope="module")
def bluerov2_chains() -> list[HardwareChain]:
    built = build_scene(load_scenario(PACKAGE / "scenarios" / "bluerov2_5fn_arm.yaml"))
    return hardware_chains(built.scenario, built.positions())


def edited(tmp_path: Path, old: str, new: str, source: Path = BLUEROV2) -> tuple[Path, int]:
    """A copy of ``source`` with the line containing ``old`` replaced (``new`` empty: removed); its 1-based line."""
    lines = source.read_text(encoding="utf-8").splitlines()
    (index,) = [i for i, line in enumerate(lines) if old in line]
    if new:
        lines[index] = lines[index].replace(old, new)
    else:
        del lines[index]
    path = tmp_path / "params.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path, index + 1


def test_bluerov2_example_maps_the_scenario(bluerov2_chains: list[HardwareChain]) -> None:
    config = load_bridge_config([BLUEROV2], bluerov2_chains)
    (vehicle,) = config.vehicles
    (arm,) = config.arms
    assert vehicle.variables == ("q_v1", "q_v2", "q_v3", "q_v4", "q_v5", "q_v6") and vehicle.spatial
    assert (vehicle.world, vehicle.body, vehicle.world_frame_id, vehicle.body_frame_id) == \
        ("enu", "flu", "map", "base_link")
    assert (vehicle.setpoint, vehicle.setpoint_topic, vehicle.odometry_topic) == \
        ("raw", "/mavros/setpoint_raw/local", "/mavros/local_position/odom")
    assert (vehicle.pose_topic, vehicle.twist_topic) == ("", "")     # raw: no separate pose and twist
    assert [j.joint for j in arm.joints] == ["axis_e", "axis_d", "axis_c", "axis_b", "axis_a"]
    assert [j.variable for j in arm.joints] == ["q_m1", "q_m2", "q_m3", "q_m4", None]
    assert arm.joints[-1].fixed == 0.0
    assert config.variables == [*vehicle.variables, "q_m1", "q_m2", "q_m3", "q_m4"]
    assert vehicle.initial[3] == pytest.approx(0.3)    # the scenario's initial heading


def test_default_parameters_map_the_default_scenario() -> None:
    built = build_scene(load_scenario(resolve_scenario_file("package://uvms_core/scenarios/7.1.1.yaml")))
    config = load_bridge_config([PACKAGE / "config" / "bridge.yaml"],
                                hardware_chains(built.scenario, built.positions()))
    assert not config.vehicles[0].spatial and config.vehicles[0].planar_z == -2.0
    assert config.arms[0].forward_topic == "" and config.arms[0].trajectory_topic == "/arm_controller/joint_trajectory"


@pytest.mark.parametrize(("old", "new", "key", "reason"), [
    ("world: enu               # MAVROS", "world: nwu               # MAVROS", "vehicles.v1.world",
     "'nwu' is not a world frame convention (use one of: enu, ned)"),
    ("body: flu                # ...", "body: fru                # ...", "vehicles.v1.body",
     "'fru' is not a body frame convention (use one of: flu, frd)"),
    ("world_frame_id: map", "world_frame_id: /map", "vehicles.v1.world_frame_id", "'/map' is not a valid frame name"),
    ("body_frame_id: base_link", "body_frame_id: map", "vehicles.v1.body_frame_id",
     "is the world frame 'map' too"),
    ("setpoint: raw", "setpoint: both", "vehicles.v1.setpoint", "'both' is not a setpoint mode"),
    ("setpoint_topic: /mavros/setpoint_raw/local", "pose_topic: /mavros/setpoint_position/local",
     "vehicles.v1.pose_topic", "applies to setpoint: separate only"),
    ("world: enu               # MAVROS", "world: ned               # MAVROS", "vehicles.v1.world",
     "setpoint: raw needs world: enu and body: flu"),
    ("angle_unit: deg", "angle_unit: grad", "vehicles.v1.angle_unit", "'grad' is not an angle unit"),
    ("axis_d: {variable: q_m2, unit: rad,", "axis_d: {variable: q_m2, unit: deg,", None, None),  # fine: degrees
    ("axis_c: {variable: q_m3, unit: rad,", "axis_c: {variable: q_m3, unit: mm,", "arms.m1.joints.axis_c.unit",
     "'mm' does not fit q_m3, a revolute joint (use one of: rad, deg)"),
    ("axis_b: {variable: q_m4, unit: rad, sign: 1.0", "axis_b: {variable: q_m4, unit: rad, sign: 2.0",
     "arms.m1.joints.axis_b.sign", "must be 1 or -1, got 2.0"),
    ("axis_b: {variable: q_m4", "axis_b: {variable: q_m3", "arms.m1.joints.axis_b.variable",
     "q_m3 is mapped to 'axis_c' already"),
    ("feedback_timeout: 0.1 ", "feedback_timeout: -0.1 ", "vehicles.v1.feedback_timeout", "must be positive"),
    ("odometry_topic: /mavros/local_position/odom", "odometry_topic: mavros odom", "vehicles.v1.odometry_topic",
     "'mavros odom' is not a valid ROS topic name"),
    ("feedback_reliability: best_effort", "feedback_reliability: sometimes", "qos.feedback_reliability",
     "'sometimes' is not a reliability"),
    ("feedback_timeout: 0.1 ", "feedback_timeot: 0.1 ", "vehicles.v1.feedback_timeot", "unknown parameter"),
])
def test_a_wrong_value_names_file_line_key_and_reason(tmp_path: Path, bluerov2_chains: list[HardwareChain],
                                                      old: str, new: str, key: str | None, reason: str | None) -> None:
    path, line = edited(tmp_path, old, new)
    if key is None:
        load_bridge_config([path], bluerov2_chains)
        return
    with pytest.raises(BridgeConfigError) as caught:
        load_bridge_config([path], bluerov2_chains)
    error = caught.value
    assert (error.file, error.line, error.key) == (str(path), line, key)
    assert reason in error.reason
    assert str(error).startswith(f"{path}:{line}: {key}: ")


def test_a_scenario_joint_missing_from_the_map_is_refused(tmp_path: Path, bluerov2_chains: list[HardwareChain]) -> None:
    path, _ = edited(tmp_path, "axis_b: {variable: q_m4", "")
    with pytest.raises(BridgeConfigError) as caught:
        load_bridge_config([path], bluerov2_chains)
    assert caught.value.key == "arms.m1.joints"
    assert "controller joint 'axis_b' of arms.m1.joint_names has no entry arms.m1.joints.axis_b" in caught.value.reason
    joints_line = BLUEROV2.read_text().splitlines().index("        joints:") + 1
    assert (caught.value.file, caught.value.line) == (str(path), joints_line)

    path, _ = edited(tmp_path, "[axis_e, axis_d, axis_c, axis_b, axis_a]", "[axis_e, axis_d, axis_c, axis_a]", path)
    with pytest.raises(BridgeConfigError, match=r"scenario variable\(s\) \['q_m4'\] of arm chain m1 have no "
                                                r"controller joint"):
        load_bridge_config([path], bluerov2_chains)


def test_an_unmapped_or_unknown_chain_is_refused(tmp_path: Path, bluerov2_chains: list[HardwareChain]) -> None:
    path, line = edited(tmp_path, "      m1:                        # scenario chain m1",
                        "      m2:                        # scenario chain m1")
    with pytest.raises(BridgeConfigError) as caught:
        load_bridge_config([path], bluerov2_chains)
    assert (caught.value.key, caught.value.line) == ("arms.m2", line)
    assert "'m2' is not an arm chain of the scenario (those are: ['m1'])" in caught.value.reason
    with pytest.raises(BridgeConfigError, match=r"hardware chain v1 \(vehicle_spatial, .*\) of the scenario is not "
                                                r"mapped: add vehicles.v1"):
        load_bridge_config([], bluerov2_chains)


def test_later_files_and_overrides_win_and_are_located(tmp_path: Path, bluerov2_chains: list[HardwareChain]) -> None:
    override = tmp_path / "override.yaml"
    override.write_text("uvms_bridge:\n  ros__parameters:\n    vehicles:\n      v1:\n        world: down\n")
    with pytest.raises(BridgeConfigError) as caught:
        load_bridge_config([BLUEROV2, override], bluerov2_chains)
    assert (caught.value.file, caught.value.line, caught.value.key) == (str(override), 5, "vehicles.v1.world")
    override.write_text("/**:\n  ros__parameters:\n    vehicles:\n      v1:\n        world_frame_id: odom\n"
                        "        planar_z: 1.0\n")
    with pytest.raises(BridgeConfigError) as caught:    # a spatial vehicle has no planar_z
        load_bridge_config([BLUEROV2, override], bluerov2_chains)
    assert (caught.value.file, caught.value.line, caught.value.key) == (str(override), 6, "vehicles.v1.planar_z")
    override.write_text("/**:\n  ros__parameters:\n    vehicles:\n      v1:\n        world_frame_id: odom\n")
    config = load_bridge_config([BLUEROV2, override], bluerov2_chains)
    assert config.vehicles[0].world_frame_id == "odom"


def test_yaml_tags_are_never_evaluated(tmp_path: Path, bluerov2_chains: list[HardwareChain]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("uvms_bridge:\n  ros__parameters:\n    scenario: !!python/object/apply:os.system ['true']\n")
    with pytest.raises(BridgeConfigError, match="not valid YAML"):
        load_bridge_config([bad], bluerov2_chains)
