"""Suite joint states ↔ what real controllers consume and report (plain data, no rclpy).

Vehicle (one :class:`VehicleMapping` per vehicle chain). The suite's vehicle
variables are ``x, y, z, yaw, pitch, roll`` (spatial; m in the suite world
frame, rad, ``R_s = Rz(yaw) Ry(pitch) Rx(roll)`` body to suite world) or
``x, y, yaw`` (planar; z = ``planar_z``, no roll or pitch). With

- ``M_w`` the suite-world → controller-world axis change (ENU ↔ NED) and
  ``R_o``, ``t_o`` the pose of the suite world in the controller world
  (``origin``), ``R_wc = R_o M_w``;
- ``M_b`` the suite-body → controller-body axis change (FLU ↔ FRD),

a suite pose ``(p_s, R_s)`` is the controller pose ``p_c = t_o + R_wc p_s``,
``R_c = R_wc R_s M_bᵀ`` (PoseStamped in ``world_frame_id``). Velocities:
``v_c = R_wc ṗ_s`` and ``ω_c = R_wc R_s ω_b`` with ``ω_b`` the body rate of
the Euler rates (TwistStamped in ``world_frame_id``; ``twist_frame: body``
gives ``R_cᵀ v_c``, ``R_cᵀ ω_c`` in ``body_frame_id``). ``setpoint: raw``
sends them as one mavros_msgs/PositionTarget instead: ``p_c``, ``v_c``, the
heading ``atan2(R_c[1,0], R_c[0,0])`` and the yaw rate ``ω_c,z``
(:mod:`uvms_bridge.ardusub` says why one target). Odometry (pose in
``world_frame_id``, twist in ``body_frame_id`` as nav_msgs/Odometry defines)
is inverted the same way; yaw and roll are unwrapped next to the previous
value so they stay continuous like joint variables.

Arm (one :class:`ArmMapping` per arm chain): controller value
``c = offset + sign · factor · q`` (factor 1 for rad/m, 180/π for deg, 1000
for mm), velocities ``ċ = sign · factor · q̇``; fixed joints (a jaw) always
command their ``fixed`` value; feedback inverts it by joint name.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from uvms_bridge.ardusub import FRAME_LOCAL_NED, RAW_TYPE_MASK, heading
from uvms_bridge.config import ArmConfig, BridgeConfig, VehicleConfig
from uvms_bridge.frames import (
    body_axes,
    body_rates_to_euler_rates,
    euler_from_rotation,
    euler_rates_to_body_rates,
    quaternion_from_rotation,
    rotation_from_euler,
    rotation_from_quaternion,
    unwrap_near,
    world_axes,
)
from uvms_core.errors import UvmsError


class FeedbackError(UvmsError, ValueError):
    """A feedback message does not fit the configuration (wrong frame, missing joint, bad values)."""


class ReferenceMappingError(UvmsError, ValueError):
    """A reference lacks variables a command needs."""


@dataclass(frozen=True)
class PoseSetpoint:
    """geometry_msgs/PoseStamped content: position (m) and quaternion (x, y, z, w) in ``frame_id``."""

    frame_id: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]


@dataclass(frozen=True)
class TwistSetpoint:
    """geometry_msgs/TwistStamped content: linear (m/s) and angular (rad/s) velocity in ``frame_id`` axes."""

    frame_id: str
    linear: tuple[float, float, float]
    angular: tuple[float, float, float]


@dataclass(frozen=True)
class RawSetpoint:
    """mavros_msgs/PositionTarget content (``setpoint: raw``): one target with position and velocity feed-forward.

    Values in the controller world frame ``frame_id`` (ENU, MAVROS converts to NED): position (m), velocity
    (m/s), yaw (rad, heading of the body x axis about world z) and yaw rate (rad/s about world z);
    ``coordinate_frame`` FRAME_LOCAL_NED and ``type_mask`` :data:`~uvms_bridge.ardusub.RAW_TYPE_MASK`.
    """

    frame_id: str
    coordinate_frame: int
    type_mask: int
    position: tuple[float, float, float]
    velocity: tuple[float, float, float]
    yaw: float
    yaw_rate: float


@dataclass(frozen=True)
class ArmCommand:
    """Joint command in controller order and units (rad, deg, m or mm; per second for velocities)."""

    joint_names: list[str]
    positions: list[float]
    velocities: list[float]


def _values(names: Sequence[str], values: Sequence[float], wanted: Sequence[str], what: str) -> np.ndarray:
    """``values`` of the ``wanted`` names; :class:`ReferenceMappingError` when one is absent."""
    if len(values) != len(names):
        raise ReferenceMappingError(f"{what}: {len(names)} names but {len(values)} values")
    index = {n: i for i, n in enumerate(names)}
    missing = [n for n in wanted if n not in index]
    if missing:
        raise ReferenceMappingError(f"{what} lack {missing}")
    return np.array([values[index[n]] for n in wanted], dtype=float)


class VehicleMapping:
    """Pose/twist setpoints of one vehicle chain and its odometry feedback (see the module docstring)."""

    def __init__(self, config: VehicleConfig) -> None:
        self.config = config
        roll, pitch, yaw = config.origin_rpy
        self.r_wc = rotation_from_euler(yaw, pitch, roll) @ world_axes(config.suite_world, config.world)
        self.t_o = np.array(config.origin_position, dtype=float)
        self.m_b = body_axes(config.suite_body, config.body)
        self.variables = list(config.variables)

    # ----------------------------------------------------------------- suite → controller
    def suite_pose(self, q: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """``(p_s, R_s)`` of the vehicle variables (spatial: x y z yaw pitch roll; planar: x y yaw)."""
        if self.config.spatial:
            x, y, z, yaw, pitch, roll = (float(v) for v in q)
            return np.array([x, y, z]), rotation_from_euler(yaw, pitch, roll)
        x, y, yaw = (float(v) for v in q)
        return np.array([x, y, self.config.planar_z]), rotation_from_euler(yaw, 0.0, 0.0)

    def controller_pose(self, q: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """``(p_c, R_c)``: position (m) and body-to-world rotation in the controller's frames."""
        p_s, r_s = self.suite_pose(q)
        return self.t_o + self.r_wc @ p_s, self.r_wc @ r_s @ self.m_b.T

    def pose_setpoint(self, q: Sequence[float]) -> PoseSetpoint:
        """The pose setpoint of the vehicle variables ``q`` (suite units)."""
        p_c, r_c = self.controller_pose(q)
        return PoseSetpoint(self.config.world_frame_id, tuple(p_c.tolist()), quaternion_from_rotation(r_c))

    def twist_setpoint(self, q: Sequence[float], qdot: Sequence[float]) -> TwistSetpoint:
        """The velocity setpoint of ``q̇`` at ``q`` (m/s, rad/s; Euler rates for the angles)."""
        p_s, r_s = self.suite_pose(q)
        if self.config.spatial:
            _, _, _, _, pitch, roll = (float(v) for v in q)
            linear_s = np.asarray(qdot[:3], dtype=float)
            omega_s = r_s @ euler_rates_to_body_rates(pitch, roll, qdot[3:6])
        else:
            linear_s = np.array([float(qdot[0]), float(qdot[1]), 0.0])
            omega_s = np.array([0.0, 0.0, float(qdot[2])])
        linear, angular = self.r_wc @ linear_s, self.r_wc @ omega_s
        frame = self.config.world_frame_id
        if self.config.twist_frame == "body":
            r_c = self.r_wc @ r_s @ self.m_b.T
            linear, angular, frame = r_c.T @ linear, r_c.T @ angular, self.config.body_frame_id
        return TwistSetpoint(frame, tuple(linear.tolist()), tuple(angular.tolist()))

    def raw_setpoint(self, q: Sequence[float], qdot: Sequence[float]) -> RawSetpoint:
        """The PositionTarget of ``q``, ``q̇``: the pose setpoint's position and heading with the twist setpoint's
        world velocity and its angular velocity about world z (a planar vehicle: ``z = planar_z``, ``vz = 0``)."""
        p_c, r_c = self.controller_pose(q)
        twist = self.twist_setpoint(q, qdot)  # world axes: raw mode needs twist_frame world (validated)
        return RawSetpoint(self.config.world_frame_id, FRAME_LOCAL_NED, RAW_TYPE_MASK, tuple(p_c.tolist()),
                           twist.linear, heading(r_c), twist.angular[2])

    # ----------------------------------------------------------------- controller → suite
    def from_odometry(self, frame_id: str, child_frame_id: str, position: Sequence[float],
                      orientation: Sequence[float], linear: Sequence[float], angular: Sequence[float],
                      previous: Sequence[float]) -> tuple[list[float], list[float]]:
        """Vehicle variables and their rates from odometry (pose in ``world_frame_id``, twist in ``body_frame_id``).

        ``previous`` (suite units) anchors the unwrapping of yaw and roll. :class:`FeedbackError` when the
        frames are not the configured ones or a value is not finite.
        """
        c = self.config
        if frame_id != c.world_frame_id or child_frame_id != c.body_frame_id:
            raise FeedbackError(f"odometry on {c.odometry_topic} is in frames {frame_id!r} -> {child_frame_id!r}, "
                                f"expected {c.world_frame_id!r} -> {c.body_frame_id!r} (vehicles.{c.chain})")
        values = np.array([*position, *orientation, *linear, *angular], dtype=float)
        if not np.all(np.isfinite(values)):
            raise FeedbackError(f"odometry on {c.odometry_topic} has non-finite values")
        try:
            r_c = rotation_from_quaternion(orientation)
        except ValueError as error:
            raise FeedbackError(f"odometry on {c.odometry_topic}: {error}") from None
        p_s = self.r_wc.T @ (np.asarray(position, dtype=float) - self.t_o)
        r_s = self.r_wc.T @ r_c @ self.m_b
        yaw, pitch, roll = euler_from_rotation(r_s)
        omega_b = self.m_b.T @ np.asarray(angular, dtype=float)
        velocity_s = r_s @ self.m_b.T @ np.asarray(linear, dtype=float)
        if c.spatial:
            yaw, roll = unwrap_near(yaw, previous[3]), unwrap_near(roll, previous[5])
            rates = body_rates_to_euler_rates(pitch, roll, omega_b)
            return [*p_s.tolist(), yaw, pitch, roll], [*velocity_s.tolist(), *rates.tolist()]
        yaw = unwrap_near(yaw, previous[2])
        return [float(p_s[0]), float(p_s[1]), yaw], [float(velocity_s[0]), float(velocity_s[1]),
                                                     float((r_s @ omega_b)[2])]


class ArmMapping:
    """Joint commands of one arm chain in controller order and units, and its joint-state feedback."""

    def __init__(self, config: ArmConfig) -> None:
        self.config = config
        self.variables = list(config.variables)
        self.joint_names = [j.joint for j in config.joints]

    def command(self, q: Mapping[str, float], qdot: Mapping[str, float]) -> ArmCommand:
        """Controller positions ``offset + sign·factor·q``, velocities ``sign·factor·q̇`` (fixed joints: value, 0)."""
        positions, velocities = [], []
        for joint in self.config.joints:
            if joint.variable is None:
                positions.append(float(joint.fixed))
                velocities.append(0.0)
            else:
                positions.append(joint.offset + joint.sign * joint.factor * float(q[joint.variable]))
                velocities.append(joint.sign * joint.factor * float(qdot[joint.variable]))
        return ArmCommand(list(self.joint_names), positions, velocities)

    def from_joint_state(self, names: Sequence[str], positions: Sequence[float],
                         velocities: Sequence[float]) -> tuple[list[float], list[float]]:
        """Arm variables (m, rad) and rates in chain order; :class:`FeedbackError` when a mapped joint is absent."""
        index = {n: i for i, n in enumerate(names)}
        mapped = [j for j in self.config.joints if j.variable is not None]
        missing = [j.joint for j in mapped if j.joint not in index or index[j.joint] >= len(positions)]
        if missing:
            raise FeedbackError(f"joint states on {self.config.joint_states_topic} lack {missing} "
                                f"(arms.{self.config.chain})")
        by_variable: dict[str, tuple[float, float]] = {}
        for joint in mapped:
            i = index[joint.joint]
            c = float(positions[i])
            cdot = float(velocities[i]) if i < len(velocities) else 0.0
            by_variable[joint.variable] = (joint.sign * (c - joint.offset) / joint.factor,
                                           joint.sign * cdot / joint.factor)
        values = np.array([v for pair in by_variable.values() for v in pair])
        if not np.all(np.isfinite(values)):
            raise FeedbackError(f"joint states on {self.config.joint_states_topic} have non-finite values")
        return [by_variable[v][0] for v in self.variables], [by_variable[v][1] for v in self.variables]


@dataclass(frozen=True)
class Commands:
    """Everything one reference turns into."""

    raws: list[tuple[VehicleMapping, RawSetpoint]]
    poses: list[tuple[VehicleMapping, PoseSetpoint]]
    twists: list[tuple[VehicleMapping, TwistSetpoint]]
    arms: list[tuple[ArmMapping, ArmCommand]]


class BridgeMapping:
    """Every vehicle and arm of a :class:`BridgeConfig`."""

    def __init__(self, config: BridgeConfig) -> None:
        self.config = config
        self.vehicles = [VehicleMapping(v) for v in config.vehicles]
        self.arms = [ArmMapping(a) for a in config.arms]
        self.variables = config.variables

    def commands(self, names: Sequence[str], positions: Sequence[float], velocities: Sequence[float]) -> Commands:
        """Setpoints of a reference JointState (scenario names; missing velocities count as 0).

        :class:`ReferenceMappingError` when a mapped variable is absent or a value is not finite.
        """
        q = _values(names, positions, self.variables, "reference positions")
        qdot = _values(names, velocities, self.variables, "reference velocities") if len(velocities) else \
            np.zeros(len(self.variables))
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qdot))):
            raise ReferenceMappingError("reference has non-finite values")
        by_name = dict(zip(self.variables, q.tolist()))
        rate_by_name = dict(zip(self.variables, qdot.tolist()))
        raws, poses, twists, arms = [], [], [], []
        for vehicle in self.vehicles:
            qv = [by_name[v] for v in vehicle.variables]
            qdv = [rate_by_name[v] for v in vehicle.variables]
            if vehicle.config.setpoint == "raw":
                raws.append((vehicle, vehicle.raw_setpoint(qv, qdv)))
            if vehicle.config.pose_topic:
                poses.append((vehicle, vehicle.pose_setpoint(qv)))
            if vehicle.config.twist_topic:
                twists.append((vehicle, vehicle.twist_setpoint(qv, qdv)))
        for arm in self.arms:
            arms.append((arm, arm.command(by_name, rate_by_name)))
        return Commands(raws, poses, twists, arms)
