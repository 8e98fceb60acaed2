"""Partitioned Davies solutions: inverse, (weighted) pseudo-inverse, damping, null space, block structure."""
from __future__ import annotations

import numpy as np

from uvms_core.kinematics import (
    DampingPolicy,
    DaviesSolver,
    JointLimitObjective,
    Scene,
    planar_cartesian,
    planar_serial,
    translation,
    vehicle_planar,
)
from uvms_core.kinematics.scenarios import spatial_uvms, two_uvms_two_arms, uvms_one_arm

RNG = np.random.default_rng(5)


def test_square_partition_is_exact_inverse_and_reports_condition():
    s = uvms_one_arm().scene
    solver = DaviesSolver(s, ["v", "t"])
    qdot_p = RNG.normal(size=6)
    res = solver.solve(qdot_p)
    n = s.network_matrix()
    ns, np_ = n[:, solver.partition.secondary], n[:, solver.partition.primary]
    np.testing.assert_allclose(res.qdot_secondary, np.linalg.solve(ns, -np_ @ qdot_p), atol=1e-12)  # Eq. 3.33
    assert res.method == "inverse" and res.rank == 3 and res.damping == 0.0
    np.testing.assert_allclose(res.condition, np.linalg.cond(ns), rtol=1e-8)


def test_moore_penrose_and_weighted_pseudo_inverse_eq_6_1():
    s = uvms_one_arm().scene
    qdot_t = np.array([0.3, -0.2, 0.1])
    mp = DaviesSolver(s, ["t"]).solve(qdot_t)
    n = s.network_matrix()
    ns, np_ = n[:, :6], n[:, 6:]
    np.testing.assert_allclose(mp.qdot_secondary, -np.linalg.pinv(ns) @ np_ @ qdot_t, atol=1e-12)  # Eq. 3.34
    w = np.array([100.0, 100.0, 100.0, 1.0, 1.0, 1.0])
    weights = dict(zip(["v.x", "v.y", "v.psi"], w[:3]))
    wp = DaviesSolver(s, ["t"], weights=weights).solve(qdot_t)
    winv = np.diag(1 / w)
    pinv_w = winv @ ns.T @ np.linalg.inv(ns @ winv @ ns.T)  # Eq. 6.1
    np.testing.assert_allclose(wp.qdot_secondary, -pinv_w @ np_ @ qdot_t, atol=1e-12)
    assert wp.method == "weighted pseudo-inverse" and wp.residual < 1e-10
    assert np.linalg.norm(wp.qdot_secondary[:3]) < 0.1 * np.linalg.norm(mp.qdot_secondary[:3])  # heavy vehicle


def test_damped_least_squares_at_stretched_arm_singularity():
    s = uvms_one_arm(q_m=(0.3, 1e-4, 0.2)).scene  # q_m2 → 0: elbow singularity
    solver = DaviesSolver(s, ["v", "t"], damping=DampingPolicy(threshold=1e-2, max_damping=0.05))
    res = solver.solve(np.array([0, 0, 0, 0.1, 0.1, 0.0]))
    assert res.method == "damped" and res.damping > 0.04
    assert res.condition > 1e4 and res.rank == 3
    assert np.all(np.isfinite(res.qdot)) and np.linalg.norm(res.qdot_secondary) < 50


def test_null_space_objective_keeps_closure_and_descends():
    s = Scene("planar")
    s.add_chain("v", vehicle_planar())
    s.add_chain("m", planar_serial([2.0, 2.0, 2.15], limits=[(-1.0, 1.0), (0.2, 2.2), (-1.5, 1.5)]), base="v",
                mount=translation(2.65), positions=(-0.1745, 2.0944, -0.3491))
    s.add_chain("t", planar_cartesian(), end="m")
    s.close_virtual_chains()
    obj = JointLimitObjective(s, gain=5.0)
    plain, goal = DaviesSolver(s, ["t"]), DaviesSolver(s, ["t"], objective=obj)
    qdot_t = np.array([0.1, 0.0, 0.0])
    a, b = plain.solve(qdot_t), goal.solve(qdot_t)
    assert b.residual < 1e-10  # the null-space step does not disturb N q̇ = 0
    extra = b.qdot_secondary - a.qdot_secondary
    assert np.linalg.norm(extra) > 1e-3
    assert obj.gradient(s, goal.partition.secondary) @ extra < 0  # moves away from the joint limits


def test_block_structure_equals_dense_solution():
    sc = spatial_uvms(2, 2)
    s = sc.scene
    solver = sc.solver()
    assert solver.partition.block_shapes == [(4, 6, 6)]  # one 6 × 6 block per arm (Eq. 4.12)
    qdot_p = RNG.normal(size=len(solver.partition.primary))
    res = solver.solve(qdot_p)
    n = s.network_matrix()
    ns, np_ = n[:, solver.partition.secondary], n[:, solver.partition.primary]
    np.testing.assert_allclose(res.qdot_secondary, np.linalg.solve(ns, -np_ @ qdot_p), atol=1e-10)
    assert res.rank == np.linalg.matrix_rank(ns) == 24
    np.testing.assert_allclose(res.condition, np.linalg.cond(ns), rtol=1e-6)


def test_mobile_vehicles_couple_blocks():
    sc = two_uvms_two_arms()
    solver = DaviesSolver(sc.scene, ["t", "r11", "r12", "r21", "r22"])  # both vehicles secondary
    assert solver.partition.block_shapes == [(2, 6, 9)]  # arms of one vehicle couple through it
    res = solver.solve(RNG.normal(size=15))
    assert res.residual < 1e-10 and res.method == "pseudo-inverse"
