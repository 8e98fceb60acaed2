"""Rigid-body model of the scenario's vehicles and arms in Pinocchio, and the variable maps.

One Pinocchio model holds every hardware chain of the scenario (virtual chains carry no mass):

- a vehicle chain is a root joint of the world: ``vehicle_spatial`` → ``JointModelFreeFlyer``
  (q = [x y z, quaternion], v = ν = [u v w p q r], the body-frame twist of Fossen's SNAME
  notation), ``vehicle_planar`` → ``JointModelPlanar`` (q = [x y cos ψ sin ψ], v = [u v r],
  body frame). Its body is the vehicle's rigid body: mass m, centre of gravity r_g,
  I_g = diag(I_x, I_y, I_z) (about r_g, body axes);
- an arm is a chain of 1-DOF joints fixed to its vehicle's body at the scenario mount
  (Eq. 4.18): a ``planar_serial`` arm gets revolute-z / prismatic-x joints at its link lengths,
  each link a slender rod (a modelling choice, :class:`~.parameters.ArmParameters`); a ``urdf``
  arm gets the URDF's joints between ``base_link`` and ``tip_link`` with the URDF's inertias and
  effort limits (read as :mod:`uvms_core.kinematics.urdf` reads them).

Gravity is off in the Pinocchio model: the arms are neutrally buoyant (a choice: weight and
buoyancy cancel at each link's centre of mass) and the vehicle's restoring forces are
:func:`~.hydrodynamics.restoring_wrench`. CRBA gives M_RB(q) and RNEA with v̇ = 0 gives
C_RB(q, v) v (Featherstone; Pinocchio ``crba`` / ``nonLinearEffects``).

Variable maps (:class:`UvmsModel`): the scenario's vehicle variables are the chain's
[x y z ψ θ φ] (``vehicle_6dof``: R = Rz(ψ) Ry(θ) Rx(φ), thesis Eq. 3.6) or [x y ψ]
(``vehicle_ppr``), with rates η̇; Pinocchio's are the pose and the body twist ν. Positions map
through the rotation matrix, rates through ν = J_v(η) η̇, i.e. ν₁ = ᵛR_I ṗ, ν₂ = J_o(φ, θ) η̇₂
(Eqs. 3.5–3.7), and back through Eqs. 3.8–3.9. Angles read back from a pose are unwrapped to
the branch nearest the previous value, so a yaw that passes ±π stays continuous.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from uvms_core.kinematics.screws import zyx_angles
from uvms_core.kinematics.urdf import frame_id
from uvms_core.kinematics.vehicle import body_rotation, eta_rate_from_body, euler_rate_matrix, vehicle_chain_rates
from uvms_core.scenario import PlanarSerialParams, UrdfParams
from uvms_core.scene_builder import BuiltScene, mount_transform, resolve_urdf_path
from uvms_sim.dynamics.parameters import PlantParameters
from uvms_sim.kinematic_plant import PlantInputError

ROD_RADIUS = 0.05
"""m, radius of the slender-rod links of planar arms (only their axial inertia m r²/2 uses it)."""


@dataclass
class VehicleBlock:
    """A vehicle chain in the model: its joint and where its q / v live."""

    chain: str
    variables: list[str]
    planar: bool
    joint: int
    q: slice
    v: slice


@dataclass
class ArmBlock:
    """An arm chain: its joints in order, their q / v indices, nq (1, or 2 for continuous joints),
    torque limits (N m or N), revolute flags and the tip frame."""

    chain: str
    variables: list[str]
    joints: list[int]
    q_index: list[int]
    v_index: list[int]
    nq: list[int]
    effort: np.ndarray
    revolute: np.ndarray
    tip_frame: int


@dataclass
class UvmsModel:
    """The Pinocchio model of a scenario's hardware and the scenario ↔ Pinocchio variable maps."""

    model: pin.Model
    vehicles: list[VehicleBlock]
    arms: list[ArmBlock]
    data: pin.Data = field(init=False)

    def __post_init__(self) -> None:
        self.data = self.model.createData()

    @property
    def variables(self) -> list[str]:
        """Scenario names of every hardware variable (vehicles, then arms, in scenario order)."""
        return [v for block in [*self.vehicles, *self.arms] for v in block.variables]

    # ------------------------------------------------------------------ scenario → Pinocchio

    def configuration(self, positions: dict[str, float]) -> np.ndarray:
        """Pinocchio q of scenario positions (m, rad)."""
        q = pin.neutral(self.model)
        for block in self.vehicles:
            values = np.array([positions[v] for v in block.variables])
            if block.planar:
                x, y, psi = values
                q[block.q] = [x, y, np.cos(psi), np.sin(psi)]
            else:
                x, y, z, psi, theta, phi = values
                pose = pin.SE3(body_rotation(phi, theta, psi).T, np.array([x, y, z]))
                q[block.q] = pin.SE3ToXYZQUAT(pose)
        for block in self.arms:
            for name, iq, nq in zip(block.variables, block.q_index, block.nq):
                q[iq:iq + nq] = positions[name] if nq == 1 else [np.cos(positions[name]), np.sin(positions[name])]
        return q

    def velocity(self, q: np.ndarray, rates: dict[str, float]) -> np.ndarray:
        """Pinocchio v at configuration ``q`` of scenario rates (η̇ of the vehicles, q̇ of the joints)."""
        v = np.zeros(self.model.nv)
        for block in self.vehicles:
            rate = np.array([rates[name] for name in block.variables])
            rotation = self._rotation(q, block)
            if block.planar:
                v[block.v] = [*(rotation[:2, :2].T @ rate[:2]), rate[2]]
            else:
                phi, theta, _ = zyx_angles(rotation)
                v[block.v] = [*(rotation.T @ rate[:3]), *(euler_rate_matrix(phi, theta) @ rate[[5, 4, 3]])]
        for block in self.arms:
            v[block.v_index] = [rates[name] for name in block.variables]
        return v

    # ------------------------------------------------------------------ Pinocchio → scenario

    def positions(self, q: np.ndarray, previous: dict[str, float]) -> dict[str, float]:
        """Scenario positions of ``q``; angles unwrapped to the branch nearest ``previous``."""
        out: dict[str, float] = {}
        for block in self.vehicles:
            rotation = self._rotation(q, block)
            if block.planar:
                values = [q[block.q][0], q[block.q][1], np.arctan2(rotation[1, 0], rotation[0, 0])]
                angles = [2]
            else:
                phi, theta, psi = zyx_angles(rotation)
                values = [*q[block.q][:3], psi, theta, phi]
                angles = [3, 4, 5]
            for k in angles:
                values[k] = _nearest(values[k], previous[block.variables[k]])
            out.update(zip(block.variables, map(float, values)))
        for block in self.arms:
            for name, iq, nq in zip(block.variables, block.q_index, block.nq):
                value = q[iq] if nq == 1 else _nearest(np.arctan2(q[iq + 1], q[iq]), previous[name])
                out[name] = float(value)
        return out

    def rates(self, q: np.ndarray, v: np.ndarray) -> dict[str, float]:
        """Scenario rates (η̇ of the vehicles, q̇ of the joints) of Pinocchio (q, v)."""
        out: dict[str, float] = {}
        for block in self.vehicles:
            rotation = self._rotation(q, block)
            nu = v[block.v]
            if block.planar:
                values = [*(rotation[:2, :2] @ nu[:2]), nu[2]]
            else:
                phi, theta, psi = zyx_angles(rotation)
                values = vehicle_chain_rates(eta_rate_from_body(np.array([0, 0, 0, phi, theta, psi]), nu))
            out.update(zip(block.variables, map(float, values)))
        for block in self.arms:
            out.update(zip(block.variables, map(float, v[block.v_index])))
        return out

    def _rotation(self, q: np.ndarray, block: VehicleBlock) -> np.ndarray:
        """^IR_v of a vehicle at ``q``."""
        if block.planar:
            c, s = q[block.q][2:]
            return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return pin.XYZQUATToSE3(q[block.q]).rotation

    def vehicle_pose(self, q: np.ndarray, block: VehicleBlock) -> tuple[np.ndarray, np.ndarray]:
        """(^IR_v, position of the body origin in the world) of a vehicle at ``q``."""
        position = np.array([*q[block.q][:2], 0.0]) if block.planar else q[block.q][:3]
        return self._rotation(q, block), position


def _nearest(angle: float, reference: float) -> float:
    """``angle`` + 2πk nearest to ``reference`` (rad)."""
    return float(angle + 2.0 * np.pi * np.round((reference - angle) / (2.0 * np.pi)))


def _rod_inertia(mass: float, length: float) -> pin.Inertia:
    """Slender rod along its local x from 0 to ``length``: centre at mid-link,
    I = diag(m r²/2, m l²/12, m l²/12) about it (r = ROD_RADIUS)."""
    return pin.Inertia(mass, np.array([length / 2.0, 0.0, 0.0]),
                       np.diag([mass * ROD_RADIUS ** 2 / 2.0, mass * length ** 2 / 12.0, mass * length ** 2 / 12.0]))


def _add_planar_arm(model: pin.Model, parent: int, mount: pin.SE3, name: str, params: PlanarSerialParams,
                    variables: list[str], plant: PlantParameters) -> ArmBlock:
    """Planar serial arm: joint k at x = l₁ + … + l_{k−1} (revolute about z, or prismatic along x,
    as :func:`~uvms_core.kinematics.subchains.planar_serial`), link k a rod of length l_k."""
    kinds = (params.joints or "R" * len(params.lengths)).upper()
    joints, placement = [], mount
    for k, (length, kind) in enumerate(zip(params.lengths, kinds)):
        joint_model = pin.JointModelRZ() if kind == "R" else pin.JointModelPX()
        parent = model.addJoint(parent, joint_model, placement, f"{name}.{variables[k]}")
        model.appendBodyToJoint(parent, _rod_inertia(plant.arms.planar_link_mass, length), pin.SE3.Identity())
        joints.append(parent)
        placement = pin.SE3(np.eye(3), np.array([length, 0.0, 0.0]))
    tip = model.addFrame(pin.Frame(f"{name}.tip", parent, placement, pin.FrameType.OP_FRAME))
    return ArmBlock(name, variables, joints, [], [], [1] * len(joints),
                    np.full(len(joints), plant.arms.planar_torque_limit), np.array([c == "R" for c in kinds]), tip)


def _add_urdf_arm(model: pin.Model, parent: int, mount: pin.SE3, name: str, params: UrdfParams,
                  variables: list[str], scenario_file: str) -> ArmBlock:
    """URDF arm: the joints on the path base_link → tip_link, with the URDF's placements, link
    inertias (fixed links already merged by Pinocchio's parser) and effort limits."""
    urdf = pin.buildModelFromUrdf(str(resolve_urdf_path(params.file, scenario_file)))
    base = frame_id(urdf, params.base_link)
    tip = frame_id(urdf, params.tip_link)
    base_joint = urdf.frames[base].parentJoint
    if base_joint != 0:
        raise PlantInputError(f"arm {name!r}: base_link {params.base_link!r} must hang from the URDF root "
                              "for the dynamic plant")
    path, j = [], urdf.frames[tip].parentJoint
    while j != 0:
        path.append(j)
        j = urdf.parents[j]
    path.reverse()
    if len(path) != len(variables):
        raise PlantInputError(f"arm {name!r}: {len(path)} URDF joints between {params.base_link!r} and "
                              f"{params.tip_link!r}, {len(variables)} variables")
    to_base = mount * urdf.frames[base].placement.inverse()
    model.appendBodyToJoint(parent, urdf.inertias[0], to_base)  # links fixed to the root (e.g. base_link)
    joints, effort, revolute = [], [], []
    for k, j in enumerate(path):
        placement = to_base * urdf.jointPlacements[j] if k == 0 else urdf.jointPlacements[j]
        parent = model.addJoint(parent, urdf.joints[j], placement, f"{name}.{variables[k]}")
        model.appendBodyToJoint(parent, urdf.inertias[j], pin.SE3.Identity())
        joints.append(parent)
        effort.append(float(urdf.effortLimit[urdf.joints[j].idx_v]))
        revolute.append("Prismatic" not in urdf.joints[j].shortname())
    tip_frame = model.addFrame(pin.Frame(f"{name}.tip", parent, urdf.frames[tip].placement, pin.FrameType.OP_FRAME))
    return ArmBlock(name, variables, joints, [], [], [], np.array(effort), np.array(revolute), tip_frame)


def build_uvms_model(built: BuiltScene, plant: PlantParameters) -> UvmsModel:
    """Pinocchio model of every vehicle and arm chain of ``built``'s scenario (module docstring).

    :class:`~uvms_sim.kinematic_plant.PlantInputError` for chains the dynamic plant cannot model (DH arms,
    arms not mounted on a vehicle's body).
    """
    scenario = built.scenario
    model = pin.Model()
    model.gravity.linear = np.zeros(3)
    vehicles: list[VehicleBlock] = []
    arms: list[ArmBlock] = []
    joint_of_vehicle: dict[str, int] = {}
    body = pin.Inertia(plant.vehicle.mass, plant.vehicle.centre_of_gravity, np.diag(plant.vehicle.inertia))
    for chain in scenario.chains:
        variables = list(chain.spec.variables)
        if chain.type in ("vehicle_planar", "vehicle_spatial"):
            planar = chain.type == "vehicle_planar"
            joint = model.addJoint(0, pin.JointModelPlanar() if planar else pin.JointModelFreeFlyer(),
                                   pin.SE3(mount_transform(chain.spec.mount)), chain.name)
            model.appendBodyToJoint(joint, body, pin.SE3.Identity())
            joint_of_vehicle[chain.name] = joint
            vehicles.append(VehicleBlock(chain.name, variables, planar, joint, slice(0), slice(0)))
        elif not chain.virtual:
            parent = joint_of_vehicle.get(chain.spec.base)
            if parent is None:
                raise PlantInputError(f"arm {chain.name!r}: the dynamic plant mounts arms on a vehicle's body, "
                                      f"not on {chain.spec.base!r}")
            mount = pin.SE3(mount_transform(chain.spec.mount))
            if isinstance(chain.params, PlanarSerialParams):
                arms.append(_add_planar_arm(model, parent, mount, chain.name, chain.params, variables, plant))
            elif isinstance(chain.params, UrdfParams):
                arms.append(_add_urdf_arm(model, parent, mount, chain.name, chain.params, variables, scenario.file))
            else:
                raise PlantInputError(f"arm {chain.name!r}: chain type {chain.type} has no inertial model "
                                      "(the dynamic plant takes planar_serial and urdf arms)")
    for block in vehicles:
        joint = model.joints[block.joint]
        block.q, block.v = slice(joint.idx_q, joint.idx_q + joint.nq), slice(joint.idx_v, joint.idx_v + joint.nv)
    for block in arms:
        block.q_index = [model.joints[j].idx_q for j in block.joints]
        block.v_index = [model.joints[j].idx_v for j in block.joints]
        block.nq = [model.joints[j].nq for j in block.joints]
    return UvmsModel(model, vehicles, arms)
