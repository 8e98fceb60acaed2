"""Screws, finite screw displacements, screw transformation, SNAME vehicle kinematics, virtual-chain inverses."""
from __future__ import annotations

import numpy as np
import pytest

from uvms_core.kinematics import (
    QuinticPath,
    homogeneous,
    planar_cartesian,
    planar_polar,
    pose_error,
    revolute_screw,
    rodrigues,
    screw_displacement,
    screw_transform,
    spatial_cartesian_rpy,
    spatial_spherical,
    transform_screws,
    vehicle_6dof,
    wrap_angle,
)
from uvms_core.kinematics.screws import rot_x, rot_y, rot_z, rotation_vector, skew
from uvms_core.kinematics.vehicle import (
    body_rotation,
    eta_rate_from_body,
    euler_rate_matrix,
    euler_rate_matrix_inverse,
    vehicle_chain_rates,
)

RNG = np.random.default_rng(3)


def expm_series(a: np.ndarray, terms: int = 40) -> np.ndarray:
    out, term = np.eye(len(a)), np.eye(len(a))
    for k in range(1, terms):
        term = term @ a / k
        out = out + term
    return out


def printed_a7(s, th):
    """Eq. A.7 as printed (wrong signs on the sine terms of (1,3), (2,1), (3,2))."""
    sx, sy, sz = s
    v, c, si = 1 - np.cos(th), np.cos(th), np.sin(th)
    return np.array([[c + sx * sx * v, sx * sy * v - sz * si, sx * sz * v - sy * si],
                     [sx * sy * v - sz * si, c + sy * sy * v, sy * sz * v - sx * si],
                     [sx * sz * v - sy * si, sy * sz * v - sx * si, c + sz * sz * v]])


def test_rodrigues_corrected_a7():
    for _ in range(5):
        s = RNG.normal(size=3)
        s /= np.linalg.norm(s)
        th = RNG.uniform(-3, 3)
        r = rodrigues(s, th)
        np.testing.assert_allclose(r, expm_series(skew(s) * th), atol=1e-12)
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
        assert not np.allclose(printed_a7(s, th).T @ printed_a7(s, th), np.eye(3), atol=1e-3)


def test_screw_displacement_a8_matches_c10():
    l1, q2 = 1.7, 0.9
    a = screw_displacement(revolute_screw((0, 0, 1), (l1, 0, 0)), q2)
    expected = np.array([[np.cos(q2), -np.sin(q2), 0, -l1 * (np.cos(q2) - 1)],
                         [np.sin(q2), np.cos(q2), 0, -l1 * np.sin(q2)], [0, 0, 1, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(a, expected, atol=1e-12)


def test_screw_transform_a12_maps_twists():
    t = homogeneous(rot_z(0.4) @ rot_y(-0.3), (0.5, -1.2, 2.0))
    axis_j, point_j = np.array([0.0, 1.0, 0.0]), np.array([0.3, 0.0, -0.7])
    twist_j = revolute_screw(axis_j, point_j)
    twist_i = revolute_screw(t[:3, :3] @ axis_j, t[:3, :3] @ point_j + t[:3, 3])
    np.testing.assert_allclose(screw_transform(t) @ twist_j, twist_i, atol=1e-12)
    np.testing.assert_allclose(transform_screws(t, twist_j), twist_i, atol=1e-12)


def test_sname_rotation_and_rate_matrices():
    phi, theta, psi = 0.3, -0.4, 1.1
    r_vi = body_rotation(phi, theta, psi)
    np.testing.assert_allclose(r_vi, (rot_z(psi) @ rot_y(theta) @ rot_x(phi)).T, atol=1e-12)  # Eq. 3.6
    np.testing.assert_allclose(euler_rate_matrix(phi, theta) @ euler_rate_matrix_inverse(phi, theta), np.eye(3),
                               atol=1e-12)  # corrected Eq. 3.9
    printed = np.array([[1, np.sin(phi) * np.sin(theta), np.cos(phi) * np.sin(theta)],
                        [0, np.cos(phi) * np.cos(theta), -np.sin(phi) * np.cos(theta)],
                        [0, np.sin(phi), np.cos(phi)]]) / np.cos(theta)
    assert not np.allclose(euler_rate_matrix(phi, theta) @ printed, np.eye(3))
    eta = np.array([1.0, -2.0, 0.5, phi, theta, psi])
    chain = vehicle_6dof()
    qv = np.array([eta[0], eta[1], eta[2], psi, theta, phi])
    pose = chain.end_pose(qv)
    np.testing.assert_allclose(pose[:3, :3], r_vi.T, atol=1e-12)
    nu = RNG.normal(size=6)
    qdot = vehicle_chain_rates(eta_rate_from_body(eta, nu))
    twist = chain.local_screws(qv).T @ qdot  # screw at the origin of the inertial frame
    omega = r_vi.T @ nu[3:]
    np.testing.assert_allclose(twist[:3], omega, atol=1e-12)
    np.testing.assert_allclose(twist[3:], r_vi.T @ nu[:3] + np.cross(eta[:3], omega), atol=1e-12)


@pytest.mark.parametrize("factory,q", [(planar_cartesian, [1.2, -0.7, 2.5]), (planar_polar, [0.7, 2.3, -1.1]),
                                       (spatial_cartesian_rpy, [0.3, -1.0, 2.0, 2.8, -0.6, 0.4]),
                                       (spatial_spherical, [-2.0, 0.4, 1.7, 1.2, 0.3, -2.9])])
def test_virtual_chain_inverse_round_trip(factory, q):
    chain = factory()
    np.testing.assert_allclose(chain.inverse(chain.end_pose(q)), q, atol=1e-12)


def test_pose_error_and_rotation_vector():
    for angle in (0.0, 1e-8, 1.0, np.pi - 1e-9, np.pi):
        axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
        rv = rotation_vector(rodrigues(axis, angle))
        np.testing.assert_allclose(rodrigues(rv / max(np.linalg.norm(rv), 1e-300), np.linalg.norm(rv))
                                   if angle else np.eye(3), rodrigues(axis, angle), atol=1e-7)
    a, b = homogeneous(rot_z(0.2), (1, 2, 3)), homogeneous(rot_z(0.5), (1, 2.5, 3))
    np.testing.assert_allclose(pose_error(a, b), [0, 0, 0.3, 0, 0.5, 0], atol=1e-12)


def test_wrap_angle_half_open_interval():
    np.testing.assert_allclose(wrap_angle(np.array([np.pi, -np.pi, 3 * np.pi, 0.1 - 2 * np.pi])),
                               [np.pi, np.pi, np.pi, 0.1])
    assert wrap_angle((np.pi - 1e-3) - (-np.pi + 1e-3)) == pytest.approx(-2e-3)


def test_quintic_path_rest_to_rest():
    path = QuinticPath([0.0, 8.0, 16.0], np.array([[0.0, 1.0], [2.2, 1.0], [0.0, 1.0]]))
    for t in (0.0, 8.0, 16.0):
        assert np.allclose(path(t)[1], 0.0)
    np.testing.assert_allclose(path(4.0)[0], [1.1, 1.0])
    h = 1e-6
    np.testing.assert_allclose(path(3.0)[1], (path(3.0 + h)[0] - path(3.0 - h)[0]) / (2 * h), atol=1e-7)
