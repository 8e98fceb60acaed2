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

Modules: :mod:`.schema` (with :mod:`.base` and :mod:`.events`) the pydantic
models of the file format, :mod:`.checks` the cross-reference checks,
:mod:`.library` the chain library, :mod:`.loader` reading, ``extends`` merging
and :class:`Scenario`; :mod:`.errors` and :mod:`.yaml_lines` where a problem is;
:mod:`.limits` the resource limits every scenario is held to and :mod:`.files`
the bounded reading of the files it names (``docs/limits.md``).
"""

from .base import NAME_PATTERN, SCHEMA_VERSION, WORLD, Name, PositiveFloat
from .errors import KeyPath, ScenarioError, format_key_path
from .events import (
                     CLEAR_RATIO,
                     MEASURES,
                     EventSpec,
                     FaultSpec,
                     HandoverSpec,
                     JoinGraspSpec,
                     JoinSpec,
                     ObstacleSpec,
                     ProtectSpec,
                     RampSpec,
                     Threshold,
)
from .library import LibraryEntry, ResolvedChain, default_library_dirs, suite_chain_library
from .loader import DEFAULT_SCENARIO, Locator, Scenario, load_scenario, parse_scenario, resolve_scenario_file
from .schema import (
                     CHAIN_PARAMS,
                     FIXED_DOF,
                     VIRTUAL_CHAIN_TYPES,
                     BoundsSpec,
                     ChainSpec,
                     ConstGenerator,
                     DHRow,
                     DHSerialParams,
                     Generator,
                     JointKinds,
                     Mount,
                     NoParams,
                     PlanarSerialParams,
                     PlantSpec,
                     ScenarioSpec,
                     SegmentsGenerator,
                     StateSpec,
                     SystemSpec,
                     TimeSpec,
                     UrdfParams,
                     WaypointGenerator,
)

__all__ = [
    "NAME_PATTERN", "SCHEMA_VERSION", "WORLD", "Name", "PositiveFloat", "KeyPath", "ScenarioError", "format_key_path",
    "CLEAR_RATIO", "MEASURES", "EventSpec", "FaultSpec", "HandoverSpec", "JoinGraspSpec", "JoinSpec", "ObstacleSpec",
    "ProtectSpec", "RampSpec", "Threshold", "LibraryEntry", "ResolvedChain", "default_library_dirs",
    "suite_chain_library", "DEFAULT_SCENARIO", "Locator", "Scenario", "load_scenario", "parse_scenario",
    "resolve_scenario_file", "CHAIN_PARAMS", "FIXED_DOF", "VIRTUAL_CHAIN_TYPES", "ChainSpec", "ConstGenerator", "DHRow",
    "DHSerialParams", "Generator", "JointKinds", "Mount", "NoParams", "PlanarSerialParams", "PlantSpec", "ScenarioSpec",
    "SegmentsGenerator", "StateSpec", "SystemSpec", "TimeSpec", "UrdfParams", "WaypointGenerator", "BoundsSpec",
]
