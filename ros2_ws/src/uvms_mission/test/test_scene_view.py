"""The scene a 3D view draws: geometry of the built scenes, frames from the streams, refused input."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_core.scenario import load_scenario, resolve_scenario_file
from uvms_core.scene_builder import BuiltScene, build_scene
from uvms_core.scene_geometry import VEHICLE_HALF_HEIGHT, VEHICLE_HALF_WIDTH, VEHICLE_TAIL, scene_geometry
from uvms_mission.scene_view import SceneView

STEP_NS = 10_000_000
# §7.1.1: the end effector of Listing 2's arm configuration, closed by the task chain (scenario comment)
START_711 = np.array([3.935576, 3.682089])


def built(name: str) -> BuiltScene:
    return build_scene(load_scenario(resolve_scenario_file(f"package://uvms_core/scenarios/{name}.yaml")))


def hardware(scene: BuiltScene) -> tuple[list[str], list[float]]:
    """The scenario's hardware joints at the initial configuration, as the sim would send them."""
    positions = scene.positions()
    names = [v for c in scene.scenario.chains if not c.virtual for v in c.spec.variables]
    return names, [positions[name] for name in names]


def test_711_geometry_puts_the_task_frame_on_the_arm_end_and_the_box_on_the_vehicle() -> None:
    scene = built("7.1.1")
    geometry = scene_geometry(scene)
    (arm,), (vehicle,) = geometry.arms, geometry.vehicles
    assert arm.points.shape == (4, 3)                           # base + three link frames
    np.testing.assert_allclose(arm.points[0], [2.65, 0.0, 0.0], atol=1e-12)   # the mount on the vehicle
    np.testing.assert_allclose(arm.points[-1][:2], START_711, atol=1e-6)
    np.testing.assert_allclose(geometry.task_position[:2], START_711, atol=1e-6)
    np.testing.assert_allclose(vehicle.size, [2.65 + VEHICLE_TAIL, 2 * VEHICLE_HALF_WIDTH, 2 * VEHICLE_HALF_HEIGHT])
    np.testing.assert_allclose(vehicle.outline()[[0, 2]], [[-VEHICLE_TAIL, -VEHICLE_HALF_WIDTH, 0.0],
                                                            [2.65, VEHICLE_HALF_WIDTH, 0.0]], atol=1e-12)


def test_frames_come_once_per_period_of_stamps_and_not_for_a_tick_sent_again() -> None:
    scene = built("7.1.1")
    view = SceneView(scene, period_ns=10 * STEP_NS)
    names, positions = hardware(scene)
    due = [k for k in range(31) if view.take_joint_states(k * STEP_NS, names, positions)[0] is not None]
    assert due == [0, 10, 20, 30]
    assert view.take_joint_states(30 * STEP_NS, names, positions)[0] is None   # the same tick again


def test_the_end_effector_follows_the_measured_joints_and_the_target_the_desired_task() -> None:
    scene = built("7.1.1")
    view = SceneView(scene, period_ns=STEP_NS)
    names, positions = hardware(scene)
    start = scene.positions()
    moved = list(positions)
    moved[names.index("q_m1")] += 0.1                             # the arm's first joint turned by 0.1 rad
    assert view.take_desired(0, ["q_t1", "q_t2", "q_t3"], [start["q_t1"] + 0.5, start["q_t2"], start["q_t3"]]) == []
    frame, refused = view.take_joint_states(STEP_NS, names, moved)
    assert refused == [] and frame is not None
    base = np.array([2.65, 0.0])
    turned = base + np.array([[np.cos(0.1), -np.sin(0.1)], [np.sin(0.1), np.cos(0.1)]]) @ (START_711 - base)
    np.testing.assert_allclose(frame.geometry.arms[0].points[-1][:2], turned, atol=1e-6)
    np.testing.assert_allclose(frame.geometry.task_position[:2], turned, atol=1e-6)   # closed on the arm end
    np.testing.assert_allclose(frame.target[:2, 3], START_711 + [0.5, 0.0], atol=1e-6)
    np.testing.assert_allclose(frame.path, [frame.target[:3, 3]])


def test_unknown_names_and_non_finite_values_are_refused_and_change_nothing() -> None:
    scene = built("7.1.1")
    view = SceneView(scene, period_ns=STEP_NS)
    names, positions = hardware(scene)
    assert view.take_desired(0, ["q_t1", "q_x"], [float("nan"), 1.0]) == ["q_t1", "q_x"]
    frame, refused = view.take_joint_states(STEP_NS, names + ["q_x"], [float("nan")] + positions[1:] + [1.0])
    assert refused == [names[0], "q_x"]
    assert frame is not None and frame.target is None              # no desired value was taken
    np.testing.assert_allclose(frame.geometry.arms[0].points[-1][:2], START_711, atol=1e-6)


def test_721_grasps_are_closed_on_both_arm_ends_and_the_object_is_where_the_task_puts_it() -> None:
    scene = built("7.2.1")
    view = SceneView(scene, period_ns=STEP_NS)
    names, positions = hardware(scene)
    start = scene.positions()
    frame, _ = view.take_joint_states(0, names, positions)
    assert frame is not None
    ends = sorted(tuple(np.round(a.points[-1], 9)) for a in frame.geometry.arms)
    grasps = sorted(tuple(np.round(g, 9)) for g in frame.geometry.grasps)
    np.testing.assert_allclose(grasps, ends, atol=1e-6)
    shifted = [start["q_t1"] + 0.2, start["q_t2"], start["q_t3"]]
    assert view.take_desired(STEP_NS, ["q_t1", "q_t2", "q_t3"], shifted) == []   # the piece's pose, imposed
    frame, _ = view.take_joint_states(STEP_NS, names, positions)
    assert frame.geometry.task_position[0] == pytest.approx(start["q_t1"])       # stamped t_1: not before it
    frame, _ = view.take_joint_states(2 * STEP_NS, names, positions)
    assert frame.geometry.task_position[0] == pytest.approx(start["q_t1"] + 0.2)


def test_obstacles_are_drawn_where_the_environment_moved_them() -> None:
    scene = built("7.1.1-obstacle")
    view = SceneView(scene, period_ns=STEP_NS)
    (obstacle,) = scene.scenario.spec.obstacles
    view.moved_obstacles[obstacle.name] = [1.0, 2.0, 0.0]
    frame, _ = view.take_joint_states(0, *hardware(scene))
    (drawn,) = frame.geometry.obstacles
    np.testing.assert_allclose(drawn.centre, [1.0, 2.0, 0.0])
    assert drawn.safe_distance == obstacle.safe_distance


def test_a_period_that_is_not_positive_is_refused() -> None:
    with pytest.raises(ValueError, match="positive"):
        SceneView(built("7.1.1"), period_ns=0)


def test_a_frame_takes_only_the_references_stamped_before_it() -> None:
    scene = built("7.1.1")
    view = SceneView(scene, period_ns=STEP_NS)
    names, positions = hardware(scene)
    start = scene.positions()
    for k in range(3):   # samples of steps 0, 1, 2, the target moving 0.1 m per step
        view.take_desired(k * STEP_NS, ["q_t1", "q_t2", "q_t3"], [start["q_t1"] + 0.1 * k, start["q_t2"],
                                                                  start["q_t3"]])
    frame, _ = view.take_joint_states(2 * STEP_NS, names, positions)
    np.testing.assert_allclose(frame.target[:2, 3], START_711 + [0.1, 0.0], atol=1e-6)   # step 1's, not step 2's
    frame, _ = view.take_joint_states(3 * STEP_NS, names, positions)
    np.testing.assert_allclose(frame.target[:2, 3], START_711 + [0.2, 0.0], atol=1e-6)
    np.testing.assert_allclose(frame.path[:, 0], START_711[0] + np.array([0.1, 0.2]), atol=1e-6)
