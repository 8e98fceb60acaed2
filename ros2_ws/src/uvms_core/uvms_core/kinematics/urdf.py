"""Serial arms loaded from URDF through Pinocchio.

The screws are read in the reference configuration (Pinocchio's neutral configuration) from
Pinocchio's WORLD-frame joint Jacobian, whose columns are spatial twists at the world origin
in Pinocchio's ``[v; ω]`` order; they are reordered to the thesis ``[ω; v]`` (Eq. 3.19) and
expressed in the chosen base frame with Eq. A.12.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import ChainDefinitionError
from .screws import inverse_transform, transform_screws
from .subchains import ChainRole, SubChain, serial_from_screws


def frame_id(model, name: str) -> int:
    """Id of the frame called ``name``, preferring a BODY frame when a fixed joint shares the name."""
    ids = [i for i, f in enumerate(model.frames) if f.name == name]
    if not ids:
        raise ChainDefinitionError(f"frame {name!r} not found")
    bodies = [i for i in ids if model.frames[i].type == pin.FrameType.BODY]
    return (bodies or ids)[0]


def serial_from_urdf(path: str | Path, tip_frame: str, base_frame: str | None = None,
                     role: ChainRole = ChainRole.ARM) -> SubChain:
    """Serial chain from the URDF joints between ``base_frame`` (default: the root) and ``tip_frame``.

    Only 1-DOF joints (nv = 1: revolute, prismatic, or continuous revolute with nq = 2 whose
    variable here is the angle) may lie on the path; joints off the path (e.g. gripper fingers)
    are ignored.  Variable names are the URDF joint names; limits
    are read from the URDF.  The end-effector pose is ``tip_frame`` in ``base_frame``.
    """
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    pin.updateFramePlacements(model, data)
    tip = frame_id(model, tip_frame)
    base_joint = 0
    base_pose = np.eye(4)
    if base_frame is not None:
        fb = frame_id(model, base_frame)
        base_joint = model.frames[fb].parentJoint
        base_pose = data.oMf[fb].homogeneous
    path_joints = []
    j = model.frames[tip].parentJoint
    while j != base_joint:
        if j == 0:
            raise ChainDefinitionError(f"{base_frame!r} is not an ancestor of {tip_frame!r}")
        path_joints.append(j)
        j = model.parents[j]
    path_joints.reverse()
    jac = pin.getFrameJacobian(model, data, tip, pin.WORLD)
    screws, names, kinds, limits, links = [], [], [], [], []
    for j in path_joints:
        jm = model.joints[j]
        if jm.nv != 1 or jm.nq not in (1, 2):
            raise ChainDefinitionError(f"joint {model.names[j]!r} ({jm.shortname()}) is not a 1-DOF joint")
        col = jac[:, jm.idx_v]
        screws.append(np.concatenate([col[3:], col[:3]]))
        kinds.append("revolute" if np.linalg.norm(col[3:]) > 0.5 else "prismatic")
        names.append(model.names[j])
        limits.append((float(model.lowerPositionLimit[jm.idx_q]), float(model.upperPositionLimit[jm.idx_q]))
                      if jm.nq == 1 else (-np.inf, np.inf))
        links.append(data.oMi[j].homogeneous)
    if not path_joints:
        raise ChainDefinitionError(f"no joints between {base_frame!r} and {tip_frame!r}")
    to_base = inverse_transform(base_pose)
    local_screws = transform_screws(to_base, np.array(screws))
    links[-1] = data.oMf[tip].homogeneous
    local_links = to_base[None] @ np.array(links)
    return serial_from_screws(local_screws, local_links[-1], local_links, names, kinds, limits, role,
                              f"URDF {Path(path).name}: {base_frame or 'root'} -> {tip_frame}")
