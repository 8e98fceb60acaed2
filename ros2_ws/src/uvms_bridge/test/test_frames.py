"""Rotations, quaternions and axis conventions against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms_bridge.frames import (
    body_axes,
    body_rates_to_euler_rates,
    euler_from_rotation,
    euler_rates_to_body_rates,
    quaternion_from_rotation,
    rot_z,
    rotation_from_euler,
    rotation_from_quaternion,
    unwrap_near,
    world_axes,
)

H = math.sqrt(0.5)


def test_enu_to_ned_swaps_x_y_and_negates_z() -> None:
    assert world_axes("enu", "ned") @ np.array([1.0, 2.0, 3.0]) == pytest.approx([2.0, 1.0, -3.0])
    assert world_axes("ned", "enu") @ np.array([2.0, 1.0, -3.0]) == pytest.approx([1.0, 2.0, 3.0])
    assert world_axes("ned", "ned") == pytest.approx(np.eye(3))
    assert np.linalg.det(world_axes("enu", "ned")) == pytest.approx(1.0)  # a proper rotation: quaternions apply


def test_flu_to_frd_negates_y_and_z() -> None:
    assert body_axes("flu", "frd") @ np.array([1.0, 2.0, 3.0]) == pytest.approx([1.0, -2.0, -3.0])
    assert np.linalg.det(body_axes("frd", "flu")) == pytest.approx(1.0)


@pytest.mark.parametrize(("rotation", "quaternion"), [
    (np.eye(3), (0.0, 0.0, 0.0, 1.0)),
    (rot_z(math.pi / 2), (0.0, 0.0, H, H)),                                   # 90° about z
    (np.diag([1.0, -1.0, -1.0]), (1.0, 0.0, 0.0, 0.0)),                      # 180° about x (FLU -> FRD)
    (np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]), (H, H, 0.0, 0.0)),  # ENU <-> NED
    (rotation_from_euler(0.0, math.pi / 2, 0.0), (0.0, H, 0.0, H)),          # 90° about y
])
def test_quaternion_of_rotation_and_back(rotation: np.ndarray, quaternion: tuple) -> None:
    assert quaternion_from_rotation(rotation) == pytest.approx(quaternion, abs=1e-12)
    assert rotation_from_quaternion(quaternion) == pytest.approx(rotation, abs=1e-12)


def test_rotation_from_quaternion_normalises_and_refuses_zero() -> None:
    assert rotation_from_quaternion((0.0, 0.0, 2.0, 2.0)) == pytest.approx(rot_z(math.pi / 2))
    with pytest.raises(ValueError, match="no orientation"):
        rotation_from_quaternion((0.0, 0.0, 0.0, 0.0))


def test_euler_is_z_y_x_and_round_trips() -> None:
    # yaw 90°: body x (forward) points along world y.
    assert rotation_from_euler(math.pi / 2, 0.0, 0.0) @ np.array([1.0, 0.0, 0.0]) == pytest.approx([0.0, 1.0, 0.0])
    # pitch +0.5 rad about y: body x tilts towards -z (nose down in a z-up frame).
    assert rotation_from_euler(0.0, 0.5, 0.0) @ np.array([1.0, 0.0, 0.0]) == \
        pytest.approx([math.cos(0.5), 0.0, -math.sin(0.5)])
    assert euler_from_rotation(rotation_from_euler(0.3, -0.2, 0.1)) == pytest.approx((0.3, -0.2, 0.1))
    assert euler_from_rotation(rotation_from_euler(3.0, 0.4, -2.5)) == pytest.approx((3.0, 0.4, -2.5))


def test_euler_rates_and_body_rates() -> None:
    # Level: body rates are (roll', pitch', yaw').
    assert euler_rates_to_body_rates(0.0, 0.0, (0.3, 0.2, 0.1)) == pytest.approx([0.1, 0.2, 0.3])
    # Rolled 90°: a yaw rate about world z appears about body y.
    assert euler_rates_to_body_rates(0.0, math.pi / 2, (1.0, 0.0, 0.0)) == pytest.approx([0.0, 1.0, 0.0])
    # Pitched 90° down would be singular; at 60° pitch a yaw rate has a -sin(60°) roll component.
    assert euler_rates_to_body_rates(math.pi / 3, 0.0, (1.0, 0.0, 0.0)) == \
        pytest.approx([-math.sin(math.pi / 3), 0.0, 0.5])
    rates = (0.3, -0.2, 0.7)
    assert body_rates_to_euler_rates(0.4, -0.6, euler_rates_to_body_rates(0.4, -0.6, rates)) == pytest.approx(rates)


def test_unwrap_near_keeps_angles_continuous() -> None:
    assert unwrap_near(-3.1, 3.1) == pytest.approx(-3.1 + 2 * math.pi)
    assert unwrap_near(0.1, 6.3) == pytest.approx(0.1 + 2 * math.pi)
    assert unwrap_near(0.5, 0.4) == 0.5
