"""The resource limits of a scenario, in one place, and the check of a validated scenario against them.

Every limit is a named constant; ``docs/limits.md`` lists them with their
values. They bound what a scenario file can make a process allocate before
any node starts: bytes read, YAML nodes built, ticks tabulated, variables and
joints of the scene, and the magnitude of every number. Every scenario the
suite ships is well inside them. A violation is a one-line
:class:`~uvms_core.scenario.errors.ScenarioError` naming the file, the key
and the limit (its constant's name and value).

File limits are applied where files are read (:mod:`.files`, the loader and
:mod:`uvms_core.scene_builder`); :func:`check_limits` checks the counts and
numbers of a validated scenario.
"""

from __future__ import annotations

import math
from typing import Any

from .errors import KeyPath, _Problem

# -- files ------------------------------------------------------------------------------------------
MAX_SCENARIO_BYTES = 1 << 20
"""Bytes of a scenario file, of each file it ``extends`` and of a chain-library file (1 MiB)."""
MAX_URDF_BYTES = 4 << 20
"""Bytes of a URDF file (4 MiB; the largest of example-robot-data is 0.2 MiB)."""
MAX_URDF_JOINTS = 128
"""``<joint>`` elements of a URDF file, counted from its XML before Pinocchio builds the model
(Pinocchio builds every joint of the file, not only those between the chain's links)."""
MAX_EXTENDS_DEPTH = 8
"""Files in one ``extends`` chain, the scenario itself included."""

# -- YAML -------------------------------------------------------------------------------------------
MAX_YAML_NODES = 100_000
"""Nodes (scalars, sequences, mappings) of one YAML document with every alias expanded: an alias
counts its anchor's whole subtree each time it is used, so an alias bomb stops at this count."""
MAX_YAML_DEPTH = 64
"""Nesting depth of sequences and mappings in one YAML document."""

# -- time -------------------------------------------------------------------------------------------
MAX_DURATION = 86_400.0
"""s: the longest ``time.duration`` (one day), and the bound of every time in the file
(waypoint times, fault and join times, ramp and clearing durations)."""
MAX_TICKS = 1_000_000
"""Steps of a run, ``time.duration / time.step`` (e.g. 10 000 s at 10 ms). The mission tabulates
the task on the tick grid: 16 bytes per tick and primary variable."""

# -- counts -----------------------------------------------------------------------------------------
MAX_CHAINS = 64
"""Chains of ``chains``."""
MAX_VARIABLES = 128
"""Variables of the scene: every chain's, plus the grasp chains of ``joins`` and the obstacle
chains of ``obstacles`` (``chain: true``) that runs may add. Message arrays are bounded by the
scenario's own count (:func:`variable_bound`)."""
MAX_OBSTACLES = 64
"""Entries of ``obstacles``."""
MAX_EVENTS = 64
"""Entries of each of ``events``, ``faults`` and ``joins``."""
MAX_WAYPOINTS = 10_000
"""Waypoints (``times``) of one task generator or segment."""

# -- magnitudes -------------------------------------------------------------------------------------
MAX_COORDINATE = 10_000.0
"""m or rad: the bound of every position, length, distance, angle and threshold of the file
(mounts, initial values, joint limits, task positions, obstacle positions, DH rows, guards)."""
MAX_CLIK_GAIN = 1_000.0
"""1/s: the largest ``clik_gains`` entry (a closed-loop time constant of 1 ms)."""
WEIGHT_RANGE = (1e-6, 1e6)
"""The range of every pseudo-inverse weight (``weights`` of a state): ratios up to 1e12."""
MAX_ACCELERATION = 10_000.0
"""m/s² or rad/s²: the largest ``handover.max_acceleration``."""

_TIME_KEYS = frozenset({"step", "duration", "times", "at", "leave_at", "clearing_time"})


def _limit_problem(key_path: KeyPath, what: str, limit: str) -> _Problem:
    return _Problem(key_path, f"{what}, beyond the limit {limit}")


def _check_numbers(key_path: KeyPath, value: Any, bound: str) -> None:
    """Every number under ``value`` within the bound its key selects (time, gain, weight, coordinate)."""
    if isinstance(value, dict):
        for key, item in value.items():
            child = bound
            if key in _TIME_KEYS:
                child = "time"
            elif key in ("clik_gains", "weights", "max_acceleration"):
                child = key
            _check_numbers((*key_path, key), item, child)
    elif isinstance(value, (list, tuple)):
        for index, item in enumerate(value):
            _check_numbers((*key_path, index), item, bound)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        _check_number(key_path, float(value) if abs(value) < 2.0 ** 1000 else math.inf, bound)


def _check_number(key_path: KeyPath, value: float, bound: str) -> None:
    if bound == "time" and not abs(value) <= MAX_DURATION:
        raise _limit_problem(key_path, f"time {value:g} s", f"±{MAX_DURATION:g} s (MAX_DURATION)")
    if bound == "clik_gains" and not value <= MAX_CLIK_GAIN:
        raise _limit_problem(key_path, f"CLIK gain {value:g} 1/s", f"{MAX_CLIK_GAIN:g} 1/s (MAX_CLIK_GAIN)")
    if bound == "weights" and not WEIGHT_RANGE[0] <= value <= WEIGHT_RANGE[1]:
        raise _limit_problem(key_path, f"weight {value:g}",
                             f"range [{WEIGHT_RANGE[0]:g}, {WEIGHT_RANGE[1]:g}] (WEIGHT_RANGE)")
    if bound == "max_acceleration" and not value <= MAX_ACCELERATION:
        raise _limit_problem(key_path, f"acceleration {value:g} m/s² or rad/s²",
                             f"{MAX_ACCELERATION:g} (MAX_ACCELERATION)")
    if bound == "coordinate" and not abs(value) <= MAX_COORDINATE:
        raise _limit_problem(key_path, f"{value:g} m or rad", f"±{MAX_COORDINATE:g} m or rad (MAX_COORDINATE)")


def _check_count(key_path: KeyPath, what: str, count: int, limit: int, name: str) -> None:
    if count > limit:
        raise _limit_problem(key_path, f"{count} {what}", f"of {limit} ({name})")


def variable_bound(spec: Any) -> int:
    """The most variables the scene of ``spec`` (a :class:`~.schema.ScenarioSpec`) can hold at once:
    its chains' plus those of every grasp chain it may join and obstacle chain it may add."""
    order = 3 if spec.screw_system == "planar" else 6
    return (sum(len(chain.variables) for chain in spec.chains)
            + sum(len(join.grasp.variables) for join in spec.joins)
            + sum(len(obstacle.chain_variables(order)) for obstacle in spec.obstacles if obstacle.chain))


def check_limits(spec: Any, chains: list[Any]) -> None:
    """``spec`` (a validated :class:`~.schema.ScenarioSpec`) and its resolved ``chains`` within the
    limits of this module; a :class:`~.errors._Problem` at the key of the first violation."""
    time = spec.time
    if not time.duration <= MAX_DURATION:
        raise _limit_problem(("time", "duration"), f"duration {time.duration:g} s",
                             f"{MAX_DURATION:g} s (MAX_DURATION)")
    ticks = time.duration / time.step
    if not ticks <= MAX_TICKS:
        raise _limit_problem(("time", "step"), f"duration {time.duration:g} s / step {time.step:g} s = {ticks:.3g} "
                             "ticks", f"of {MAX_TICKS} ticks (MAX_TICKS)")
    _check_count(("chains",), "chains", len(spec.chains), MAX_CHAINS, "MAX_CHAINS")
    _check_count(("chains",), "variables", variable_bound(spec), MAX_VARIABLES, "MAX_VARIABLES")
    _check_count(("obstacles",), "obstacles", len(spec.obstacles), MAX_OBSTACLES, "MAX_OBSTACLES")
    for key in ("events", "faults", "joins"):
        _check_count((key,), key, len(getattr(spec, key)), MAX_EVENTS, "MAX_EVENTS")
    for variable, generator in spec.task.items():
        segments = getattr(generator, "segments", None) or [generator]
        for segment in segments:
            _check_count(("task", variable), "waypoints", len(getattr(segment, "times", ())), MAX_WAYPOINTS,
                         "MAX_WAYPOINTS")
    for index, chain in enumerate(chains):
        data = chain.spec.model_dump(exclude={"params"})
        data["params"] = chain.params.model_dump()  # the library's parameters merged with the file's
        _check_numbers(("chains", index), data, "coordinate")
    _check_numbers((), spec.model_dump(exclude={"chains", "plant"}), "coordinate")
