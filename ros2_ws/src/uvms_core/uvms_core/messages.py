"""The constants of the suite's messages, mirrored once for code that does not import ROS, and the
length check every node applies to a message's arrays before any other work, and the check of an
obstacle update.

``GuidanceStatus.FLAG_*`` and ``SystemOperatingState`` state codes, as the
``.msg`` files of ``uvms_msgs`` define them (``ros2_ws/src/uvms_mission/test/test_guidance_core.py``
and ``tests/system/test_architecture.py`` hold them against the generated
message classes).
"""

from __future__ import annotations

import math
from typing import Any, Collection, Sequence

FLAG_DAMPED = 1            # damped least squares was used (near-singular N_s)
FLAG_RANK_DEFICIENT = 2    # N_s lost rank
FLAG_HOLD = 4              # guidance held the last safe reference
FLAG_STALE_INPUT = 8       # an input topic was older than its timeout
FLAG_NONFINITE_INPUT = 16  # an input contained NaN or infinity
FLAG_INVALID_INPUT = 32    # an input was refused (joint beyond its limits, refused task-reference sample)
FLAG_GUARD_CROSSING = 64   # the planned reference reaches a value an operating state protects

STATE_CODES = {"stationary": 0, "mobile": 1, "joint_fault": 2, "avoiding": 3, "collision_avoidance": 3,
               "hold": 4, "cooperative": 5}
"""Scenario state names → ``SystemOperatingState`` constants (STATIONARY .. COOPERATIVE)."""

STATE_NAMES = {0: "stationary", 1: "mobile", 2: "joint_fault", 3: "collision_avoidance", 4: "hold", 5: "cooperative"}
"""``SystemOperatingState`` constants → their names (a scenario may name its states otherwise)."""


JOINT_STATE_ARRAYS = ("name", "position", "velocity", "effort")
"""The per-joint arrays of ``sensor_msgs/JointState``."""
TASK_REFERENCE_ARRAYS = ("name", "position", "velocity")
"""The per-variable arrays of ``uvms_msgs/TaskReference``."""
ACTIVE_CHAIN_ARRAYS = ("variable_names", "subchain_of_variable", "subchain_names", "active_subchains",
                       "primary_mask", "weights", "clik_gains", "initial_weights", "added_chain_names",
                       "added_chain_kinds", "added_chain_bases", "added_chain_ends", "added_chain_mounts")
"""The arrays of ``uvms_msgs/ActiveChain`` of at most one entry per variable (a chain has a variable
at least, and one mount pose per added chain); ``circuit_matrix`` holds one row of F per circuit."""


def oversized(msg: Any, fields: Sequence[str], limit: int, what: str = "the scene's variables") -> str:
    """Why ``msg`` is refused when an array of ``fields`` holds more than ``limit`` entries (``what``
    the limit counts), else ``""``.

    Only lengths are read, so a message with a million entries costs nothing
    more before it is refused (``limit``: the scene's variable bound,
    :func:`uvms_core.scenario.limits.variable_bound`, or its obstacles)."""
    over = [f"{field} has {len(getattr(msg, field))}" for field in fields if len(getattr(msg, field)) > limit]
    return f"{', '.join(over)} entries, more than {limit} ({what})" if over else ""


def oversized_active_chain(msg: Any, variables: int) -> str:
    """:func:`oversized` of a ``uvms_msgs/ActiveChain`` in a scene of at most ``variables`` variables."""
    return (oversized(msg, ACTIVE_CHAIN_ARRAYS, variables)
            or oversized(msg, ("circuit_matrix",), variables * variables, "the square of the scene's variables"))


ENVIRONMENT_ARRAYS = ("obstacle_names", "obstacle_positions")
"""The per-obstacle arrays of ``uvms_msgs/Environment``."""


def environment_problem(msg: Any, known: Collection[str]) -> tuple[str, dict[str, list[float]]]:
    """Why a ``uvms_msgs/Environment`` is refused in a scene of the obstacles ``known`` (``""`` when it is
    not), and its obstacle positions by name (m; empty when refused).

    One with more obstacles than the scene's is refused before its points are read."""
    problem = oversized(msg, ENVIRONMENT_ARRAYS, len(known), "the scenario's obstacles")
    if problem:
        return problem, {}
    names = list(msg.obstacle_names)
    points = [[p.x, p.y, p.z] for p in msg.obstacle_positions]
    problem = (f"{len(points)} positions for {len(names)} obstacles (one each)" if len(points) != len(names) else
               f"unknown obstacles {sorted(set(names) - set(known))} (scenario: {sorted(known)})"
               if not set(names) <= set(known) else
               "positions are not finite" if not all(math.isfinite(c) for p in points for c in p) else "")
    return (problem, {}) if problem else ("", dict(zip(names, points)))
