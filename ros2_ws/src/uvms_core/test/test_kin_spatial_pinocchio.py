"""Spatial scenes: URDF arms on a 6-DOF vehicle chain against Pinocchio (FK and end-effector Jacobian).

Frames: our screws are "screws at the origin" in the scene (world) frame, ordered [ω; v]:
v is the velocity of the body point at the world origin.  Pinocchio's WORLD Jacobian is the
same twist ordered [v; ω]; its LOCAL_WORLD_ALIGNED Jacobian has v replaced by the velocity of
the end-effector origin p, i.e. v + ω × p.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from uvms_core.kinematics import Scene, homogeneous, serial_from_urdf, vehicle_6dof  # noqa: E402
from uvms_core.kinematics.screws import rot_x, rot_z  # noqa: E402
from uvms_core.kinematics.urdf import frame_id  # noqa: E402

ROBOTS = Path(sys.prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages" / \
    "cmeel.prefix" / "share" / "example-robot-data" / "robots"
ARMS = [("ur_description/urdf/ur5_robot.urdf", "tool0"),
        ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
        ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector")]
MOUNT = homogeneous(rot_x(np.pi) @ rot_z(0.3), (0.8, -0.2, -0.35))  # arm hanging under the bow


def pinocchio_uvms(urdf: Path):
    """Vehicle as PX PY PZ RZ RY RX (x, y, z, ψ, θ, φ — SNAME ZYX, Eq. 3.6) with the URDF arm appended."""
    veh = pin.Model()
    parent = 0
    for name, joint in [("x", pin.JointModelPX()), ("y", pin.JointModelPY()), ("z", pin.JointModelPZ()),
                        ("psi", pin.JointModelRZ()), ("theta", pin.JointModelRY()), ("phi", pin.JointModelRX())]:
        parent = veh.addJoint(parent, joint, pin.SE3.Identity(), name)
    frame = veh.addFrame(pin.Frame("hull", parent, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    arm = pin.buildModelFromUrdf(str(urdf))
    return pin.appendModel(veh, arm, frame, pin.SE3(MOUNT))


def arm_files():
    found = [(ROBOTS / f, tip) for f, tip in ARMS if (ROBOTS / f).exists()]
    if len(found) < 2:
        pytest.skip("example-robot-data URDFs not found")
    return found


@pytest.mark.parametrize("index", [0, 1, 2])
def test_fk_and_jacobian_match_pinocchio(index):
    files = arm_files()
    if index >= len(files):
        pytest.skip("URDF not available")
    urdf, tip = files[index]
    arm_chain = serial_from_urdf(urdf, tip)
    scene = Scene("spatial")
    scene.add_chain("v", vehicle_6dof())
    scene.add_chain("m", arm_chain, base="v", mount=MOUNT)
    model = pinocchio_uvms(urdf)
    data = model.createData()
    fid = frame_id(model, tip)
    arm_joint_ids = [model.getJointId(n) for n in arm_chain.names]
    cols = [0, 1, 2, 3, 4, 5] + [model.joints[j].idx_v for j in arm_joint_ids]
    rng = np.random.default_rng(index)
    for _ in range(5):
        qv = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-1.2, 1.2, 3)])
        qm = rng.uniform(-1.5, 1.5, arm_chain.dof)
        scene.set_positions(np.concatenate([qv, qm]))
        q = pin.neutral(model)
        q[:6] = qv
        for j, value in zip(arm_joint_ids, qm):
            jm = model.joints[j]
            if jm.nq == 1:
                q[jm.idx_q] = value
            else:  # continuous joint: Pinocchio stores (cos, sin)
                q[jm.idx_q: jm.idx_q + 2] = np.cos(value), np.sin(value)
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(scene.link_pose("m"), data.oMf[fid].homogeneous, atol=1e-9)
        ours = scene.screws().T  # [ω; v] screws at the world origin, one column per variable
        j_world = pin.computeFrameJacobian(model, data, q, fid, pin.WORLD)[:, cols]
        np.testing.assert_allclose(np.vstack([ours[3:], ours[:3]]), j_world, atol=1e-9)
        p = data.oMf[fid].translation
        v_point = ours[3:] + np.cross(ours[:3].T, p).T  # velocity of the EE origin: v + ω × p
        j_lwa = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:, cols]
        np.testing.assert_allclose(np.vstack([v_point, ours[:3]]), j_lwa, atol=1e-9)
