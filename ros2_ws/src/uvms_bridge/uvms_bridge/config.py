"""The bridge's configuration: ROS parameters of node ``uvms_bridge``, validated at start (no rclpy).

The mapping lives in ordinary ROS 2 parameters (nested keys in a
``--params-file``, dotted names for ``-p``), e.g. ``vehicles.v1.world``.
Nothing is evaluated: every value is data of a fixed type. Every problem is a
:class:`BridgeConfigError` naming the file and line where the parameter was
set (found in the ``--params-file`` files), the parameter name and the
reason, e.g.::

    config/bluerov2_5fn_arm.yaml:31: vehicles.v1.world: 'nwu' is not a world frame convention (use one of: enu, ned)

Parameters (units and frames; defaults in brackets):

- ``suite.world`` [enu], ``suite.body`` [flu]: axes of the suite's own world
  and vehicle-body frames (the scenario's x, y, z, yaw, pitch, roll are in
  them, ``R = Rz(yaw) Ry(pitch) Rx(roll)``);
- ``vehicles.<chain>``, one per vehicle chain of the scenario:
  ``world`` / ``body`` (controller axis conventions, required),
  ``world_frame_id`` / ``body_frame_id`` (header frame names, required),
  ``origin.{x,y,z}`` (m) and ``origin.{roll,pitch,yaw}`` (``angle_unit``):
  pose of the suite world frame in the controller world frame [0],
  ``angle_unit`` [rad] (``rad`` | ``deg``), ``planar_z`` (m, suite world) for
  planar vehicles [0], ``pose_topic``, ``twist_topic`` (empty: not published),
  ``twist_frame`` [world] (``world`` | ``body``: axes of the twist setpoint),
  ``odometry_topic`` (required), ``feedback_timeout`` (s) [0.1];
- ``arms.<chain>``, one per arm chain of the scenario: ``joint_names`` (the
  controller's joint order, required), ``joints.<controller joint>`` with
  ``variable`` (scenario variable), ``unit`` [rad] (``rad`` | ``deg`` | ``m`` |
  ``mm``), ``sign`` [1] (±1) and ``offset`` [0] (controller value, in
  ``unit``, at variable 0), or ``fixed`` (a constant command in ``unit``, for
  joints the scenario does not model, e.g. a jaw); ``trajectory_topic``,
  ``forward_topic`` (empty: not published), ``time_from_start`` (s) [0.05],
  ``trajectory_velocities`` [true], ``joint_states_topic`` (required),
  ``feedback_timeout`` (s) [0.05];
- ``expected_subscribers`` [2], ``start_delay`` (s) [0.5]: the bridge's
  clock starts once ``/uvms/joint_states`` has that many subscriptions
  (mission, guidance) and every feedback stream is fresh;
- ``command_rate`` [0]: Hz of command rounds at most (0: one per reference);
- ``qos.command_depth`` [10], ``qos.feedback_reliability`` [best_effort]
  (``best_effort`` | ``reliable``).

Every hardware chain of the scenario must be mapped, and every one of its
variables must appear exactly once in its map.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import yaml

from uvms_bridge.frames import BODY_CONVENTIONS, WORLD_CONVENTIONS
from uvms_core.errors import UvmsError

NODE_NAME = "uvms_bridge"
TOPIC_PATTERN = re.compile(r"^/?[A-Za-z~][A-Za-z0-9_/~{}]*$")
FRAME_ID_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9_./-]*$")
UNITS = {"rad": 1.0, "deg": 180.0 / math.pi, "m": 1.0, "mm": 1000.0}  # controller units per suite unit
ANGLE_UNITS = ("rad", "deg")
REVOLUTE_UNITS = ("rad", "deg")
PRISMATIC_UNITS = ("m", "mm")
# Parameters every node has, or that belong to the node executable rather than the mapping.
NODE_PARAMETERS = {"scenario", "executor", "use_sim_time", "start_type_description_service",
                   "expected_subscribers", "start_delay", "guidance_topic", "command_rate"}
IGNORED_PREFIXES = ("qos_overrides.",)


class BridgeConfigError(UvmsError, ValueError):
    """A bridge parameter is missing or wrong: says where (file, line), which parameter and why."""

    def __init__(self, where: str, key: str, reason: str, line: int | None = None) -> None:
        self.file, self.key, self.reason, self.line = where, key, reason, line
        location = f"{where}:{line}" if line is not None else where
        super().__init__(f"{location}: {key or '<parameters>'}: {reason}")


# --------------------------------------------------------------------------- where a parameter was set


@dataclass(frozen=True)
class ParamsFile:
    """The parameters a ``--params-file`` sets for this node: dotted name → value and line."""

    path: str
    values: dict[str, Any]
    lines: dict[str, int]


def _flatten(node: yaml.Node, prefix: str, values: dict[str, Any], lines: dict[str, int],
             loader: yaml.SafeLoader) -> None:
    for key_node, value_node in node.value:
        name = f"{prefix}.{key_node.value}" if prefix else str(key_node.value)
        lines[name] = key_node.start_mark.line + 1
        if isinstance(value_node, yaml.MappingNode):
            _flatten(value_node, name, values, lines, loader)
        else:
            values[name] = loader.construct_object(value_node, deep=True)


def _node_section_matches(key: str, node_name: str) -> bool:
    return key in ("/**", "**") or key.strip("/").split("/")[-1] == node_name


def read_params_file(path: str | Path, node_name: str = NODE_NAME) -> ParamsFile:
    """Read the ``ros__parameters`` of ``node_name`` (or ``/**``) from a ROS 2 parameter file (safe YAML)."""
    text = Path(path).read_text(encoding="utf-8")
    loader = yaml.SafeLoader(text)
    try:
        root = loader.get_single_node()
    except yaml.YAMLError as error:
        raise BridgeConfigError(str(path), "", f"not valid YAML: {error}") from None
    finally:
        loader.dispose()
    values: dict[str, Any] = {}
    lines: dict[str, int] = {}
    try:
        _sections(root, node_name, values, lines)
    except yaml.YAMLError as error:
        raise BridgeConfigError(str(path), "", f"not valid YAML: {error}") from None
    return ParamsFile(str(path), values, lines)


def _sections(root: yaml.Node | None, node_name: str, values: dict[str, Any], lines: dict[str, int]) -> None:
    if isinstance(root, yaml.MappingNode):
        for key_node, section in root.value:
            if not (_node_section_matches(str(key_node.value), node_name) and isinstance(section, yaml.MappingNode)):
                continue
            for inner_key, params in section.value:
                if inner_key.value == "ros__parameters" and isinstance(params, yaml.MappingNode):
                    _flatten(params, "", values, lines, yaml.SafeLoader(""))


class ParameterSource:
    """Locates a parameter in the parameter files it was read from (the last file setting it wins)."""

    def __init__(self, files: Sequence[ParamsFile] = (), fallback: str = "parameters of uvms_bridge") -> None:
        self.files = list(files)
        self.fallback = fallback

    def locate(self, key: str) -> tuple[str, int | None]:
        """File and line that set ``key``, else of its closest parent; else the last file (or ``fallback``)."""
        candidate = key
        while candidate:
            for params in reversed(self.files):
                if candidate in params.lines:
                    return params.path, params.lines[candidate]
            candidate = candidate.rpartition(".")[0]
        return (self.files[-1].path, None) if self.files else (self.fallback, None)

    def error(self, key: str, reason: str) -> BridgeConfigError:
        """A :class:`BridgeConfigError` for ``key``, located."""
        where, line = self.locate(key)
        return BridgeConfigError(where, key, reason, line)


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
    pose_topic: str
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


# --------------------------------------------------------------------------- validation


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
    return VehicleConfig(
        chain=chain.name, variables=chain.variables, spatial=spatial, initial=chain.initial,
        suite_world=suite_world, suite_body=suite_body, world=world, body=body,
        world_frame_id=world_frame_id, body_frame_id=body_frame_id,
        origin_position=position, origin_rpy=rpy, planar_z=planar_z,
        pose_topic=reader.topic(f"{p}.pose_topic", False), twist_topic=reader.topic(f"{p}.twist_topic", False),
        twist_frame=reader.choice(f"{p}.twist_frame", ("world", "body"), "a twist frame", "world"),
        odometry_topic=reader.topic(f"{p}.odometry_topic", True),
        feedback_timeout=reader.positive(f"{p}.feedback_timeout", 0.1),
    )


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
