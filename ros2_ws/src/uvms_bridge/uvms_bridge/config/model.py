"""The bridge's configuration as data: the scenario's hardware chains and the validated mapping (no rclpy)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

UNITS = {"rad": 1.0, "deg": 180.0 / math.pi, "m": 1.0, "mm": 1000.0}  # controller units per suite unit


# --------------------------------------------------------------------------- what the scenario provides


@dataclass(frozen=True)
class HardwareChain:
    """A non-virtual chain of the scenario: name, type, variables (column order), initial values, joint kinds."""

    name: str
    type: str                    # vehicle_planar | vehicle_spatial | planar_serial | dh_serial | urdf
    variables: tuple[str, ...]
    initial: tuple[float, ...]   # m, rad
    joint_kinds: str = ""        # one R/P per variable when known (serial arms), else ""

    @property
    def is_vehicle(self) -> bool:
        """Vehicle chains are mapped to pose/twist setpoints and odometry."""
        return self.type in ("vehicle_planar", "vehicle_spatial")


def hardware_chains(scenario: Any, initial: Mapping[str, float]) -> list[HardwareChain]:
    """The hardware chains of a loaded ``uvms_mission`` scenario with initial positions (duck-typed)."""
    chains = []
    for chain in scenario.chains:
        if chain.virtual:
            continue
        variables = tuple(chain.spec.variables)
        kinds = getattr(chain.params, "joints", "") or ""
        if not kinds and chain.type in ("planar_serial", "dh_serial"):
            kinds = "R" * len(variables)  # serial arms default to all revolute
        chains.append(HardwareChain(chain.name, chain.type, variables, tuple(float(initial[v]) for v in variables),
                                    kinds if isinstance(kinds, str) and len(kinds) == len(variables) else ""))
    return chains


# --------------------------------------------------------------------------- validated configuration


@dataclass(frozen=True)
class VehicleConfig:
    """How one vehicle chain maps to a controller (poses in m, angles in rad after validation)."""

    chain: str
    variables: tuple[str, ...]            # x, y, z, yaw, pitch, roll (spatial) | x, y, yaw (planar)
    spatial: bool
    initial: tuple[float, ...]
    suite_world: str
    suite_body: str
    world: str                            # controller world axes: enu | ned
    body: str                             # controller body axes: flu | frd
    world_frame_id: str
    body_frame_id: str
    origin_position: tuple[float, float, float]   # m, controller world axes
    origin_rpy: tuple[float, float, float]        # rad, roll, pitch, yaw: R = Rz Ry Rx
    planar_z: float                       # m, suite world z of a planar vehicle
    setpoint: str                         # raw (one PositionTarget) | separate (PoseStamped + TwistStamped)
    setpoint_topic: str                   # raw: mavros_msgs/PositionTarget topic
    pose_topic: str                       # separate: the topics (empty: not published)
    twist_topic: str
    twist_frame: str                      # world | body
    odometry_topic: str
    feedback_timeout: float               # s


@dataclass(frozen=True)
class JointMap:
    """One controller joint: ``c = offset + sign · factor · q`` (``c`` in ``unit``, q in m or rad), or fixed."""

    joint: str
    variable: str | None
    unit: str
    sign: float
    offset: float
    fixed: float | None

    @property
    def factor(self) -> float:
        """Controller units per suite unit (180/π for deg, 1000 for mm)."""
        return UNITS[self.unit]


@dataclass(frozen=True)
class ArmConfig:
    """How one arm chain maps to ros2_control controllers."""

    chain: str
    variables: tuple[str, ...]
    initial: tuple[float, ...]
    joints: tuple[JointMap, ...]          # controller order
    trajectory_topic: str
    forward_topic: str
    time_from_start: float                # s
    trajectory_velocities: bool
    joint_states_topic: str
    feedback_timeout: float               # s


@dataclass(frozen=True)
class BridgeConfig:
    """The whole validated mapping."""

    vehicles: tuple[VehicleConfig, ...]
    arms: tuple[ArmConfig, ...]
    command_depth: int
    feedback_reliability: str

    @property
    def variables(self) -> list[str]:
        """Every mapped scenario variable, vehicles first, in chain order."""
        return [v for c in (*self.vehicles, *self.arms) for v in c.variables]
