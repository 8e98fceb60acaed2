"""Appendix C closed forms of Rocha (2012), transcribed independently of the library.

Planar screws have rows [ωz; vx; vy].  Each function takes plain numbers (the thesis
symbols) and returns numpy arrays.  Corrections applied (DIGEST §4): C.38/C.44 use m_{i,2y}
(printed m_{i,2x}); C.13 uses the last link length l3 beyond joint 3.
"""
from __future__ import annotations

import numpy as np

c, s = np.cos, np.sin


def rrr_screws(q1, q2, l1, l2):
    """C.19: $̂_RRR in the arm base frame."""
    return np.array([[1.0, 1.0, 1.0],
                     [0.0, l1 * s(q1), l1 * s(q1) + l2 * s(q1 + q2)],
                     [0.0, -l1 * c(q1), -(l1 * c(q1) + l2 * c(q1 + q2))]])


def rrr_transforms(q, l1, l2):
    """C.9–C.11: successive screw displacements of the RRR chain (base frame, 4×4)."""
    def a(theta, x0):
        return np.array([[c(theta), -s(theta), 0, -x0 * (c(theta) - 1)], [s(theta), c(theta), 0, -x0 * s(theta)],
                         [0, 0, 1, 0], [0, 0, 0, 1.0]])
    return a(q[0], 0.0), a(q[1], l1), a(q[2], l1 + l2)


def uvms_arm_columns(qv3, qm, lv3, lm, ym=0.0):
    """C.23–C.28 / C.33–C.44 (corrected): the (m_x, m_y) rows of an arm on a vehicle, frame c."""
    m1x = lv3 * s(qv3) + ym * c(qv3)
    m1y = -lv3 * c(qv3) + ym * s(qv3)
    m2x = m1x + lm[0] * s(qv3 + qm[0])
    m2y = m1y - lm[0] * c(qv3 + qm[0])
    m3x = m2x + lm[1] * s(qv3 + qm[0] + qm[1])
    m3y = m2y - lm[1] * c(qv3 + qm[0] + qm[1])  # C.38/C.44 as corrected (printed: m2x)
    return np.array([[1.0, 1.0, 1.0], [m1x, m2x, m3x], [m1y, m2y, m3y]])


def uvms_arm_columns_printed(qv3, qm, lv3, lm, ym=0.0):
    """C.33–C.38 exactly as printed (m_{i,3y} built on m_{i,2x}) — known to be wrong."""
    cols = uvms_arm_columns(qv3, qm, lv3, lm, ym)
    cols[2, 2] = cols[1, 1] - lm[1] * c(qv3 + qm[0] + qm[1])
    return cols


def vehicle_c():
    """C.22 columns v1 v2 v3 in frame c (translating with the vehicle, parallel to the inertial frame)."""
    return np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]])


def task_c(qt, qv):
    """C.45: ^c$̂_t."""
    return np.array([[0.0, 0, 1], [1, 0, qt[1] - qv[1]], [0, 1, -qt[0] + qv[0]]])


def task_closure(qv, qm, lv3, lm):
    """C.46: task variables that close the one-arm UVMS loop."""
    a1, a2, a3 = qv[2] + qm[0], qv[2] + qm[0] + qm[1], qv[2] + qm[0] + qm[1] + qm[2]
    return np.array([qv[0] + lv3 * c(qv[2]) + lm[0] * c(a1) + lm[1] * c(a2) + lm[2] * c(a3),
                     qv[1] + lv3 * s(qv[2]) + lm[0] * s(a1) + lm[1] * s(a2) + lm[2] * s(a3),
                     qv[2] + qm[0] + qm[1] + qm[2]])


def d_one_arm_c(qv, qm, lv3, lm):
    """C.47–C.49: D of C.3.1 in frame c, columns [v1 v2 v3 m1 m2 m3 t1 t2 t3] (closed configuration)."""
    arm = uvms_arm_columns(qv[2], qm, lv3, lm)
    a3 = qv[2] + qm[0] + qm[1] + qm[2]
    t3 = [1.0, arm[1, 2] + lm[2] * s(a3), arm[2, 2] - lm[2] * c(a3)]
    tcols = np.array([[0.0, 0, t3[0]], [1, 0, t3[1]], [0, 1, t3[2]]])
    return np.hstack([vehicle_c(), arm, tcols])


def c_to_inertial(qv):
    """^IT_c in reduced rows: inverse of C.21 (frame c at the vehicle point, parallel to inertial)."""
    return np.array([[1.0, 0, 0], [qv[1], 1, 0], [-qv[0], 0, 1]])


def grasp_c(qr, qt, qv):
    """C.58/C.59: ^c$̂_ri (r chain based on the piece frame)."""
    return np.array([[0.0, 0, 1],
                     [c(qt[2]), -s(qt[2]), qr[0] * s(qt[2]) + qr[1] * c(qt[2]) + qt[1] - qv[1]],
                     [s(qt[2]), c(qt[2]), -qr[0] * c(qt[2]) + qr[1] * s(qt[2]) - qt[0] + qv[0]]])


def n_one_uvms_two_arms_c(qv, qm1, qm2, qt, qr1, qr2, lv3, lm, ym):
    """C.61 (with C.32–C.44 corrected, C.45, C.58–C.59): N (6 × 18) of C.3.2 in frame c."""
    z = np.zeros((3, 3))
    v, t = vehicle_c(), task_c(qt, qv)
    m1 = uvms_arm_columns(qv[2], qm1, lv3, lm, ym[0])
    m2 = uvms_arm_columns(qv[2], qm2, lv3, lm, ym[1])
    r1, r2 = grasp_c(qr1, qt, qv), grasp_c(qr2, qt, qv)
    return np.block([[v, m1, z, -t, -r1, z], [v, z, m2, -t, z, -r2]])


def b_one_uvms_two_arms():
    """C.60."""
    one, zero = np.ones(3, int), np.zeros(3, int)
    return np.array([np.concatenate([one, one, zero, -one, -one, zero]),
                     np.concatenate([one, zero, one, -one, zero, -one])])


def uvms_inertial(qv, qm, lv3, lm):
    """C.66–C.72: $̂_ui (vehicle + arm) in the inertial frame."""
    m1x = qv[1] + lv3 * s(qv[2])
    m1y = -qv[0] - lv3 * c(qv[2])
    m2x = m1x + lm[0] * s(qv[2] + qm[0])
    m2y = m1y - lm[0] * c(qv[2] + qm[0])
    m3x = m2x + lm[1] * s(qv[2] + qm[0] + qm[1])
    m3y = m2y - lm[1] * c(qv[2] + qm[0] + qm[1])
    return np.array([[0.0, 0, 1, 1, 1, 1], [1, 0, qv[1], m1x, m2x, m3x], [0, 1, -qv[0], m1y, m2y, m3y]])


def task_inertial(qt):
    """C.80 / C.121."""
    return np.array([[0.0, 0, 1], [1, 0, qt[1]], [0, 1, -qt[0]]])


def grasp_inertial(qr, qt):
    """C.81/C.82 and C.122–C.125."""
    return np.array([[0.0, 0, 1],
                     [c(qt[2]), -s(qt[2]), qt[1] + qr[0] * s(qt[2]) + qr[1] * c(qt[2])],
                     [s(qt[2]), c(qt[2]), -qt[0] - qr[0] * c(qt[2]) + qr[1] * s(qt[2])]])


def n_two_uvms_one_arm(qv1, qm1, qv2, qm2, qt, qr1, qr2, lv3, lm):
    """C.65 (= C.83 order [v1 m1 v2 m2 t r1 r2]): N (6 × 21) of C.3.3, inertial frame."""
    z3, z6 = np.zeros((3, 3)), np.zeros((3, 6))
    u1, u2 = uvms_inertial(qv1, qm1, lv3, lm), uvms_inertial(qv2, qm2, lv3, lm)
    t, r1, r2 = task_inertial(qt), grasp_inertial(qr1, qt), grasp_inertial(qr2, qt)
    return np.block([[u1, z6, -t, -r1, z3], [z6, u2, -t, z3, -r2]])


def b_two_uvms_one_arm():
    """C.64."""
    o3, z3, o6, z6 = np.ones(3, int), np.zeros(3, int), np.ones(6, int), np.zeros(6, int)
    return np.array([np.concatenate([o6, z6, -o3, -o3, z3]), np.concatenate([z6, o6, -o3, z3, -o3])])


def vehicle_inertial(qv):
    """C.87 / C.104."""
    return np.array([[0.0, 0, 1], [1, 0, qv[1]], [0, 1, -qv[0]]])


def arm_inertial(qv, qm, lv3, lm, ym):
    """C.88–C.96 etc.: $̂_mij with the base at ef_vi + R(q_vi3)(0, y_mij)."""
    efx, efy = qv[0] + lv3 * c(qv[2]), qv[1] + lv3 * s(qv[2])
    m1x = ym * c(qv[2]) + efy
    m1y = ym * s(qv[2]) - efx
    m2x = m1x + lm[0] * s(qv[2] + qm[0])
    m2y = m1y - lm[0] * c(qv[2] + qm[0])
    m3x = m2x + lm[1] * s(qv[2] + qm[0] + qm[1])
    m3y = m2y - lm[1] * c(qv[2] + qm[0] + qm[1])
    return np.array([[1.0, 1, 1], [m1x, m2x, m3x], [m1y, m2y, m3y]])


def n_two_uvms_two_arms(qv, qm, qt, qr, lv3, lm, ym):
    """C.86 (A.17 with C.85): N (12 × 33), column order [v1 m11 m12 v2 m21 m22 t r11 r12 r21 r22].

    ``qv`` = [qv1, qv2]; ``qm``, ``qr``, ``ym`` are dicts keyed (i, j).
    """
    blocks = [vehicle_inertial(qv[0]), arm_inertial(qv[0], qm[1, 1], lv3, lm, ym[1, 1]),
              arm_inertial(qv[0], qm[1, 2], lv3, lm, ym[1, 2]), vehicle_inertial(qv[1]),
              arm_inertial(qv[1], qm[2, 1], lv3, lm, ym[2, 1]), arm_inertial(qv[1], qm[2, 2], lv3, lm, ym[2, 2]),
              task_inertial(qt)] + [grasp_inertial(qr[k], qt) for k in ((1, 1), (1, 2), (2, 1), (2, 2))]
    d = np.hstack(blocks)
    b = b_two_uvms_two_arms()
    return np.vstack([d * row for row in b])


def b_two_uvms_two_arms():
    """C.85."""
    groups = [[1, 1, 0, 0, 0, 0, -1, -1, 0, 0, 0], [1, 0, 1, 0, 0, 0, -1, 0, -1, 0, 0],
              [0, 0, 0, 1, 1, 0, -1, 0, 0, -1, 0], [0, 0, 0, 1, 0, 1, -1, 0, 0, 0, -1]]
    return np.array([np.repeat(g, 3) for g in groups], dtype=int)
