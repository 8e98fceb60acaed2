"""The thesis's mobile episodes and the joints that show them, for the switching tests."""

from __future__ import annotations

from typing import Sequence

import numpy as np

THESIS_EPISODES = {  # thesis §7.1.2 and §7.3.2: (system, start s, end s) of every mobile episode
    "7.1.2b-hybrid": [("uvms1", 7.0, 7.75)],
    "7.3.2": [("uvms2", 17.81, 20.24), ("uvms2", 25.66, 28.09), ("uvms1", 31.32, 33.76)],
}
VEHICLE_JOINTS = {  # the vehicle joints an operating state makes secondary (7.1.2b's yaw stays primary)
    ("7.1.2b-hybrid", "uvms1"): ["q_v1", "q_v2"],
    ("7.3.2", "uvms1"): ["q_v1_1", "q_v1_2", "q_v1_3"],
    ("7.3.2", "uvms2"): ["q_v2_1", "q_v2_2", "q_v2_3"],
}
EPISODE_TOLERANCE = 0.1  # s


def elbows(names: Sequence[str]) -> list[str]:
    """The elbows q_m2 / q_m<i>_2 of the §7.1 planar arms (the thesis's singularity is at 0)."""
    return [v for v in names if v == "q_m2" or (v.startswith("q_m") and v.endswith("_2"))]


def within_thesis_episodes(name: str, system: str, moving: list[tuple[float, float]]) -> bool:
    """Whether the vehicle motion intervals of ``system`` are the thesis's episodes, each within
    EPISODE_TOLERANCE of an episode's start and end."""
    thesis = [(a, b) for s, a, b in THESIS_EPISODES[name] if s == system]
    return len(moving) == len(thesis) and all(
        a - EPISODE_TOLERANCE <= start and end <= b + EPISODE_TOLERANCE for (start, end), (a, b) in zip(moving, thesis))


def elbow_distance(q_v1: np.ndarray, q_v2: np.ndarray, q_v3: np.ndarray, q_m1: np.ndarray, point: Sequence[float],
                   mount_x: float = 2.65, link: float = 2.0) -> np.ndarray:
    """Distance (m) from the §7.1 arm's elbow (the end of link m1:1) to ``point``, by the thesis's planar
    forward kinematics (C.66–C.72): the arm base ``mount_x`` ahead of the vehicle reference point, the
    elbow ``link`` further along ψ + q_m1. Arguments are arrays of joint positions (m, rad)."""
    x = q_v1 + mount_x * np.cos(q_v3) + link * np.cos(q_v3 + q_m1)
    y = q_v2 + mount_x * np.sin(q_v3) + link * np.sin(q_v3 + q_m1)
    return np.hypot(x - point[0], y - point[1])
