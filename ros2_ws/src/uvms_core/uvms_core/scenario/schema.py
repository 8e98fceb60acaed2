"""Schema of a scenario file (version 1): pydantic models of every node, strict and frozen.

The root is :class:`ScenarioSpec`; the event, fault, join and obstacle nodes are in
:mod:`uvms_core.scenario.events`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import Field, model_validator

from .base import WORLD, Name, PositiveFloat, _Strict
from .events import EventSpec, FaultSpec, JoinSpec, ObstacleSpec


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
            raise ValueError("give exactly one of 'type' (a chain type) or 'library' (a chain of the chain library)")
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


class BoundsSpec(_Strict):
    """Largest errors a completed run may show and still count as ``run complete`` (``run_suite``).

    ``task``: max over the ticks of guidance's task error ‖wrap(q_d − q_a)‖ over the primaries (m or
    rad, one norm); ``closure``: max of guidance's closure residual from position kinematics (m or
    rad). The defaults hold every shipped scenario on the kinematic plant with a margin of 20 or more
    (its largest: 4.3e-4 task error and 4.2e-4 closure residual, §7.3.2).
    """

    task: PositiveFloat = 0.02
    closure: PositiveFloat = 0.01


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
    bounds: BoundsSpec = Field(default_factory=BoundsSpec)
