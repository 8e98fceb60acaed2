"""Rotations, quaternions and axis conventions of the bridge (numpy only, no rclpy).

Conventions:

- rotation matrices map coordinates in the rotated (child) frame to the parent
  frame: ``v_parent = R v_child``;
- quaternions are ROS order ``(x, y, z, w)``, unit norm, ``w >= 0`` on output;
- Euler angles are the suite's (SNAME, thesis Eq. 3.6): ``R = Rz(yaw) Ry(pitch)
  Rx(roll)``, in rad;
- world axis conventions: ``enu`` (x east, y north, z up: the suite's default,
  ROS REP 103, MAVROS ``map``) and ``ned`` (x north, y east, z down: ArduSub,
  MAVLink); body axis conventions: ``flu`` (x forward, y left, z up: REP 103
  ``base_link``) and ``frd`` (x forward, y right, z down: SNAME, ArduSub).

:func:`world_axes` and :func:`body_axes` give the constant proper rotation
``M`` with ``v_to = M v_from`` between two conventions of the same point
(ENU ↔ NED: x and y swapped, z negated; FLU ↔ FRD: y and z negated).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

WORLD_CONVENTIONS = ("enu", "ned")
BODY_CONVENTIONS = ("flu", "frd")

# Coordinates in the convention from coordinates in ENU (world) or FLU (body).
_FROM_ENU = {"enu": np.eye(3), "ned": np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])}
_FROM_FLU = {"flu": np.eye(3), "frd": np.diag([1.0, -1.0, -1.0])}


def world_axes(source: str, target: str) -> np.ndarray:
    """``M`` with ``v_target = M v_source`` for world conventions ``enu``/``ned`` (a proper rotation)."""
    return _FROM_ENU[target] @ _FROM_ENU[source].T


def body_axes(source: str, target: str) -> np.ndarray:
    """``M`` with ``v_target = M v_source`` for body conventions ``flu``/``frd`` (a proper rotation)."""
    return _FROM_FLU[target] @ _FROM_FLU[source].T


def rot_x(angle: float) -> np.ndarray:
    """Rotation about x by ``angle`` rad."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Rotation about y by ``angle`` rad."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation about z by ``angle`` rad."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_from_euler(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """``R = Rz(yaw) Ry(pitch) Rx(roll)`` (rad): body-to-world rotation of the suite's vehicle chain."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def euler_from_rotation(rotation: np.ndarray) -> tuple[float, float, float]:
    """``(yaw, pitch, roll)`` in rad with ``R = Rz Ry Rx``; pitch in [-π/2, π/2], yaw and roll in (-π, π]."""
    r = np.asarray(rotation, dtype=float)
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if math.hypot(r[0, 0], r[1, 0]) < 1e-12:  # gimbal lock: only yaw ± roll is defined; roll := 0
        return math.atan2(-r[0, 1], r[1, 1]), pitch, 0.0
    return math.atan2(r[1, 0], r[0, 0]), pitch, math.atan2(r[2, 1], r[2, 2])


def quaternion_from_rotation(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion ``(x, y, z, w)`` with ``w >= 0`` of a rotation matrix (Shepperd's method)."""
    r = np.asarray(rotation, dtype=float)
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s
    elif r[0, 0] >= r[1, 1] and r[0, 0] >= r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s, (r[2, 1] - r[1, 2]) / s
    elif r[1, 1] >= r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s, (r[0, 2] - r[2, 0]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s, (r[1, 0] - r[0, 1]) / s
    x, y, z, w = q
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    sign = -1.0 if w < 0.0 else 1.0
    return sign * x / norm, sign * y / norm, sign * z / norm, sign * w / norm


def rotation_from_quaternion(quaternion: Sequence[float]) -> np.ndarray:
    """Rotation matrix of the quaternion ``(x, y, z, w)`` (normalised); ValueError for a zero or non-finite one."""
    x, y, z, w = (float(v) for v in quaternion)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not (math.isfinite(norm) and norm > 1e-9):
        raise ValueError(f"quaternion {tuple(quaternion)} has no orientation (norm {norm})")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def euler_rates_to_body_rates(pitch: float, roll: float, rates: Sequence[float]) -> np.ndarray:
    """Body angular velocity ``ω_b`` (rad/s, body axes) of Euler rates ``(yaw', pitch', roll')`` (rad/s).

    ``ω_b = Rxᵀ(roll) [Ryᵀ(pitch) (0, 0, yaw')ᵀ + (0, pitch', 0)ᵀ] + (roll', 0, 0)ᵀ``.
    """
    dyaw, dpitch, droll = (float(v) for v in rates)
    cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
    return np.array([droll - sp * dyaw, cr * dpitch + sr * cp * dyaw, -sr * dpitch + cr * cp * dyaw])


def body_rates_to_euler_rates(pitch: float, roll: float, omega_body: Sequence[float]) -> np.ndarray:
    """Euler rates ``(yaw', pitch', roll')`` (rad/s) of a body angular velocity (rad/s, body axes).

    Singular at pitch = ±π/2, where ``cos(pitch)`` is clamped to ±1e-9 (finite, meaningless rates).
    """
    p, q, r = (float(v) for v in omega_body)
    cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
    if abs(cp) < 1e-9:
        cp = math.copysign(1e-9, cp)
    dyaw = (sr * q + cr * r) / cp
    return np.array([dyaw, cr * q - sr * r, p + sp * dyaw])


def unwrap_near(angle: float, reference: float) -> float:
    """``angle + 2πn`` closest to ``reference`` (rad): keeps joint-like angles continuous past ±π."""
    return angle + 2.0 * math.pi * round((reference - angle) / (2.0 * math.pi))
