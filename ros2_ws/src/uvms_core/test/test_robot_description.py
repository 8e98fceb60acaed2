"""The generated URDF moves like the scene: pinocchio's forward kinematics of it against the scene's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio
import pytest

from uvms_core.robot_description import robot_description
from uvms_core.scenario import load_scenario, resolve_scenario_file
from uvms_core.scene_builder import BuiltScene, build_scene

SCENARIOS = sorted(resolve_scenario_file("package://uvms_core/scenarios").glob("*.yaml"))


def configuration(model: pinocchio.Model, values: dict[str, float]) -> np.ndarray:
    """Pinocchio's q for joint values by URDF joint name (a continuous joint is (cos, sin))."""
    q = pinocchio.neutral(model)
    for joint_id in range(1, model.njoints):
        value, start = values[model.names[joint_id]], model.joints[joint_id].idx_q
        if model.joints[joint_id].nq == 2:
            q[start:start + 2] = [np.cos(value), np.sin(value)]
        else:
            q[start] = value
    return q


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_every_link_frame_of_the_urdf_is_where_the_scene_puts_it(path: Path) -> None:
    built: BuiltScene = build_scene(load_scenario(path))
    model = pinocchio.buildModelFromXML(robot_description(built))
    data = model.createData()
    hardware = [c for c in built.scenario.chains if not c.virtual]
    assert sorted(model.names[1:]) == sorted(v for c in hardware for v in c.spec.variables)
    rng = np.random.default_rng(7)
    start = built.positions()
    for _ in range(3):
        values = {v: start[v] + rng.uniform(-0.5, 0.5) for c in hardware for v in c.spec.variables}
        built.scene.set_positions({built.scene_name[v]: q for v, q in {**start, **values}.items()})
        pinocchio.framesForwardKinematics(model, data, configuration(model, values))
        for chain in hardware:
            for k in range(1, built.scene.chain(chain.name).dof + 1):
                placement = data.oMf[model.getFrameId(f"{chain.name}_link_{k}")].homogeneous
                np.testing.assert_allclose(placement, built.scene.link_pose(f"{chain.name}:{k}"), atol=1e-9,
                                           err_msg=f"{chain.name}:{k}")


def test_limits_of_the_scenario_bound_the_urdf_joints() -> None:
    built = build_scene(load_scenario(resolve_scenario_file("package://uvms_core/scenarios/3d-panda-limits.yaml")))
    model = pinocchio.buildModelFromXML(robot_description(built))
    arm = next(c for c in built.scenario.chains if c.name == "m1")    # the Panda, limits from its URDF
    assert all(np.isfinite([j.lower, j.upper]).all() for j in built.scene.chain("m1").joints)
    for variable, joint in zip(arm.spec.variables, built.scene.chain(arm.name).joints):
        index = model.joints[model.getJointId(variable)].idx_q
        assert model.lowerPositionLimit[index] == pytest.approx(joint.lower)
        assert model.upperPositionLimit[index] == pytest.approx(joint.upper)
