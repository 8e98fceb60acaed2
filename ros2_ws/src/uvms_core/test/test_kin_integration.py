"""Integration with CLIK (Eqs. 7.2–7.3) and error-chain closure (A.20–A.26); the §7.1.1 task."""
from __future__ import annotations

import numpy as np
import pytest

from uvms_core.kinematics import ClikIntegrator, ErrorChainClosure, QuinticPath
from uvms_core.kinematics.scenarios import run_section_711, two_uvms_one_arm, uvms_one_arm


@pytest.fixture(scope="module")
def runs():
    return {m: run_section_711(m) for m in ("euler", "rk4")}


def test_section_711_euler_and_rk4(runs):
    euler, rk4 = runs["euler"], runs["rk4"]
    print(f"\n§7.1.1 max EE error: Euler {euler.max_position_error:.3e} m, RK4 {rk4.max_position_error:.3e} m")
    assert euler.steps == rk4.steps == 3200
    assert euler.max_position_error <= 1e-3
    assert rk4.max_position_error <= 1e-5
    assert rk4.max_position_error < euler.max_position_error
    assert euler.max_residual < 1e-10 and rk4.max_residual < 1e-10
    assert 0.6 < euler.min_q_m2 < 0.65  # DIGEST §7: q_m2 ∈ [0.62, 2.09]


def test_section_711_without_feedback_drifts_more():
    """Sanity check that CLIK matters: with K_p = 0 the Euler drift is much larger (DIGEST §7 item 8)."""
    sc = uvms_one_arm()
    s = sc.scene
    from uvms_core.kinematics.scenarios import section_711_reference
    ref = section_711_reference(s)
    integ = ClikIntegrator(sc.solver(), None, "euler")
    worst = 0.0
    for k in range(800):
        integ.step(k * 0.01, 0.01, ref)
        worst = max(worst, float(np.linalg.norm(s.link_pose("m")[:2, 3] - ref((k + 1) * 0.01)[0][3:5])))
    assert worst > 1e-3


def test_error_chain_closure_a22():
    """q̇_e = −K_e q_e (A.22) for the error chain of an opened loop."""
    sc = uvms_one_arm()
    s = sc.scene
    s.set_positions({"m.q1": -0.15, "m.q2": 2.07})  # open the loop: t stays, the arm moves
    closure = ErrorChainClosure(s, np.array([2.0, 3.0, 5.0]))
    q_e, bias = closure.bias()
    assert np.linalg.norm(q_e) > 1e-2
    solver = sc.solver()
    res = solver.solve(np.zeros(6), bias)
    assert res.residual < 1e-10
    dt = 1e-6
    s.set_positions(s.positions + dt * res.qdot)
    rate = (closure.errors() - q_e) / dt
    np.testing.assert_allclose(rate, -np.array([[2.0, 3.0, 5.0]]) * q_e, rtol=1e-4, atol=1e-6)


def test_error_chain_inner_loop_a27_closes_an_open_loop():
    sc = two_uvms_one_arm()
    s = sc.scene
    s.set_positions({"m1.q1": s.positions[s.indices(["m1.q1"])][0] + 0.05, "m2.q3": -0.1})
    assert np.abs(s.closure_errors()).max() > 1e-2
    passes = ErrorChainClosure(s, 1.0).settle(sc.solver())
    assert passes <= 8
    assert np.abs(s.closure_errors()).max() < 1e-10


def test_section_711_with_error_chains():
    run = run_section_711("euler", error_chain_gain=100.0)
    assert run.max_position_error <= 1e-3


def test_cooperative_clik_on_grasp_chains():
    """§7.3.1 first segment: the piece rotates −30° in 5 s; CLIK on r_i (50 translational, 10 rotational)."""
    sc = two_uvms_one_arm()
    s = sc.scene
    solver = sc.solver()
    part = solver.partition
    q0 = s.positions[part.primary]
    q1 = q0.copy()
    q1[part.primary_variables.index("t.psi")] -= np.radians(30.0)
    ref = QuinticPath([0.0, 5.0], np.array([q0, q1]))
    gains = {f"r{i}.{k}": g for i in (1, 2) for k, g in (("x", 50.0), ("y", 50.0), ("psi", 10.0))}
    integ = ClikIntegrator(solver, gains, "euler")
    r_idx = [part.primary_variables.index(f"r{i}.{k}") for i in (1, 2) for k in ("x", "y", "psi")]
    worst = 0.0
    for k in range(500):
        step = integ.step(k * 0.01, 0.01, ref)
        worst = max(worst, float(np.abs(step.error[r_idx]).max()))
    assert worst < 1e-3
    assert np.abs(s.closure_errors()).max() < 1e-3
    assert s.positions[s.indices(["t.psi"])][0] == pytest.approx(0.524 - np.radians(30.0))


def test_angle_error_wrapping_in_clik():
    """A heading reference of π − ε against an actual −π + ε gives a small error, not ≈ 2π."""
    sc = uvms_one_arm(q_m=(0.2, 1.9, np.pi - 1e-3 - 2.1))
    solver = sc.solver()
    integ = ClikIntegrator(solver, {"t": 10.0}, "euler")
    actual = integ.actual()
    target = actual.copy()
    target[5] = -np.pi + 1e-3
    step = integ.step(0.0, 0.01, lambda t: (target, np.zeros(6)))
    assert abs(step.error[5] - 2e-3) < 1e-9
