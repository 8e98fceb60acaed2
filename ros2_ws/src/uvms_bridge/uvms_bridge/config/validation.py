"""Validation of the bridge's parameters against the scenario's hardware chains (:func:`parse_bridge_config`).

The parameters are the flat dotted names of :mod:`uvms_bridge.config`; every
problem is a :class:`~uvms_bridge.config.sources.BridgeConfigError` located by
the :class:`~uvms_bridge.config.sources.ParameterSource`.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from uvms_bridge.config.model import UNITS, ArmConfig, BridgeConfig, HardwareChain, JointMap, VehicleConfig
from uvms_bridge.config.sources import ParameterSource, read_params_file
from uvms_bridge.frames import BODY_CONVENTIONS, WORLD_CONVENTIONS

TOPIC_PATTERN = re.compile(r"^/?[A-Za-z~][A-Za-z0-9_/~{}]*$")
FRAME_ID_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9_./-]*$")
ANGLE_UNITS = ("rad", "deg")
REVOLUTE_UNITS = ("rad", "deg")
PRISMATIC_UNITS = ("m", "mm")
SETPOINT_MODES = ("raw", "separate")  # one PositionTarget | PoseStamped + TwistStamped
# Parameters every node has, or that belong to the node executable rather than the mapping.
NODE_PARAMETERS = {"scenario", "executor", "use_sim_time", "start_type_description_service",
                   "expected_subscribers", "start_delay", "guidance_topic", "command_rate", "reference_window",
                   "reference_joint_states_owner", "task_reference_owner"}
IGNORED_PREFIXES = ("qos_overrides.",)


class _Reader:
    """Typed access to the flat parameters, recording which keys were used."""

    def __init__(self, params: Mapping[str, Any], source: ParameterSource) -> None:
        self.params = dict(params)
        self.source = source
        self.used: set[str] = set()

    def has(self, key: str) -> bool:
        return key in self.params

    def children(self, prefix: str) -> list[str]:
        """Names directly under ``prefix`` (``vehicles`` → ``v1``, ...), in first-seen order."""
        names: list[str] = []
        for key in self.params:
            if key.startswith(prefix + "."):
                name = key[len(prefix) + 1:].split(".")[0]
                if name not in names:
                    names.append(name)
        return names

    def get(self, key: str, kind: str, default: Any = None, required: bool = False) -> Any:
        if key not in self.params:
            if required:
                raise self.source.error(key, f"missing (required {kind})")
            return default
        self.used.add(key)
        value = self.params[key]
        if kind == "string":
            if not isinstance(value, str):
                raise self.source.error(key, f"must be a string, got {value!r}")
        elif kind == "number":
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise self.source.error(key, f"must be a finite number, got {value!r}")
            value = float(value)
        elif kind == "bool":
            if not isinstance(value, bool):
                raise self.source.error(key, f"must be true or false, got {value!r}")
        elif kind == "strings":
            if not isinstance(value, (list, tuple)) or not value or not all(isinstance(v, str) for v in value):
                raise self.source.error(key, f"must be a non-empty list of strings, got {value!r}")
            value = list(value)
        return value

    def choice(self, key: str, choices: Sequence[str], what: str, default: str | None = None) -> str:
        value = self.get(key, "string", default, required=default is None)
        if value not in choices:
            raise self.source.error(key, f"{value!r} is not {what} (use one of: {', '.join(choices)})")
        return value

    def positive(self, key: str, default: float) -> float:
        value = self.get(key, "number", default)
        if not value > 0:
            raise self.source.error(key, f"must be positive, got {value}")
        return value

    def topic(self, key: str, required: bool, default: str = "") -> str:
        value = self.get(key, "string", default, required=required)
        if required and not value:
            raise self.source.error(key, "must name a topic")
        if value and not TOPIC_PATTERN.match(value):
            raise self.source.error(key, f"{value!r} is not a valid ROS topic name")
        return value

    def frame_id(self, key: str) -> str:
        value = self.get(key, "string", required=True)
        if not FRAME_ID_PATTERN.match(value):
            raise self.source.error(key, f"{value!r} is not a valid frame name (a letter, then letters, digits, "
                                         f"'_', '.', '/', '-'; no leading '/')")
        return value


def _vehicle(reader: _Reader, chain: HardwareChain, suite_world: str, suite_body: str) -> VehicleConfig:
    p = f"vehicles.{chain.name}"
    world = reader.choice(f"{p}.world", WORLD_CONVENTIONS, "a world frame convention")
    body = reader.choice(f"{p}.body", BODY_CONVENTIONS, "a body frame convention")
    world_frame_id = reader.frame_id(f"{p}.world_frame_id")
    body_frame_id = reader.frame_id(f"{p}.body_frame_id")
    if world_frame_id == body_frame_id:
        raise reader.source.error(f"{p}.body_frame_id", f"is the world frame {world_frame_id!r} too: the body "
                                                         f"frame must be another frame")
    angle_unit = reader.choice(f"{p}.angle_unit", ANGLE_UNITS, "an angle unit", "rad")
    to_rad = math.pi / 180.0 if angle_unit == "deg" else 1.0
    position = tuple(reader.get(f"{p}.origin.{axis}", "number", 0.0) for axis in ("x", "y", "z"))
    rpy = tuple(reader.get(f"{p}.origin.{angle}", "number", 0.0) * to_rad for angle in ("roll", "pitch", "yaw"))
    spatial = chain.type == "vehicle_spatial"
    planar_z = reader.get(f"{p}.planar_z", "number", 0.0)
    if spatial and reader.has(f"{p}.planar_z"):
        raise reader.source.error(f"{p}.planar_z", f"chain {chain.name} is a spatial vehicle: its z is a variable")
    setpoint = reader.choice(f"{p}.setpoint", SETPOINT_MODES, "a setpoint mode", "raw")
    if setpoint == "raw":
        _raw_setpoint_checks(reader, p, world, body)
    elif reader.has(f"{p}.setpoint_topic"):
        raise reader.source.error(f"{p}.setpoint_topic", "applies to setpoint: raw only (separate mode publishes "
                                                         "pose_topic and twist_topic)")
    return VehicleConfig(
        chain=chain.name, variables=chain.variables, spatial=spatial, initial=chain.initial,
        suite_world=suite_world, suite_body=suite_body, world=world, body=body,
        world_frame_id=world_frame_id, body_frame_id=body_frame_id,
        origin_position=position, origin_rpy=rpy, planar_z=planar_z,
        setpoint=setpoint, setpoint_topic=reader.topic(f"{p}.setpoint_topic", setpoint == "raw"),
        pose_topic=reader.topic(f"{p}.pose_topic", False), twist_topic=reader.topic(f"{p}.twist_topic", False),
        twist_frame=reader.choice(f"{p}.twist_frame", ("world", "body"), "a twist frame", "world"),
        odometry_topic=reader.topic(f"{p}.odometry_topic", True),
        feedback_timeout=reader.positive(f"{p}.feedback_timeout", 0.1),
    )


def _raw_setpoint_checks(reader: _Reader, p: str, world: str, body: str) -> None:
    """``setpoint: raw`` (mavros_msgs/PositionTarget): ENU/FLU values, no separate pose or twist topics."""
    for key in ("pose_topic", "twist_topic", "twist_frame"):
        if reader.has(f"{p}.{key}"):
            raise reader.source.error(f"{p}.{key}", "applies to setpoint: separate only (setpoint: raw sends "
                                                    "position, velocity and yaw in one PositionTarget on "
                                                    "setpoint_topic)")
    if (world, body) != ("enu", "flu"):
        raise reader.source.error(f"{p}.world" if world != "enu" else f"{p}.body",
                                  f"setpoint: raw needs world: enu and body: flu (MAVROS takes setpoint_raw/local "
                                  f"in ENU/FLU and converts to NED itself), got {world}/{body}")


def _arm(reader: _Reader, chain: HardwareChain) -> ArmConfig:
    p = f"arms.{chain.name}"
    names = reader.get(f"{p}.joint_names", "strings", required=True)
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise reader.source.error(f"{p}.joint_names", f"names {duplicates} more than once")
    entries = reader.children(f"{p}.joints")
    for entry in entries:
        if entry not in names:
            raise reader.source.error(f"{p}.joints.{entry}", f"joint {entry!r} is not in {p}.joint_names {names}")
    kinds = dict(zip(chain.variables, chain.joint_kinds)) if chain.joint_kinds else {}
    joints: list[JointMap] = []
    mapped: dict[str, str] = {}
    for name in names:
        q = f"{p}.joints.{name}"
        if name not in entries:
            raise reader.source.error(f"{p}.joints", f"controller joint {name!r} of {p}.joint_names has no entry "
                                                     f"{q} (give 'variable' or 'fixed')")
        unit = reader.choice(f"{q}.unit", tuple(UNITS), "a joint unit", "rad")
        if reader.has(f"{q}.fixed"):
            for key in ("variable", "sign", "offset"):
                if reader.has(f"{q}.{key}"):
                    raise reader.source.error(f"{q}.{key}", "a fixed joint takes only 'fixed' and 'unit'")
            joints.append(JointMap(name, None, unit, 1.0, 0.0, reader.get(f"{q}.fixed", "number")))
            continue
        variable = reader.get(f"{q}.variable", "string", required=True)
        if variable not in chain.variables:
            raise reader.source.error(f"{q}.variable", f"{variable!r} is not a variable of arm chain {chain.name} "
                                                       f"{list(chain.variables)}")
        if variable in mapped:
            raise reader.source.error(f"{q}.variable", f"{variable} is mapped to {mapped[variable]!r} already")
        kind = kinds.get(variable)
        allowed = REVOLUTE_UNITS if kind == "R" else PRISMATIC_UNITS if kind == "P" else tuple(UNITS)
        if unit not in allowed:
            raise reader.source.error(f"{q}.unit", f"{unit!r} does not fit {variable}, a "
                                                   f"{'revolute' if kind == 'R' else 'prismatic'} joint (use one of: "
                                                   f"{', '.join(allowed)})")
        sign = reader.get(f"{q}.sign", "number", 1.0)
        if sign not in (1.0, -1.0):
            raise reader.source.error(f"{q}.sign", f"must be 1 or -1, got {sign}")
        mapped[variable] = name
        joints.append(JointMap(name, variable, unit, sign, reader.get(f"{q}.offset", "number", 0.0), None))
    missing = [v for v in chain.variables if v not in mapped]
    if missing:
        raise reader.source.error(f"{p}.joints", f"scenario variable(s) {missing} of arm chain {chain.name} have no "
                                                 f"controller joint (mapped: {sorted(mapped)})")
    trajectory_topic = reader.topic(f"{p}.trajectory_topic", False)
    forward_topic = reader.topic(f"{p}.forward_topic", False)
    if not (trajectory_topic or forward_topic):
        raise reader.source.error(p, "needs trajectory_topic or forward_topic (or both): the arm gets no command")
    return ArmConfig(
        chain=chain.name, variables=chain.variables, initial=chain.initial, joints=tuple(joints),
        trajectory_topic=trajectory_topic, forward_topic=forward_topic,
        time_from_start=reader.positive(f"{p}.time_from_start", 0.05),
        trajectory_velocities=reader.get(f"{p}.trajectory_velocities", "bool", True),
        joint_states_topic=reader.topic(f"{p}.joint_states_topic", True),
        feedback_timeout=reader.positive(f"{p}.feedback_timeout", 0.05),
    )


def parse_bridge_config(params: Mapping[str, Any], chains: Iterable[HardwareChain],
                        source: ParameterSource | None = None) -> BridgeConfig:
    """Validate the flat parameters (dotted names) against the scenario's hardware chains."""
    source = source or ParameterSource()
    reader = _Reader(params, source)
    chains = list(chains)
    suite_world = reader.choice("suite.world", WORLD_CONVENTIONS, "a world frame convention", "enu")
    suite_body = reader.choice("suite.body", BODY_CONVENTIONS, "a body frame convention", "flu")
    for group, wanted in (("vehicles", {c.name for c in chains if c.is_vehicle}),
                          ("arms", {c.name for c in chains if not c.is_vehicle})):
        for name in reader.children(group):
            if name not in wanted:
                raise source.error(f"{group}.{name}", f"{name!r} is not {'an arm' if group == 'arms' else 'a vehicle'} "
                                                      f"chain of the scenario (those are: {sorted(wanted) or 'none'})")
    vehicles, arms = [], []
    for chain in chains:
        group = "vehicles" if chain.is_vehicle else "arms"
        if chain.name not in reader.children(group):
            raise source.error(group, f"hardware chain {chain.name} ({chain.type}, variables "
                                      f"{list(chain.variables)}) of the scenario is not mapped: "
                                      f"add {group}.{chain.name}")
        if chain.is_vehicle:
            vehicles.append(_vehicle(reader, chain, suite_world, suite_body))
        else:
            arms.append(_arm(reader, chain))
    depth = reader.get("qos.command_depth", "number", 10.0)
    if depth != int(depth) or depth < 1:
        raise source.error("qos.command_depth", f"must be a positive whole number, got {depth}")
    reliability = reader.choice("qos.feedback_reliability", ("best_effort", "reliable"), "a reliability",
                                "best_effort")
    for key in params:
        if key not in reader.used and key not in NODE_PARAMETERS and not key.startswith(IGNORED_PREFIXES):
            raise source.error(key, "unknown parameter (misspelt? see docs/connect-your-rov.md)")
    return BridgeConfig(tuple(vehicles), tuple(arms), int(depth), reliability)


def load_bridge_config(files: Sequence[str | Path], chains: Iterable[HardwareChain],
                       overrides: Mapping[str, Any] | None = None) -> BridgeConfig:
    """Read parameter files (later ones win, as with several ``--params-file``) plus overrides; validate."""
    read = [read_params_file(f) for f in files]
    params: dict[str, Any] = {}
    for params_file in read:
        params.update(params_file.values)
    params.update(overrides or {})
    return parse_bridge_config(params, chains, ParameterSource(read))
