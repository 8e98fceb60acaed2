"""Forward kinematics of a spatial scenario written independently of the code under test.

Vehicles, task, piece and grasp chains are poses ``Trans(x, y, z) Rz(yaw) Ry(pitch) Rx(roll)``
from their six variables (Pinocchio's ``rpyToMatrix(roll, pitch, yaw)``); mounts the same
from their six numbers; arms are Pinocchio models of their URDF (tip frame in base frame by
``framesForwardKinematics``), not the screw-displacement tree of ``uvms_core.kinematics``.
Only the URDF file lookup (``resolve_urdf_path``) is shared with the suite.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from uvms_core.scenario import WORLD, Mount, ResolvedChain, Scenario, UrdfParams
from uvms_core.scene_builder import resolve_urdf_path
from uvms_mission.mission_run import MissionHistory

POSE_CHAINS = ("vehicle_spatial", "task", "grasp")


def rpy_pose(x: float, y: float, z: float, yaw: float, pitch: float, roll: float) -> np.ndarray:
    """4×4 pose ``Trans(x, y, z) Rz(yaw) Ry(pitch) Rx(roll)`` (m, rad)."""
    out = np.eye(4)
    out[:3, :3] = pin.rpy.rpyToMatrix(roll, pitch, yaw)
    out[:3, 3] = (x, y, z)
    return out


def mount_pose(mount: Mount) -> np.ndarray:
    """4×4 pose of a chain's mount on its base link."""
    return rpy_pose(mount.x, mount.y, mount.z, mount.yaw, mount.pitch, mount.roll)


def pose_error(desired: np.ndarray, actual: np.ndarray) -> tuple[float, float]:
    """(‖p_d − p_a‖ in m, rotation angle ‖log(R_d R_aᵀ)‖ in rad) by Pinocchio's log map."""
    return (float(np.linalg.norm(desired[:3, 3] - actual[:3, 3])),
            float(np.linalg.norm(pin.log3(desired[:3, :3] @ actual[:3, :3].T))))


class ArmModel:
    """A URDF arm between two of its links: tip pose, joint limits and screw-matrix singular values."""

    def __init__(self, chain: ResolvedChain, scenario_file: str) -> None:
        params = chain.params
        assert isinstance(params, UrdfParams)
        self.model = pin.buildModelFromUrdf(str(resolve_urdf_path(params.file, scenario_file)))
        self.data = self.model.createData()
        self.base = self.model.getFrameId(params.base_link)
        self.tip = self.model.getFrameId(params.tip_link)
        joints, j = [], self.model.frames[self.tip].parentJoint
        while j != self.model.frames[self.base].parentJoint:
            joints.append(j)
            j = self.model.parents[j]
        self.joints = joints[::-1]                       # base to tip, one per scenario variable
        assert len(self.joints) == len(chain.spec.variables)
        self.q_index = [self.model.joints[j].idx_q for j in self.joints]
        self.v_index = [self.model.joints[j].idx_v for j in self.joints]

    @property
    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        """URDF (lower, upper) position limits of the path joints (rad)."""
        return self.model.lowerPositionLimit[self.q_index], self.model.upperPositionLimit[self.q_index]

    def _configuration(self, q: np.ndarray) -> np.ndarray:
        full = pin.neutral(self.model)
        full[self.q_index] = q
        return full

    def pose(self, q: np.ndarray) -> np.ndarray:
        """Tip frame in the base frame at arm joints ``q``."""
        pin.framesForwardKinematics(self.model, self.data, self._configuration(q))
        return (self.data.oMf[self.base].inverse() * self.data.oMf[self.tip]).homogeneous

    def singular_values(self, q: np.ndarray) -> np.ndarray:
        """Singular values of the arm's 6×n Jacobian in the tip frame (the screw matrix at the
        end effector, rows [v; ω] instead of [ω; v]), descending."""
        full = self._configuration(q)
        jac = pin.computeFrameJacobian(self.model, self.data, full, self.tip, pin.LOCAL)
        return np.linalg.svd(jac[:, self.v_index], compute_uv=False)


@dataclass
class SceneFK:
    """World poses of every chain end of a spatial scenario, from its variables."""

    scenario: Scenario

    def __post_init__(self) -> None:
        self.chains = {c.name: c for c in self.scenario.chains}
        self.arms = {c.name: ArmModel(c, self.scenario.file) for c in self.scenario.chains if c.type == "urdf"}

    def end_poses(self, q: dict[str, float]) -> dict[str, np.ndarray]:
        """World pose of the end link of every chain (chains in composition order, bases ends of
        earlier chains or the world)."""
        out: dict[str, np.ndarray] = {}
        for c in self.scenario.chains:
            assert c.spec.base == WORLD or c.spec.base in out, "bases on intermediate links are not used here"
            base = np.eye(4) if c.spec.base == WORLD else out[c.spec.base]
            values = np.array([q[v] for v in c.spec.variables])
            local = self.arms[c.name].pose(values) if c.name in self.arms else rpy_pose(*values)
            assert c.type in POSE_CHAINS or c.name in self.arms
            out[c.name] = base @ mount_pose(c.spec.mount) @ local
        return out

    def closure_errors(self, q: dict[str, float]) -> dict[str, tuple[float, float]]:
        """(position m, rotation rad) error of every closing chain: its end pose (task or piece ×
        grasp) against the end effector it closes on."""
        poses = self.end_poses(q)
        return {c.name: pose_error(poses[c.name], poses[c.spec.end])
                for c in self.scenario.chains if c.spec.end is not None}

    def worst_errors(self, history: MissionHistory) -> tuple[float, float]:
        """Largest position and rotation closure errors over every tick of a run."""
        worst_m = worst_rad = 0.0
        for row in history.q:
            errors = self.closure_errors(dict(zip(history.variables, row)))
            worst_m = max([worst_m, *(e[0] for e in errors.values())])
            worst_rad = max([worst_rad, *(e[1] for e in errors.values())])
        return worst_m, worst_rad
