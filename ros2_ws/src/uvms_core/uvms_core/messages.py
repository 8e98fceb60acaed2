"""The constants of the suite's messages, mirrored once for code that does not import ROS.

``GuidanceStatus.FLAG_*`` and ``SystemOperatingState`` state codes, as the
``.msg`` files of ``uvms_msgs`` define them (``ros2_ws/src/uvms_mission/test/test_guidance_core.py``
and ``tests/system/test_architecture.py`` hold them against the generated
message classes).
"""

from __future__ import annotations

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
