"""Scenario files build their scene, and the initial configuration closes every circuit."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from uvms_core.kinematics import DaviesSolver
from uvms_core.scenario import Mount, ScenarioError, load_scenario, resolve_scenario_file
from uvms_core.scene_builder import build_scene, mount_transform, resolve_urdf_path
from uvms_mission.task import Task

SCENARIO_DIR = resolve_scenario_file("package://uvms_core/scenarios")  # the installed uvms_core scenarios
SCENARIOS = sorted(SCENARIO_DIR.glob("*.yaml"))
LIBRARY = [resolve_scenario_file("package://uvms_core/chains")]
BAD_BUILDS = sorted((Path(__file__).parent / "bad_builds").glob("*.yaml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_scenario_builds_its_chain_and_task_and_closes(path: Path) -> None:
    built = build_scene(load_scenario(path))
    assert np.max(np.abs(built.scene.closure_errors())) < 1e-9
    primary, _ = built.scenario.partition(built.scenario.initial_states())
    task = Task(built.scenario.spec, built.positions(), primary)
    start = task.reference(0.0)
    for variable in primary:
        assert start[variable].position == pytest.approx(built.positions()[variable], abs=1e-9), variable
    solver = DaviesSolver(built.scene, built.scene_names(primary))
    assert solver.partition.secondary.sum() >= built.scene.order * built.scene.n_circuits
    assert built.variables == [v for chain in built.scenario.chains for v in chain.spec.variables]
    fixed = {v: q for c in built.scenario.chains if c.spec.initial for v, q in zip(c.spec.variables, c.spec.initial)}
    positions = built.positions()
    for variable, value in fixed.items():
        assert positions[variable] == pytest.approx(value, abs=1e-12), f"{variable} moved from its initial value"


def test_711_end_effector_starts_at_the_forward_kinematics_of_listing_2() -> None:
    built = build_scene(load_scenario(SCENARIO_DIR / "7.1.1.yaml"))
    q = built.positions()
    q1, q2, q3 = q["q_m1"], q["q_m2"], q["q_m3"]
    x = 2.65 + 2.0 * np.cos(q1) + 2.0 * np.cos(q1 + q2) + 2.15 * np.cos(q1 + q2 + q3)
    y = 2.0 * np.sin(q1) + 2.0 * np.sin(q1 + q2) + 2.15 * np.sin(q1 + q2 + q3)
    assert (q["q_t1"], q["q_t2"], q["q_t3"]) == pytest.approx((x, y, q1 + q2 + q3), abs=1e-12)
    assert (x, y) == pytest.approx((3.935576, 3.682089), abs=1e-6)  # Eq. 7.1 (3.935, 3.682)


def test_solved_arm_joints_reach_the_grasp_with_elbow_up() -> None:
    built = build_scene(load_scenario(SCENARIO_DIR / "7.2.1.yaml"))
    q = built.positions()
    for arm, y_m, grasp in (("m1", -1.0, (-0.326, -1.011)), ("m2", 1.0, (-0.326, 1.011))):
        a, b, c = (q[f"q_{arm}_{k}"] for k in (1, 2, 3))
        x = -6.3 + 2.65 + 2.0 * np.cos(a) + 2.0 * np.cos(a + b) + 2.15 * np.cos(a + b + c)
        y = y_m + 2.0 * np.sin(a) + 2.0 * np.sin(a + b) + 2.15 * np.sin(a + b + c)
        assert (x, y) == pytest.approx(grasp, abs=1e-9)
        assert b > 0.0
        assert all(-np.pi < angle <= np.pi for angle in (a, b, c))


@pytest.mark.parametrize("path", BAD_BUILDS, ids=lambda p: p.stem)
def test_scenario_that_cannot_be_built_gets_a_located_error(path: Path) -> None:
    key, reason = (re.match(r"# expect-\w+: ?(.*)", line).group(1)  # type: ignore[union-attr]
                   for line in path.read_text().splitlines()[:2])
    with pytest.raises(ScenarioError) as caught:
        build_scene(load_scenario(path, LIBRARY))
    assert f": {key}: " in str(caught.value)
    assert reason in str(caught.value)


def test_mount_is_translation_then_sname_rotation() -> None:
    mount = mount_transform(Mount(x=1.0, y=2.0, z=3.0, roll=0.1, pitch=0.2, yaw=0.3))
    cr, sr, cp, sp, cy, sy = np.cos(0.1), np.sin(0.1), np.cos(0.2), np.sin(0.2), np.cos(0.3), np.sin(0.3)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    np.testing.assert_allclose(mount[:3, :3], rz @ ry @ rx, atol=1e-15)
    np.testing.assert_allclose(mount[:3, 3], [1.0, 2.0, 3.0])


def test_package_urdf_paths_resolve_to_the_installed_robot_data() -> None:
    path = resolve_urdf_path("package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf", "x.yaml")
    assert path.is_file() and path.name == "ur5_robot.urdf"
    with pytest.raises(FileNotFoundError, match="no_such_package"):
        resolve_urdf_path("package://no_such_package/robot.urdf", "x.yaml")


def test_package_urdf_paths_resolve_without_a_ros_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    """A notebook without the ROS environment (no AMENT_PREFIX_PATH) still finds wheel data."""
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    path = resolve_urdf_path("package://example-robot-data/robots/panda_description/urdf/panda.urdf", "x.yaml")
    assert path.is_file() and path.name == "panda.urdf"


@pytest.mark.parametrize("arm, joints", [("ur5", 6), ("panda", 7)])
def test_urdf_library_arms_build_on_a_spatial_vehicle(arm: str, joints: int) -> None:
    from uvms_core.scenario import parse_scenario

    names = [f"q_m{k}" for k in range(1, joints + 1)]
    text = f"""
version: 1
name: spatial {arm}
screw_system: spatial
time: {{step: 0.01, duration: 1.0}}
chains:
  - {{name: v1, library: vehicle_6dof, variables: [x, y, z, yaw, pitch, roll], initial: [0, 0, 0, 0.1, 0.05, -0.02]}}
  - {{name: m1, library: {arm}, base: v1, mount: {{x: 0.8, z: -0.3, roll: 3.14159265}},
     variables: {names}, initial: {[0.3] * joints}}}
  - {{name: t, library: task_cartesian, end: m1, variables: [tx, ty, tz, tyaw, tpitch, troll]}}
systems:
  uvms1:
    vehicle: v1
    arms: [m1]
    states: {{stationary: {{primary: [x, y, z, yaw, pitch, roll]}}}}
    initial_state: stationary
primary: [tx, ty, tz, tyaw, tpitch, troll]
task: {{x: {{generator: const}}, y: {{generator: const}}, z: {{generator: const}}, yaw: {{generator: const}},
        pitch: {{generator: const}}, roll: {{generator: const}}, tx: {{generator: const}},
        ty: {{generator: const}}, tz: {{generator: const}}, tyaw: {{generator: const}},
        tpitch: {{generator: const}}, troll: {{generator: const}}}}
"""
    built = build_scene(parse_scenario(text, f"{arm}.yaml", LIBRARY))
    assert built.scene.dof == 6 + joints + 6
    assert np.max(np.abs(built.scene.closure_errors())) < 1e-9
    assert built.scene.network_matrix().shape == (6, 6 + joints + 6)
