"""What a run's joints say about its switches: motion intervals and velocity changes (no ROS).

These read joint positions as recorded (a bag's ``/uvms/joint_states``, or a
library run's history), not a node's belief about its state, so that the
invariants of the operating states can be checked from the outside:

* :func:`moving_intervals`: when a set of joints (a vehicle) moves, its speed
  the finite difference ``|q_{k+1} − q_k| / Δt`` of consecutive samples,
  above a threshold (default :data:`MOTION_THRESHOLD`);
* :func:`largest_velocity_change`: the largest ``|v_{k+1} − v_k|`` of any
  joint over the run, with ``v_k`` that finite difference: at a switch it is
  the velocity jump; elsewhere the acceleration times Δt.
"""

from __future__ import annotations

import numpy as np

MOTION_THRESHOLD = 1e-6
"""Speed (m/s or rad/s) above which a joint counts as moving."""


def moving_intervals(t: np.ndarray, q: np.ndarray, threshold: float = MOTION_THRESHOLD) -> list[tuple[float, float]]:
    """Intervals ``(start, end)`` (s) during which any column of ``q`` (positions at times ``t``, one row per
    sample) moves faster than ``threshold``."""
    q = np.asarray(q, float).reshape(len(t), -1)
    moving = np.abs(np.diff(q, axis=0) / np.diff(t)[:, None]).max(axis=1, initial=0.0) > threshold
    edges = np.flatnonzero(np.diff(np.concatenate(([0], moving.astype(int), [0]))))
    return [(float(t[a]), float(t[b])) for a, b in zip(edges[::2], edges[1::2])]


def largest_velocity_change(t: np.ndarray, q: np.ndarray) -> tuple[float, float]:
    """The largest ``|v_{k+1} − v_k|`` (m/s or rad/s) over every column of ``q`` and the time (s) of the
    sample between the two velocities; ``(0.0, nan)`` for fewer than three samples."""
    q = np.asarray(q, float).reshape(len(t), -1)
    if len(t) < 3:
        return 0.0, float("nan")
    velocity = np.diff(q, axis=0) / np.diff(t)[:, None]
    change = np.abs(np.diff(velocity, axis=0)).max(axis=1)
    k = int(np.argmax(change))
    return float(change[k]), float(t[k + 1])
