"""Scenario files: one declarative YAML document per intervention, validated on load.

A scenario lists the sub-chains of the scene in composition order (thesis
§4.2: each chain's base is the world or a link of an earlier chain; a chain
with an ``end`` closes a circuit), the systems (a vehicle and its arms) whose
operating states the mission tracks, the task generators of the primary
variables, the partition of every operating state, pseudo-inverse weights,
closed-loop IK gains (Eqs. 7.2–7.3), state-machine events, scheduled faults,
obstacles, step, duration and integrator.

Nothing read from a file is evaluated: every value is data of a fixed type.
Every error names the file, the key path, the YAML line and the reason, as a
:class:`ScenarioError`. The schema reference with one example per feature is
``docs/scenario-schema.md``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Callable, Iterable, Literal, Mapping, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from uvms_core.reconfiguration import template
from uvms_core.errors import UvmsError

SCHEMA_VERSION = 1
NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9_]*$"
WORLD = "world"
KeyPath = tuple[Union[str, int], ...]


class ScenarioError(UvmsError, ValueError):
    """A scenario file is malformed; says where (file, key path, line) and why."""

    def __init__(self, file: str, key_path: KeyPath, reason: str, line: int | None = None) -> None:
        self.file = file
        self.key_path = key_path
        self.reason = reason
        self.line = line
        where = f"{file}:{line}" if line is not None else file
        super().__init__(f"{where}: {format_key_path(key_path) or '<document>'}: {reason}")


def format_key_path(key_path: KeyPath) -> str:
    """``('chains', 1, 'params')`` → ``chains[1].params``."""
    text = ""
    for key in key_path:
        text += f"[{key}]" if isinstance(key, int) else (f".{key}" if text else str(key))
    return text


# --------------------------------------------------------------------------- YAML with line numbers


class _UniqueKeyLoader(yaml.SafeLoader):
    """Safe YAML loader that refuses duplicate mapping keys (PyYAML keeps the last silently)."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (first at line {seen[key]})", key_node.start_mark
            )
        seen[key] = key_node.start_mark.line + 1
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _line_index(node: yaml.Node, path: KeyPath = (), index: dict[KeyPath, int] | None = None) -> dict[KeyPath, int]:
    """Map every key path of a composed YAML tree to its 1-based line."""
    index = {} if index is None else index
    index[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            child = (*path, key_node.value)
            _line_index(value_node, child, index)
            index[child] = key_node.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _line_index(item, (*path, i), index)
    return index


# --------------------------------------------------------------------------- schema


class _Strict(BaseModel):
    """Base of every schema node: no unknown keys, no type coercion, no NaN/inf."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


Name = Annotated[str, Field(pattern=NAME_PATTERN, max_length=64)]
PositiveFloat = Annotated[float, Field(gt=0.0)]
Vector3 = Annotated[list[float], Field(min_length=3, max_length=3)]


class TimeSpec(_Strict):
    """Simulation clock: fixed step and duration (s), secondary-variable integrator."""

    step: PositiveFloat
    duration: PositiveFloat
    integrator: Literal["euler", "rk4"] = "euler"

    @model_validator(mode="after")
    def _duration_covers_a_step(self) -> "TimeSpec":
        if self.duration < self.step:
            raise ValueError(f"duration {self.duration} s is shorter than one step of {self.step} s")
        return self


class Mount(_Strict):
    """Constant offset of a chain's base from the link it is mounted on (Eq. 4.18): m and rad (RPY)."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0


JointKinds = Annotated[str, Field(pattern=r"^[RP]+$")]


class _SerialParams(_Strict):
    """A serial arm: one joint per link, kinds ``R`` (revolute) / ``P`` (prismatic), default all R."""

    joints: JointKinds | None = None

    def link_count(self) -> int:
        """Number of links (= joints) of the arm."""
        raise NotImplementedError

    @model_validator(mode="after")
    def _one_kind_per_link(self) -> "_SerialParams":
        if self.joints is not None and len(self.joints) != self.link_count():
            raise ValueError(f"joints {self.joints!r} has {len(self.joints)} kinds for {self.link_count()} links")
        return self


class PlanarSerialParams(_SerialParams):
    """Planar serial arm: link lengths (m) from joint 1 to the end effector."""

    lengths: Annotated[list[PositiveFloat], Field(min_length=1, max_length=12)]

    def link_count(self) -> int:
        """One link per length."""
        return len(self.lengths)


class DHRow(_Strict):
    """One standard Denavit–Hartenberg row: a, d in m; alpha, theta offset in rad."""

    a: float
    alpha: float
    d: float
    theta: float = 0.0


class DHSerialParams(_SerialParams):
    """Spatial serial arm from standard DH rows."""

    rows: Annotated[list[DHRow], Field(min_length=1, max_length=12)]

    def link_count(self) -> int:
        """One link per DH row."""
        return len(self.rows)


class UrdfParams(_Strict):
    """Serial arm read from a URDF through Pinocchio, between two of its links."""

    file: Annotated[str, Field(min_length=1)]
    base_link: Annotated[str, Field(min_length=1)]
    tip_link: Annotated[str, Field(min_length=1)]


class NoParams(_Strict):
    """Chain types without parameters."""


CHAIN_PARAMS: dict[str, type[_Strict]] = {
    "vehicle_planar": NoParams,     # PPR virtual chain: x, y, yaw (§C.1.1)
    "vehicle_spatial": NoParams,    # PPP + roll-pitch-yaw (SNAME, Eq. 3.6)
    "planar_serial": PlanarSerialParams,
    "dh_serial": DHSerialParams,
    "urdf": UrdfParams,
    "task": NoParams,               # virtual Cartesian chain of the task / piece (§A.3.2)
    "grasp": NoParams,              # virtual chain from the piece to an end effector (r chains, §4.1.2)
    "obstacle": NoParams,           # virtual distance chain (polar / spherical, §4.1.4)
}
VIRTUAL_CHAIN_TYPES = frozenset({"task", "grasp", "obstacle"})
FIXED_DOF = {"vehicle_planar": 3, "vehicle_spatial": 6}


class ChainSpec(_Strict):
    """One sub-chain of the scene, connected base-to-end (thesis §4.2)."""

    name: Name
    type: Literal[tuple(CHAIN_PARAMS)] | None = None  # type: ignore[valid-type]
    library: Name | None = None
    params: dict[str, Any] = Field(default_factory=dict)
    base: str = WORLD
    end: str | None = None
    mount: Mount = Field(default_factory=Mount)
    variables: Annotated[list[Name], Field(min_length=1)]
    initial: list[float] | None = None          # omitted: solved so that every circuit closes
    initial_guess: list[float] | None = None    # start (e.g. elbow branch) of that closure solve
    limits: dict[Name, Annotated[list[float], Field(min_length=2, max_length=2)]] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _type_or_library(self) -> "ChainSpec":
        if (self.type is None) == (self.library is None):
            raise ValueError("give exactly one of 'type' (a chain type) or 'library' (a chain of config/chains)")
        for key in ("initial", "initial_guess"):
            values = getattr(self, key)
            if values is not None and len(values) != len(self.variables):
                raise ValueError(f"{key} has {len(values)} values for {len(self.variables)} variables")
        if self.initial is not None and self.initial_guess is not None:
            raise ValueError("give 'initial' (fixed) or 'initial_guess' (start of the closure solve), not both")
        for variable, (lower, upper) in self.limits.items():
            if variable not in self.variables:
                raise ValueError(f"limits names {variable!r}, which is not a variable of this chain")
            if not lower < upper:
                raise ValueError(f"limits of {variable!r}: lower {lower} is not below upper {upper}")
        return self


class StateSpec(_Strict):
    """One operating state of a system: its primary variables and pseudo-inverse weights (Eq. 6.1).

    The partition of the scene is the scenario's ``primary`` variables plus the
    primary variables of every system's current state; weights merge the same way.
    """

    primary: list[Name] = Field(default_factory=list)
    weights: dict[Name, PositiveFloat] = Field(default_factory=dict)


class SystemSpec(_Strict):
    """A UVMS: its vehicle and arm chains and its operating states (tracked one system at a time)."""

    vehicle: Name
    arms: list[Name] = Field(default_factory=list)
    states: Annotated[dict[Name, StateSpec], Field(min_length=1)]
    initial_state: Name


class ConstGenerator(_Strict):
    """Hold a value (default: the variable's initial position), TrajConst."""

    generator: Literal["const"]
    value: float | None = None


class WaypointGenerator(_Strict):
    """Waypoints at increasing times (s): quintic rest-to-rest per segment or cubic spline."""

    generator: Literal["linear_poly", "spline", "sequence"]
    times: Annotated[list[float], Field(min_length=2)]
    positions: Annotated[list[float], Field(min_length=2)]
    relative: bool = False                                 # positions are offsets from the initial value
    boundary: Literal["clamped", "natural"] = "clamped"   # spline only
    stops: bool = False                                    # sequence only: stop at every waypoint

    @model_validator(mode="after")
    def _waypoints_consistent(self) -> "WaypointGenerator":
        if len(self.times) != len(self.positions):
            raise ValueError(f"{len(self.times)} times but {len(self.positions)} positions")
        if any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ValueError(f"times must increase strictly, got {self.times}")
        if self.generator != "spline" and self.boundary != "clamped":
            raise ValueError("'boundary' applies to the spline generator only")
        if self.generator != "sequence" and self.stops:
            raise ValueError("'stops' applies to the sequence generator only")
        return self


class SegmentsGenerator(_Strict):
    """Generators back to back in time (thesis ``TrajSequence``), each starting at rest where and when the
    previous one ends at rest: ``linear_poly`` or ``spline`` segments with absolute times."""

    generator: Literal["segments"]
    segments: Annotated[list[WaypointGenerator], Field(min_length=1)]
    relative: bool = False                                 # positions are offsets from the initial value

    @model_validator(mode="after")
    def _contiguous(self) -> "SegmentsGenerator":
        for i, segment in enumerate(self.segments):
            if segment.generator == "sequence" or segment.relative:
                raise ValueError(f"segment {i}: a segment is a 'linear_poly' or 'spline' of absolute positions "
                                 "('relative' applies to the whole sequence)")
            if segment.generator == "spline" and segment.boundary != "clamped":
                raise ValueError(f"segment {i}: a spline segment must be 'clamped' (it starts and ends at rest)")
        for i, (before, after) in enumerate(zip(self.segments, self.segments[1:])):
            if after.times[0] != before.times[-1] or after.positions[0] != before.positions[-1]:
                raise ValueError(f"segment {i + 1} must start where segment {i} ends: at "
                                 f"t = {before.times[-1]}, position {before.positions[-1]}; got "
                                 f"t = {after.times[0]}, position {after.positions[0]}")
        return self


Generator = Annotated[Union[ConstGenerator, WaypointGenerator, SegmentsGenerator], Field(discriminator="generator")]


MEASURES = ("manipulability", "min_singular_value", "limit_margin")
"""Guard measures: of an arm chain (``manipulability`` = √det(J Jᵀ) and ``min_singular_value``
σ_min of its screw matrix at the end effector) or of a variable (``limit_margin``: distance, m or
rad, to the nearer of its limits)."""


class Threshold(_Strict):
    """A signal below or above a value: a ``variable`` (m or rad) or a ``measure`` ``of`` a chain/variable."""

    variable: Name | None = None
    measure: Literal[MEASURES] | None = None  # type: ignore[valid-type]
    of: Name | None = None
    below: float | None = None
    above: float | None = None

    @model_validator(mode="after")
    def _one_side(self) -> "Threshold":
        if (self.below is None) == (self.above is None):
            raise ValueError("give exactly one of 'below' or 'above'")
        if (self.variable is None) == (self.measure is None):
            raise ValueError("give exactly one of 'variable' or 'measure'")
        if (self.measure is None) != (self.of is None):
            raise ValueError("'of' names the chain or variable of a 'measure', and only of one")
        return self

    @property
    def signal(self) -> str:
        """Name of the watched signal: the variable, or ``<measure>:<of>``."""
        return self.variable if self.variable is not None else f"{self.measure}:{self.of}"


class RampSpec(_Strict):
    """Generator of a variable made primary by an event: reach ``target`` in ``duration`` s."""

    variable: Name
    target: float
    duration: PositiveFloat


class ProtectSpec(_Strict):
    """The value an event's state exists to keep its signal away from (a singularity, a joint limit).

    Exactly one of ``above`` / ``below``: the signal must stay above (below) it.
    An event entered ``below`` θ protects a value ``above`` L < θ, and conversely.
    """

    above: float | None = None
    below: float | None = None

    @model_validator(mode="after")
    def _one_side(self) -> "ProtectSpec":
        if (self.above is None) == (self.below is None):
            raise ValueError("give exactly one of 'above' or 'below'")
        return self

    @property
    def limit(self) -> float:
        """The protected value (units of the signal)."""
        return float(self.above if self.above is not None else self.below)  # type: ignore[arg-type]


class HandoverSpec(_Strict):
    """How smooth switching hands an event's ramped variable over (``uvms_mission.handover``).

    ``max_acceleration`` (m/s² or rad/s², of the ramped variable) bounds the stop
    that precedes the ramp, and so sets how far ahead of the entry threshold the
    state is entered.
    """

    max_acceleration: PositiveFloat = 10.0


class EventSpec(_Strict):
    """Guard of an operating state with hysteresis: enter on ``enter``, leave on ``leave``.

    ``protect``: the value the state keeps the signal from crossing (checked at
    every tick, planned and measured); ``handover``: the smooth-switching bounds.
    """

    name: Name
    system: Name
    state: Name
    enter: Threshold
    leave: Threshold
    ramp: RampSpec | None = None
    protect: ProtectSpec | None = None
    handover: HandoverSpec = Field(default_factory=HandoverSpec)

    @model_validator(mode="after")
    def _hysteresis(self) -> "EventSpec":
        if self.enter.signal != self.leave.signal:
            raise ValueError("enter and leave must watch the same variable or measure")
        if self.enter.below is not None:
            if self.leave.above is None or self.leave.above <= self.enter.below:
                raise ValueError("an event entered 'below' must leave 'above' a larger value (hysteresis)")
        elif self.leave.below is None or self.leave.below >= (self.enter.above or 0.0):
            raise ValueError("an event entered 'above' must leave 'below' a smaller value (hysteresis)")
        if self.protect is not None:
            if self.enter.below is not None and not (self.protect.above is not None
                                                     and self.protect.above < self.enter.below):
                raise ValueError(f"an event entered below {self.enter.below} protects a value 'above' a smaller one")
            if self.enter.above is not None and not (self.protect.below is not None
                                                     and self.protect.below > self.enter.above):
                raise ValueError(f"an event entered above {self.enter.above} protects a value 'below' a larger one")
        return self


class FaultSpec(_Strict):
    """A scheduled fault: joint ``lock`` frozen from time ``at`` (s) on; ``system`` enters ``state``."""

    at: Annotated[float, Field(ge=0.0)]
    lock: Name
    system: Name
    state: Name


class JoinGraspSpec(_Strict):
    """The grasp chain r a joining system adds (thesis §4.1.2): from the piece's link to its end effector."""

    name: Name
    base: str                  # link of the piece, e.g. t
    end: str                   # end effector of the joining arm, e.g. m3
    variables: Annotated[list[Name], Field(min_length=1, max_length=6)]   # λ names, checked with the scene


class JoinSpec(_Strict):
    """A system joining a cooperative task at ``at`` (s): its grasp chain is added (reconfiguration,
    Eqs. 4.22–4.23), held at the relative pose it closes then, and ``system`` enters ``state``;
    with ``leave_at`` it lets go (chain removed, back to its initial state)."""

    system: Name
    at: Annotated[float, Field(ge=0.0)]
    state: Name
    grasp: JoinGraspSpec
    leave_at: float | None = None

    @model_validator(mode="after")
    def _leaves_after_joining(self) -> "JoinSpec":
        if self.leave_at is not None and not self.leave_at > self.at:
            raise ValueError(f"leave_at {self.leave_at} s must be after at {self.at} s")
        return self


CLEAR_RATIO = 1.2
"""Default ``clear_distance`` of an obstacle as a multiple of its ``safe_distance`` (hysteresis band)."""


class ObstacleSpec(_Strict):
    """A point obstacle (m) and the link that must keep ``safe_distance`` (m) from it."""

    name: Name
    position: Annotated[list[float], Field(min_length=2, max_length=3)]
    link: str
    safe_distance: PositiveFloat
    clear_distance: PositiveFloat | None = None   # guard leaves above it; default CLEAR_RATIO × safe_distance
    system: Name
    state: Name
    chain: bool = False                 # reconfiguration: add the obstacle chain o while the guard holds
    clearing_time: PositiveFloat = 1.0  # s for the imposed distance ρ to ramp out past clear_distance
    protect_distance: PositiveFloat | None = None  # m the link must never come closer than (< safe_distance)

    @model_validator(mode="after")
    def _hysteresis(self) -> "ObstacleSpec":
        if self.clear_distance is not None and self.clear_distance <= self.safe_distance:
            raise ValueError(f"clear_distance {self.clear_distance} m must exceed safe_distance "
                             f"{self.safe_distance} m (hysteresis)")
        if self.protect_distance is not None and self.protect_distance >= self.safe_distance:
            raise ValueError(f"protect_distance {self.protect_distance} m must be below safe_distance "
                             f"{self.safe_distance} m (the guard acts before the protected distance)")
        return self

    @property
    def leave_distance(self) -> float:
        """Distance (m) above which the obstacle guard clears."""
        return CLEAR_RATIO * self.safe_distance if self.clear_distance is None else self.clear_distance

    @property
    def chain_name(self) -> str:
        """Name of the obstacle chain o this obstacle adds (with ``chain: true``)."""
        return f"o_{self.name}"

    def chain_variables(self, order: int) -> tuple[str, ...]:
        """Scenario names of the obstacle chain's joints, ``<name>_<joint>`` (``<name>_rho`` is the distance)."""
        return tuple(f"{self.name}_{joint}" for joint in template("obstacle", order).names)

    @property
    def clearing_target(self) -> float:
        """Distance (m) the imposed ρ ramps to: past ``clear_distance`` by 1 % of the hysteresis band,
        so that the guard clears once the ramp is done."""
        return self.leave_distance + 0.01 * (self.leave_distance - self.safe_distance)


class PlantSpec(_Strict):
    """The simulated plant the sim node runs (``uvms_sim``).

    ``kinematic``: the joints follow their references (optionally with the sim
    node's lags and rate limits). ``dynamic``: rigid-body dynamics with
    hydrodynamics, thrusters and low-level controllers (``uvms_sim.dynamics``),
    with the parameter file ``file`` (relative to the scenario; default the
    BlueROV2 Heavy set) and ``parameters`` overriding its keys; ``uvms_sim``
    validates those when it builds the plant.
    """

    model: Literal["kinematic", "dynamic"] = "kinematic"
    file: Annotated[str, Field(min_length=1)] | None = None
    parameters: dict[str, Any] = Field(default_factory=dict)


class ScenarioSpec(_Strict):
    """Root of a scenario file (schema version 1)."""

    version: Literal[1]
    name: Annotated[str, Field(min_length=1, max_length=200)]
    description: str = ""
    screw_system: Literal["planar", "spatial"]
    time: TimeSpec
    chains: Annotated[list[ChainSpec], Field(min_length=1)]
    systems: Annotated[dict[Name, SystemSpec], Field(min_length=1)]
    primary: list[Name] = Field(default_factory=list)
    task: dict[Name, Generator] = Field(default_factory=dict)
    clik_gains: dict[Name, Annotated[float, Field(ge=0.0)]] = Field(default_factory=dict)
    events: list[EventSpec] = Field(default_factory=list)
    faults: list[FaultSpec] = Field(default_factory=list)
    joins: list[JoinSpec] = Field(default_factory=list)
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    plant: PlantSpec = Field(default_factory=PlantSpec)


# --------------------------------------------------------------------------- cross-reference checks


class _Problem(Exception):
    """One cross-reference problem at a key path (turned into a ScenarioError)."""

    def __init__(self, key_path: KeyPath, reason: str) -> None:
        super().__init__(reason)
        self.key_path = key_path
        self.reason = reason


def _link_chain(link: str) -> str:
    """Chain named by a link spec ``world`` | ``<chain>`` | ``<chain>:<k>``."""
    return link.partition(":")[0]


def _check_link(link: str, known_chains: Iterable[str], key_path: KeyPath) -> None:
    chain, sep, index = link.partition(":")
    if link != WORLD and chain not in known_chains:
        raise _Problem(key_path, f"link {link!r} names no earlier chain (known: {sorted(known_chains)}, or 'world')")
    if sep and not re.fullmatch(r"\d+", index):
        raise _Problem(key_path, f"link index in {link!r} must be a non-negative integer")


def _check_references(spec: ScenarioSpec) -> None:
    """Every name a scenario uses must exist, once."""
    chains: list[str] = []
    variables: dict[str, str] = {}
    for i, chain in enumerate(spec.chains):
        if chain.name in chains or chain.name == WORLD:
            raise _Problem(("chains", i, "name"), f"duplicate chain name {chain.name!r}")
        _check_link(chain.base, chains, ("chains", i, "base"))
        if chain.end is not None:
            _check_link(chain.end, chains, ("chains", i, "end"))
        for j, variable in enumerate(chain.variables):
            if variable in variables:
                raise _Problem(("chains", i, "variables", j),
                               f"variable {variable!r} already belongs to chain {variables[variable]!r}")
            variables[variable] = chain.name
        chains.append(chain.name)

    def known_variable(name: str, key_path: KeyPath) -> None:
        if name not in variables:
            raise _Problem(key_path, f"unknown variable {name!r} (not a variable of any chain)")

    def known_state(system: str, state: str, key_path: KeyPath) -> None:
        if system not in spec.systems:
            raise _Problem(key_path[:-1] + ("system",), f"unknown system {system!r} (systems: {sorted(spec.systems)})")
        if state not in spec.systems[system].states:
            raise _Problem(key_path, f"unknown operating state {state!r} of {system} "
                           f"(states: {sorted(spec.systems[system].states)})")

    def has_generator(names: list[str], key_path: KeyPath) -> None:
        missing = [v for v in names if v not in spec.task and not _held_by_event(spec, v)]
        if missing:
            raise _Problem(key_path, f"primary variables without a task generator: {missing}")

    for variable in spec.task:
        known_variable(variable, ("task", variable))
    for k, variable in enumerate(spec.primary):
        known_variable(variable, ("primary", k))
    has_generator(spec.primary, ("primary",))
    for system, members in spec.systems.items():
        for key, name in [("vehicle", members.vehicle), *(("arms", arm) for arm in members.arms)]:
            if name not in chains:
                raise _Problem(("systems", system, key), f"unknown chain {name!r}")
        own = {v for chain in spec.chains if chain.name in (members.vehicle, *members.arms) for v in chain.variables}
        for state, partition in members.states.items():
            where = ("systems", system, "states", state)
            for k, variable in enumerate(partition.primary):
                known_variable(variable, (*where, "primary", k))
                if variable not in own:
                    raise _Problem((*where, "primary", k), f"{variable!r} is not a variable of {system}'s chains")
            if len(set(partition.primary)) != len(partition.primary):
                raise _Problem((*where, "primary"), "a variable is listed twice")
            for variable in partition.weights:
                known_variable(variable, (*where, "weights", variable))
                if variable in partition.primary or variable in spec.primary:
                    raise _Problem((*where, "weights", variable),
                                   f"{variable!r} is primary in this state; weights apply to secondary variables")
            has_generator(partition.primary, (*where, "primary"))
        known_state(system, members.initial_state, ("systems", system, "initial_state"))
    joining = {v for join in spec.joins for v in join.grasp.variables}  # grasp chains added at run time
    for variable in spec.clik_gains:
        if variable not in joining:
            known_variable(variable, ("clik_gains", variable))
    arms = {arm for members in spec.systems.values() for arm in members.arms}
    for i, event in enumerate(spec.events):
        known_state(event.system, event.state, ("events", i, "state"))
        if event.enter.variable is not None:
            known_variable(event.enter.variable, ("events", i, "enter", "variable"))
        elif event.enter.measure == "limit_margin":
            known_variable(str(event.enter.of), ("events", i, "enter", "of"))
        elif event.enter.of not in chains or event.enter.of not in arms:
            raise _Problem(("events", i, "enter", "of"),
                           f"{event.enter.measure} is a measure of an arm chain; {event.enter.of!r} is not one "
                           f"(arms: {sorted(arms)})")
        if event.ramp is not None:
            known_variable(event.ramp.variable, ("events", i, "ramp", "variable"))
    for i, fault in enumerate(spec.faults):
        known_variable(fault.lock, ("faults", i, "lock"))
        known_state(fault.system, fault.state, ("faults", i, "state"))
        if fault.at > spec.time.duration:
            raise _Problem(("faults", i, "at"), f"fault at {fault.at} s is after the end of the run ({spec.time.duration} s)")
    for i, obstacle in enumerate(spec.obstacles):
        _check_link(obstacle.link, chains, ("obstacles", i, "link"))
        known_state(obstacle.system, obstacle.state, ("obstacles", i, "state"))
        if obstacle.chain:
            order = 3 if spec.screw_system == "planar" else 6
            clash = sorted(set(obstacle.chain_variables(order)) & set(variables))
            if obstacle.chain_name in chains or clash:
                raise _Problem(("obstacles", i, "name"), f"obstacle chain {obstacle.chain_name!r} or its variables "
                               f"{clash or list(obstacle.chain_variables(order))} clash with the scenario's chains")


    order = 3 if spec.screw_system == "planar" else 6
    added = set()
    for i, join in enumerate(spec.joins):
        known_state(join.system, join.state, ("joins", i, "state"))
        for key in ("base", "end"):
            _check_link(getattr(join.grasp, key), chains, ("joins", i, "grasp", key))
        if join.grasp.name in chains or join.grasp.name in added:
            raise _Problem(("joins", i, "grasp", "name"), f"chain name {join.grasp.name!r} is already used")
        if len(join.grasp.variables) != order:
            raise _Problem(("joins", i, "grasp", "variables"), f"a grasp chain has {order} joints in a "
                           f"{spec.screw_system} scene, got {len(join.grasp.variables)} names")
        clash = sorted(set(join.grasp.variables) & set(variables))
        if clash:
            raise _Problem(("joins", i, "grasp", "variables"), f"variables {clash} already belong to chains")
        for key, when in (("at", join.at), ("leave_at", join.leave_at)):
            if when is not None and when > spec.time.duration:
                raise _Problem(("joins", i, key), f"{key} {when} s is after the end of the run ({spec.time.duration} s)")
        added.add(join.grasp.name)


def _held_by_event(spec: ScenarioSpec, variable: str) -> bool:
    """Variables an event ramps or a fault locks get their generator from that event."""
    return any(e.ramp is not None and e.ramp.variable == variable for e in spec.events) or any(
        f.lock == variable for f in spec.faults
    )


# --------------------------------------------------------------------------- chain library and typed params


@dataclass(frozen=True)
class ResolvedChain:
    """A chain of the scenario with its library entry applied and its parameters typed."""

    spec: ChainSpec
    type: str
    params: _Strict
    limits: dict[str, list[float]]

    @property
    def name(self) -> str:
        """The chain's name in the scene."""
        return self.spec.name

    @property
    def virtual(self) -> bool:
        """Virtual chains (task, grasp, obstacle) carry no hardware joints."""
        return self.type in VIRTUAL_CHAIN_TYPES


class LibraryEntry(_Strict):
    """A reusable chain of ``config/chains/<name>.yaml``: type, parameters, joint limits by joint index."""

    description: str = ""
    type: Literal[tuple(CHAIN_PARAMS)]  # type: ignore[valid-type]
    params: dict[str, Any] = Field(default_factory=dict)
    limits: list[Annotated[list[float], Field(min_length=2, max_length=2)]] | None = None


def default_library_dirs(scenario_file: Path) -> list[Path]:
    """Where a scenario's ``library:`` chains are looked up: ``chains/`` beside its folder, then beside
    it, then the suite's own bank (:func:`suite_chain_library`), so a scenario kept anywhere can use it."""
    folder = scenario_file.resolve().parent
    dirs = [folder.parent / "chains", folder / "chains"]
    bank = suite_chain_library()
    return dirs + ([bank] if bank is not None and bank not in dirs else [])


def suite_chain_library() -> Path | None:
    """The suite's bank of chains: ``share/uvms_core/chains`` of the installed package, else
    ``config/chains`` of the source tree this module is in (None when neither exists)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        installed = Path(get_package_share_directory("uvms_core")) / "chains"
    except (PackageNotFoundError, OSError):  # not installed, or no ROS environment at all
        installed = None
    source = Path(__file__).resolve().parents[4] / "config" / "chains"
    return next((d for d in (installed, source) if d is not None and d.is_dir()), None)


def _library_entry(name: str, dirs: Iterable[Path], key_path: KeyPath) -> tuple[LibraryEntry, Path]:
    searched = []
    for folder in dirs:
        path = folder / f"{name}.yaml"
        searched.append(str(folder))
        if path.is_file():
            try:
                data = yaml.load(path.read_text(encoding="utf-8"), Loader=_UniqueKeyLoader)  # noqa: S506
                return LibraryEntry.model_validate(data), path
            except (yaml.YAMLError, ValidationError) as error:
                raise _Problem(key_path, f"library chain {name!r} ({path}) is malformed: {error}") from None
    raise _Problem(key_path, f"no library chain {name!r} in {searched}")


def _expected_dof(chain_type: str, params: _Strict, order: int) -> int | None:
    """Number of variables a chain type has (None: known only once the URDF is read)."""
    if chain_type in FIXED_DOF:
        return FIXED_DOF[chain_type]
    if chain_type in VIRTUAL_CHAIN_TYPES:
        return order
    if isinstance(params, _SerialParams):
        return params.link_count()
    return None


def _resolve_chains(spec: ScenarioSpec, library_dirs: list[Path]) -> list[ResolvedChain]:
    order = 3 if spec.screw_system == "planar" else 6
    closed_on = {_link_chain(c.base) for c in spec.chains if c.end is not None}
    resolved = []
    for i, chain in enumerate(spec.chains):
        limits = dict(chain.limits)
        if chain.library is not None:
            entry, _ = _library_entry(chain.library, library_dirs, ("chains", i, "library"))
            chain_type = entry.type
            params_data = {**entry.params, **chain.params}
            if entry.limits is not None:
                if len(entry.limits) != len(chain.variables):
                    raise _Problem(("chains", i, "variables"), f"library chain {chain.library!r} has "
                                   f"{len(entry.limits)} joints but {len(chain.variables)} variables are named")
                limits = {**dict(zip(chain.variables, entry.limits)), **limits}
        else:
            chain_type, params_data = str(chain.type), chain.params
        try:
            params = CHAIN_PARAMS[chain_type].model_validate(params_data)
        except ValidationError as error:
            sub_path, reason = _pydantic_problem(error.errors()[0], params_data)
            raise _Problem(("chains", i, "params", *sub_path), f"{reason} (chain type {chain_type})") from None
        dof = _expected_dof(chain_type, params, order)
        if dof is not None and dof != len(chain.variables):
            raise _Problem(("chains", i, "variables"),
                           f"a {chain_type} chain has {dof} variables here, {len(chain.variables)} are named")
        if chain_type in VIRTUAL_CHAIN_TYPES and chain.end is None and chain.name not in closed_on:
            raise _Problem(("chains", i, "end"), f"virtual chain {chain.name!r} leads nowhere: give 'end' to close "
                           "a circuit, or base a closing chain (e.g. a grasp) on it")
        if spec.screw_system == "planar" and (chain.mount.z, chain.mount.roll, chain.mount.pitch) != (0.0, 0.0, 0.0):
            raise _Problem(("chains", i, "mount"), "a planar scene's mounts have only x, y and yaw")
        resolved.append(ResolvedChain(chain, chain_type, params, limits))
    return resolved


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the file's content and its chains resolved against the library."""

    spec: ScenarioSpec
    chains: list[ResolvedChain]
    file: str

    @property
    def order(self) -> int:
        """λ, the order of the screw system: 3 planar, 6 spatial."""
        return 3 if self.spec.screw_system == "planar" else 6

    def variables(self) -> list[str]:
        """Every chain variable, in composition order (the columns of N)."""
        return [v for chain in self.chains for v in chain.spec.variables]

    def hardware_variables(self) -> list[str]:
        """The variables of the vehicles and arms (not of virtual chains), in composition order: the
        joints a plant measures and takes references for."""
        return [v for chain in self.chains if not chain.virtual for v in chain.spec.variables]

    def initial_states(self) -> dict[str, str]:
        """The initial operating state of every system."""
        return {name: system.initial_state for name, system in self.spec.systems.items()}

    def partition(self, states: Mapping[str, str]) -> tuple[list[str], dict[str, float]]:
        """Primary variables (column order) and weights when each system is in ``states[system]``.

        The scenario's ``primary`` list plus each system's state's primary variables;
        the states' weights merged (systems do not share variables).
        """
        chosen = set(self.spec.primary)
        weights: dict[str, float] = {}
        for system, state in states.items():
            spec = self.spec.systems[system].states[state]
            chosen.update(spec.primary)
            weights.update(spec.weights)
        return [v for v in self.variables() if v in chosen], weights


# --------------------------------------------------------------------------- loading


def _pydantic_problem(error: dict[str, Any], data: Any) -> tuple[KeyPath, str]:
    """Key path (only keys that exist in the document) and reason of one pydantic error."""
    path: list[str | int] = []
    node = data
    for key in error["loc"]:
        if isinstance(node, dict) and key in node:
            node = node[key]
            path.append(key)
        elif isinstance(node, list) and isinstance(key, int) and 0 <= key < len(node):
            node = node[key]
            path.append(key)
        elif error["type"] == "missing" and key == error["loc"][-1]:
            path.append(key)
            break
        # other loc entries are union tags or validator names, not document keys
    reason = error["msg"].removeprefix("Value error, ")
    if error["type"] == "missing":
        reason = f"missing required key {error['loc'][-1]!r}"
    elif error["type"] == "extra_forbidden":
        reason = f"unknown key {error['loc'][-1]!r}"
    elif "input" in error and error["type"] not in ("model_type", "dict_type"):
        reason = f"{reason} (got {error['input']!r})"
    return tuple(path), reason


# Where a key path of the merged document is written: (depth of the deepest
# prefix found, file, line). The deepest match wins; a file beats its base on ties.
Locator = Callable[[KeyPath], tuple[int, str, int | None]]


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except OSError as error:
        raise ScenarioError(str(path), (), f"cannot read the file: {error.strerror}") from None
    except UnicodeDecodeError as error:
        raise ScenarioError(str(path), (), f"not UTF-8 text: {error.reason} at byte {error.start}") from None


def _deepest_line(lines: dict[KeyPath, int], key_path: KeyPath) -> tuple[int, int | None]:
    """(depth, line) of the deepest prefix of ``key_path`` present in ``lines``."""
    for end in range(len(key_path), -1, -1):
        if key_path[:end] in lines:
            return end, lines[key_path[:end]]
    return -1, None


def _deep_merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """Mappings merge key by key; lists and scalars of ``override`` replace the base's."""
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _deep_merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def _document(text: str, file: str, ancestors: frozenset[Path]) -> tuple[dict[str, Any], Locator]:
    """The data of a scenario file with its ``extends`` chain applied, and where each key came from.

    ``extends: <path>`` (relative to the file's folder) names a base scenario;
    the file's keys are merged over the base's (:func:`_deep_merge`).
    """
    try:
        node = yaml.compose(text, Loader=_UniqueKeyLoader)
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        line = None if mark is None else mark.line + 1
        raise ScenarioError(file, (), f"not valid YAML: {error.problem or error}", line) from None
    except yaml.YAMLError as error:
        raise ScenarioError(file, (), f"not valid YAML: {error}") from None
    if not isinstance(data, dict):
        raise ScenarioError(file, (), f"a scenario is a mapping of keys, got {type(data).__name__}")
    lines = _line_index(node) if node is not None else {}

    def own(key_path: KeyPath) -> tuple[int, str, int | None]:
        depth, line = _deepest_line(lines, key_path)
        return depth, file, line

    parent = data.pop("extends", None)
    if parent is None:
        return data, own
    if not isinstance(parent, str) or not parent:
        raise ScenarioError(file, ("extends",), "extends names a scenario file path", lines.get(("extends",)))
    parent_path = (Path(file).parent / parent).resolve()
    if parent_path in ancestors:
        raise ScenarioError(file, ("extends",), f"{parent} extends this file again (a cycle)", lines.get(("extends",)))
    try:
        parent_text = _read_text(parent_path)
    except ScenarioError as error:
        raise ScenarioError(file, ("extends",), f"base scenario {parent}: {error.reason}", lines.get(("extends",))) from None
    base, base_locate = _document(parent_text, str(parent_path), ancestors | {parent_path})

    def locate(key_path: KeyPath) -> tuple[int, str, int | None]:
        mine, inherited = own(key_path), base_locate(key_path)
        return mine if mine[0] >= inherited[0] else inherited

    return _deep_merge(base, data), locate


def parse_scenario(text: str, file: str = "<string>", library_dirs: list[Path] | None = None) -> Scenario:
    """Parse and validate scenario YAML ``text``.

    ``file`` names it in errors and anchors a relative ``extends``;
    ``library_dirs`` are searched for ``library:`` chains.
    """
    data, locate = _document(text, file, frozenset({Path(file).resolve()}))
    try:
        spec = ScenarioSpec.model_validate(data)
    except ValidationError as error:
        key_path, reason = _pydantic_problem(error.errors()[0], data)
        _, where, line = locate(key_path)
        raise ScenarioError(where, key_path, reason, line) from None
    try:
        chains = _resolve_chains(spec, library_dirs or [])
        _check_references(spec)
    except _Problem as problem:
        _, where, line = locate(problem.key_path)
        raise ScenarioError(where, problem.key_path, problem.reason, line) from None
    return Scenario(spec, chains, file)


DEFAULT_SCENARIO = "package://uvms_core/scenarios/7.1.1.yaml"


def resolve_scenario_file(spec: str) -> Path:
    """The file a node's ``scenario`` parameter names: ``package://<package>/<path>`` under the
    package's installed share folder (``uvms_core`` installs ``config/scenarios`` and
    ``config/chains`` as ``scenarios/`` and ``chains/``), or a path (relative to the working directory)."""
    if not spec.startswith("package://"):
        return Path(spec)
    package, _, relative = spec[len("package://"):].partition("/")
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        return Path(get_package_share_directory(package)) / relative
    except PackageNotFoundError:
        raise ScenarioError(spec, (), f"package {package!r} is not installed (source the workspace)") from None


def load_scenario(path: str | Path, library_dirs: list[Path] | None = None) -> Scenario:
    """Read and validate the scenario file at ``path`` (library: :func:`default_library_dirs`)."""
    path = Path(path)
    dirs = default_library_dirs(path) if library_dirs is None else library_dirs
    return parse_scenario(_read_text(path), str(path), dirs)
