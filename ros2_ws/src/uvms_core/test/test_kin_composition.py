"""Composition (§4.2, Eqs. 4.16–4.18), reconfiguration / repartitioning (§4.3) and Algorithm 1."""
from __future__ import annotations

import numpy as np

from uvms_core.kinematics import (
    ChainRole,
    DaviesSolver,
    Scene,
    homogeneous,
    planar_cartesian,
    planar_polar,
    planar_serial,
    transform_screws,
    translation,
    vehicle_6dof,
    vehicle_planar,
)
from uvms_core.kinematics.scenarios import two_uvms_one_arm, ur5_arm, uvms_one_arm
from uvms_core.kinematics.screws import rot_x, rot_y, rot_z
from uvms_core.kinematics.subchains import dh_transform, serial_from_dh

RNG = np.random.default_rng(11)


def test_namespacing_and_variable_info():
    sc = two_uvms_one_arm()
    s = sc.scene
    assert s.variables[:6] == ["v1.x", "v1.y", "v1.psi", "m1.q1", "m1.q2", "m1.q3"]
    info = {v.name: v for v in s.variable_info}
    assert info["r2.psi"].chain == "r2" and info["r2.psi"].role is ChainRole.GRASP
    assert info["m2.q2"].index == s.variables.index("m2.q2")
    np.testing.assert_array_equal(s.indices(["t"]), [12, 13, 14])


def test_composition_4_16_to_4_18_spatial():
    """Scene FK and screws equal the explicit composition of sub-chain models (A.10 + 4.17 + 4.16)."""
    mount = homogeneous(rot_x(np.pi) @ rot_z(0.2), (0.9, 0.1, -0.4))
    arm = ur5_arm()
    s = Scene("spatial")
    s.add_chain("v", vehicle_6dof())
    s.add_chain("m", arm, base="v", mount=mount)
    veh = vehicle_6dof()
    for _ in range(5):
        qv, qm = RNG.uniform(-1, 1, 6), RNG.uniform(-np.pi, np.pi, 6)
        s.set_positions(np.concatenate([qv, qm]))
        base = veh.end_pose(qv) @ mount                      # ^rT_c2 = ^rT_e1 · ^e1T_c2 (4.18)
        np.testing.assert_allclose(s.base_pose("m"), base, atol=1e-12)
        np.testing.assert_allclose(s.link_pose("m"), base @ arm.end_pose(qm), atol=1e-12)
        np.testing.assert_allclose(s.link_pose("m:3"), base @ arm.forward(qm)[2], atol=1e-12)
        d = s.screws()
        np.testing.assert_allclose(d[:6], veh.local_screws(qv), atol=1e-12)
        np.testing.assert_allclose(d[6:], transform_screws(base, arm.local_screws(qm)), atol=1e-12)  # 4.16


def test_dh_chain_matches_dh_product():
    arm = ur5_arm()
    rows = [(0.0, np.pi / 2, 0.089159), (-0.425, 0.0, 0.0), (-0.39225, 0.0, 0.0), (0.0, np.pi / 2, 0.10915),
            (0.0, -np.pi / 2, 0.09465), (0.0, 0.0, 0.0823)]
    for _ in range(5):
        q = RNG.uniform(-np.pi, np.pi, 6)
        expected = np.eye(4)
        for (a, alpha, d), qi in zip(rows, q):
            expected = expected @ dh_transform(a, alpha, d, qi)
        np.testing.assert_allclose(arm.end_pose(q), expected, atol=1e-12)
    prismatic = serial_from_dh([(0.0, 0.0, 0.5, 0.0), (0.3, 0.0, 0.0, 0.0)], kinds="PR")
    np.testing.assert_allclose(prismatic.end_pose([0.2, 0.0])[:3, 3], [0.3, 0.0, 0.7], atol=1e-12)


def test_algorithm_1_layout_rebuilt_only_on_graph_change():
    sc = uvms_one_arm()
    s = sc.scene
    layout, version = s.layout, s.graph_version
    for _ in range(3):
        s.set_positions(s.positions + 0.01)
        s.network_matrix()
    assert s.layout is layout and s.graph_version == version
    s.add_chain("o", planar_polar(), base="world", end="m:1", mount=translation(3.0, -1.0))
    assert s.layout is not layout and s.graph_version == version + 1


def test_reconfiguration_obstacle_add_remove_keeps_positions():
    sc = uvms_one_arm()
    s = sc.scene
    q_before = dict(zip(s.variables, s.positions))
    s.add_chain("o", planar_polar(), base="world", end="m:1", mount=translation(3.0, -1.0))
    s.close_virtual_chains(["o"])
    assert (s.dof, s.n_circuits, s.mobility) == (12, 2, 6)  # 4.13: mobility unchanged by the virtual chain
    np.testing.assert_array_equal(s.circuit_matrix, [[1, 1, 1, 1, 1, 1, -1, -1, -1, 0, 0, 0],
                                                     [1, 1, 1, 1, 0, 0, 0, 0, 0, -1, -1, -1]])  # link 1: v, m.q1
    rho = s.positions[s.indices(["o.rho"])][0]
    elbow = s.link_pose("m:1")[:2, 3]
    assert abs(rho - np.hypot(*(elbow - [3.0, -1.0]))) < 1e-12  # monitored obstacle distance
    solver = DaviesSolver(s, ["t", "o.rho"])  # 4.21: vehicle secondary
    res = solver.solve(np.zeros(4) + [0.1, 0.0, 0.0, -0.05])
    assert res.residual < 1e-10 and res.rank == 6
    s.remove_chain("o")
    assert (s.dof, s.n_circuits) == (9, 1)
    assert dict(zip(s.variables, s.positions)) == q_before


def test_third_uvms_joins_cooperation_4_22_to_4_23():
    sc = two_uvms_one_arm()
    s = sc.scene
    s.add_chain("v3", vehicle_planar(), positions=(0.0, -7.0, 1.571))
    s.add_chain("m3", planar_serial([2.0, 2.0, 2.15]), base="v3", mount=translation(2.65), positions=(0.3, 1.2, 0.5))
    s.add_chain("r3", planar_cartesian(ChainRole.GRASP), base="t", end="m3")
    s.close_virtual_chains(["r3"])
    b = s.circuit_matrix
    assert b.shape == (3, 30) and s.mobility == 21
    groups = [s.chain_slice(n).start for n in ("v1", "m1", "v2", "m2", "t", "r1", "r2", "v3", "m3", "r3")]
    np.testing.assert_array_equal(b[:, groups], [[1, 1, 0, 0, -1, -1, 0, 0, 0, 0],
                                                 [0, 0, 1, 1, -1, 0, -1, 0, 0, 0],
                                                 [0, 0, 0, 0, -1, 0, 0, 1, 1, -1]])  # Eq. 4.23 sign pattern
    res = DaviesSolver(s, ["v1", "v2", "v3", "t", "r1", "r2", "r3"]).solve(RNG.normal(size=21))
    assert res.residual < 1e-10 and res.method == "inverse"


def test_repartition_stationary_to_mobile_and_back():
    sc = uvms_one_arm()
    s = sc.scene
    solver = DaviesSolver(s, ["v", "t"])
    qdot_t = np.array([0.2, -0.1, 0.05])
    r1 = solver.solve(np.concatenate([np.zeros(3), qdot_t]))
    layout, version = s.layout, s.graph_version
    solver.repartition(["t"])  # 4.20: mobile vehicle, redundant
    assert s.layout is layout and s.graph_version == version  # Algorithm 1: same graph, same B and layout
    r2 = solver.solve(qdot_t)
    assert r2.method == "pseudo-inverse" and len(r2.qdot_secondary) == 6 and r2.residual < 1e-10
    assert solver.partition.secondary_variables == ["v.x", "v.y", "v.psi", "m.q1", "m.q2", "m.q3"]
    assert solver.partition.primary_mask.tolist() == [False] * 6 + [True] * 3
    assert np.linalg.norm(r2.qdot_secondary) < np.linalg.norm(r1.qdot_secondary)  # minimum norm
    solver.repartition(["v", "t"])
    np.testing.assert_allclose(solver.solve(np.concatenate([np.zeros(3), qdot_t])).qdot, r1.qdot)


def test_mounted_spatial_arm_link_frames():
    s = Scene("spatial")
    s.add_chain("v", vehicle_6dof(), positions=(1.0, 2.0, -3.0, 0.5, 0.1, -0.2))
    s.add_chain("m", ur5_arm(), base="v", mount=homogeneous(rot_y(0.3), (0.5, 0.0, -0.2)))
    np.testing.assert_allclose(s.link_pose("m:0"), s.link_pose("v"), atol=1e-12)
    np.testing.assert_allclose(s.base_pose("m"), s.link_pose("v") @ homogeneous(rot_y(0.3), (0.5, 0.0, -0.2)),
                               atol=1e-12)


def test_serial_from_screws_equals_library_rrr():
    from uvms_core.kinematics import revolute_screw, serial_from_screws
    ref = planar_serial([2.0, 2.0, 2.15])
    screws = [revolute_screw((0, 0, 1), (x, 0, 0)) for x in (0.0, 2.0, 4.0)]
    chain = serial_from_screws(screws, translation(6.15), link_poses=ref.link_poses)
    for _ in range(3):
        q = RNG.uniform(-3, 3, 3)
        np.testing.assert_allclose(chain.end_pose(q), ref.end_pose(q), atol=1e-12)
        np.testing.assert_allclose(chain.local_screws(q), ref.local_screws(q), atol=1e-12)


def test_scene_can_be_rebuilt_from_its_connections():
    s = two_uvms_one_arm().scene
    fresh = Scene("planar")
    for c in s.connections:
        fresh.add_chain(c.name, c.chain, c.base, c.end, c.mount)
    fresh.set_positions(s.positions)
    np.testing.assert_allclose(fresh.network_matrix(), s.network_matrix(), atol=1e-12)
