"""Davies' law N q̇ = 0 for solved velocities, and loop closure by finite differences of position kinematics."""
from __future__ import annotations

import numpy as np
import pytest

from uvms_core.kinematics.scenarios import planar_scenarios, spatial_uvms

SCENARIOS = planar_scenarios() + [spatial_uvms(1, 1), spatial_uvms(2, 2)]
DT = 1e-6


@pytest.mark.parametrize("sc", SCENARIOS, ids=[sc.name for sc in SCENARIOS])
def test_solved_velocities_keep_every_circuit_closed(sc):
    rng = np.random.default_rng(7)
    s = sc.scene
    q0 = s.positions
    assert np.abs(s.closure_errors()).max() < 1e-12  # builders close the scene
    solver = sc.solver()
    qdot_p = rng.normal(size=len(solver.partition.primary))
    res = solver.solve(qdot_p)
    assert res.residual < 1e-10
    assert np.linalg.norm(s.network_matrix() @ res.qdot) < 1e-10
    assert np.linalg.norm(res.qdot_secondary) > 1e-2  # non-trivial motion
    s.set_positions(q0 + DT * res.qdot)
    closed = np.abs(s.closure_errors()).max()
    # a velocity that ignores Davies' law opens the circuits at first order
    wrong = res.qdot.copy()
    wrong[solver.partition.secondary] += rng.normal(size=len(solver.partition.secondary))
    s.set_positions(q0 + DT * wrong)
    opened = np.abs(s.closure_errors()).max()
    s.set_positions(q0)
    assert closed < 1e-9  # O(Δt²), far below the required 1e-6 per step
    assert opened > 1e-2 * DT
