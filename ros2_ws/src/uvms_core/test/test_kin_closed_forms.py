"""Appendix C closed forms reproduced numerically at random configurations."""
from __future__ import annotations

import numpy as np
import pytest

import thesis_closed_forms as cf
from uvms_core.kinematics import DaviesSolver, planar_serial
from uvms_core.kinematics.scenarios import two_uvms_one_arm, two_uvms_two_arms, uvms_one_arm, uvms_two_arms

LV3, LM = 2.65, (2.0, 2.0, 2.15)
RNG = np.random.default_rng(20120)
CONFIGS = 5


def random_positions(scene):
    q = RNG.uniform(-np.pi, np.pi, scene.dof)
    prismatic = ~scene.revolute_mask
    q[prismatic] = RNG.uniform(-4.0, 4.0, prismatic.sum())
    scene.set_positions(q)
    return q


def by_name(scene, q, chain, n=3):
    return q[scene.chain_slice(chain)][:n]


def thesis_solution(n, primary_mask, qdot_p):
    ns, np_ = n[:, ~primary_mask], n[:, primary_mask]
    return np.linalg.lstsq(ns, -np_ @ qdot_p, rcond=None)[0]


def compare_solutions(scene, n_thesis, primary):
    solver = DaviesSolver(scene, primary)
    part = solver.partition
    qdot_p = RNG.normal(size=len(part.primary))
    ours = solver.solve(qdot_p).qdot_secondary
    theirs = thesis_solution(n_thesis, part.primary_mask, qdot_p)
    np.testing.assert_allclose(ours, theirs, atol=1e-9, rtol=1e-9)
    assert np.linalg.norm(ours) > 1e-3


def test_rrr_c19_and_positions_c9_c13():
    chain = planar_serial([1.3, 0.8, 0.5])
    for _ in range(CONFIGS):
        q = RNG.uniform(-np.pi, np.pi, 3)
        np.testing.assert_allclose(chain.local_screws(q)[:, [2, 3, 4]].T, cf.rrr_screws(q[0], q[1], 1.3, 0.8),
                                   atol=1e-12)
        a1, a2, a3 = cf.rrr_transforms(q, 1.3, 0.8)
        ae = np.eye(4)
        ae[0, 3] = 1.3 + 0.8 + 0.5  # corrected C.12/C.13: EE at l1 + l2 + l3 in the reference configuration
        np.testing.assert_allclose(chain.end_pose(q), a1 @ a2 @ a3 @ ae, atol=1e-12)
        x = 1.3 * np.cos(q[0]) + 0.8 * np.cos(q[0] + q[1]) + 0.5 * np.cos(q.sum())
        assert chain.end_pose(q)[0, 3] == pytest.approx(x, abs=1e-12)


def test_one_arm_uvms_c22_c28_c45_c52():
    sc = uvms_one_arm()
    s = sc.scene
    np.testing.assert_array_equal(s.circuit_matrix, [[1, 1, 1, 1, 1, 1, -1, -1, -1]])  # C.50
    assert (s.order, s.dof, s.n_circuits, s.mobility) == (3, 9, 1, 6)                  # C.51
    for _ in range(CONFIGS):
        q = random_positions(s)
        qv, qm = q[0:3], q[3:6]
        s.set_positions(np.concatenate([qv, qm, cf.task_closure(qv, qm, LV3, LM)]))  # C.46
        np.testing.assert_allclose(s.closure_errors(), 0.0, atol=1e-12)
        n_c = cf.d_one_arm_c(qv, qm, LV3, LM) * np.array([1] * 6 + [-1] * 3)  # C.51 = D diag(B)
        t_c = cf.task_c(s.positions[6:9], qv)
        np.testing.assert_allclose(n_c[:, 6:], -t_c, atol=1e-12)  # C.45 agrees with C.48/C.49 when closed
        n_ours = s.network_matrix()
        np.testing.assert_allclose(n_ours, cf.c_to_inertial(qv) @ n_c, atol=1e-12)  # same N, frame c → I
        compare_solutions(s, n_c, ["v", "t"])                                       # C.52 partition
        compare_solutions(s, n_c, ["t"])                                            # mobile vehicle (4.20)


def test_two_arm_uvms_c32_c44_correction():
    sc = uvms_two_arms()
    s = sc.scene
    ym = (-1.0, 1.0)
    for _ in range(CONFIGS):
        q = random_positions(s)
        qv = by_name(s, q, "v")
        screws = s.screws()[:, [2, 3, 4]].T
        for i, name in enumerate(("m1", "m2")):
            qm = by_name(s, q, name)
            ours_c = np.linalg.inv(cf.c_to_inertial(qv)) @ screws[:, s.chain_slice(name)]
            np.testing.assert_allclose(ours_c, cf.uvms_arm_columns(qv[2], qm, LV3, LM, ym[i]), atol=1e-12)
            printed = cf.uvms_arm_columns_printed(qv[2], qm, LV3, LM, ym[i])
            assert not np.allclose(ours_c, printed, atol=1e-6)  # the printed C.38/C.44 is wrong


def test_one_uvms_two_arms_c53_c62():
    sc = uvms_two_arms()
    s = sc.scene
    np.testing.assert_array_equal(s.circuit_matrix, cf.b_one_uvms_two_arms())  # C.60
    assert (s.dof, s.n_circuits, s.mobility) == (18, 2, 12)
    for _ in range(CONFIGS):
        q = random_positions(s)
        parts = [by_name(s, q, k) for k in ("v", "m1", "m2", "t", "r1", "r2")]
        n_c = cf.n_one_uvms_two_arms_c(*parts, LV3, LM, (-1.0, 1.0))
        t_ci = np.kron(np.eye(2), cf.c_to_inertial(parts[0]))
        np.testing.assert_allclose(s.network_matrix(), t_ci @ n_c, atol=1e-12)
        compare_solutions(s, n_c, sc.primary)  # C.62: primary v, t, r1, r2


def test_two_uvms_one_arm_c63_c83():
    sc = two_uvms_one_arm()
    s = sc.scene
    np.testing.assert_array_equal(s.circuit_matrix, cf.b_two_uvms_one_arm())  # C.64
    assert (s.dof, s.n_circuits, s.mobility) == (21, 2, 15)
    for _ in range(CONFIGS):
        q = random_positions(s)
        parts = [by_name(s, q, k) for k in ("v1", "m1", "v2", "m2", "t", "r1", "r2")]
        n_th = cf.n_two_uvms_one_arm(*parts, LV3, LM)
        np.testing.assert_allclose(s.network_matrix(), n_th, atol=1e-12)
        compare_solutions(s, n_th, sc.primary)
        compare_solutions(s, n_th, ["t", "r1", "r2", "v2"])  # UVMS 1 mobile (§7.3.2)


def test_two_uvms_two_arms_c84_c126():
    sc = two_uvms_two_arms()
    s = sc.scene
    np.testing.assert_array_equal(s.circuit_matrix, cf.b_two_uvms_two_arms())  # C.85
    assert (s.dof, s.n_circuits, s.mobility) == (33, 4, 21)
    ym = {(1, 1): -1.0, (1, 2): 1.0, (2, 1): -1.0, (2, 2): 1.0}
    for _ in range(CONFIGS):
        q = random_positions(s)
        qv = [by_name(s, q, "v1"), by_name(s, q, "v2")]
        qm = {(i, j): by_name(s, q, f"m{i}{j}") for i in (1, 2) for j in (1, 2)}
        qr = {(i, j): by_name(s, q, f"r{i}{j}") for i in (1, 2) for j in (1, 2)}
        n_th = cf.n_two_uvms_two_arms(qv, qm, by_name(s, q, "t"), qr, LV3, LM, ym)
        np.testing.assert_allclose(s.network_matrix(), n_th, atol=1e-12)
        compare_solutions(s, n_th, sc.primary)  # C.126: N_s 12 × 12


@pytest.mark.parametrize("builder", [uvms_one_arm, uvms_two_arms, two_uvms_one_arm, two_uvms_two_arms])
def test_cycle_basis_and_explicit_circuits_give_same_solutions(builder):
    """NetworkX circuits differ from App. C (as in the thesis §7.2–7.4) but span the same row space."""
    sc = builder()
    s = sc.scene
    random_positions(s)
    n_fund = s.network_matrix().copy()
    b_fund = s.circuit_matrix
    solver = DaviesSolver(s, sc.primary)
    qdot_p = RNG.normal(size=len(solver.partition.primary))
    ref = solver.solve(qdot_p).qdot_secondary
    explicit = []
    for row in b_fund:
        explicit.append([(name, int(row[s.chain_slice(name).start])) for name in s.chain_names
                         if row[s.chain_slice(name).start] != 0])
    for spec in ("cycle_basis", explicit):
        s.set_circuits(spec)
        n_alt = s.network_matrix()
        assert np.linalg.matrix_rank(np.vstack([n_fund, n_alt]), tol=1e-9) == np.linalg.matrix_rank(n_fund, tol=1e-9)
        np.testing.assert_allclose(DaviesSolver(s, sc.primary).solve(qdot_p).qdot_secondary, ref, atol=1e-9)
    np.testing.assert_array_equal(s.circuit_matrix, b_fund)  # explicit == App. C circuits
