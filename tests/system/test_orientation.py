"""Orientation without gimbal lock: CLIK on the rotation log map, vehicle pitch at ±90°.

The virtual task, piece and grasp chains and the vehicle chain keep roll-pitch-yaw
variables (what the files give), whose forward maps (angles → pose, rates → twist) are
smooth everywhere; the guidance only needs the inverse maps in the CLIK error, which is now
the pose error (position difference and log map of the rotation error, fed back as a twist),
and in the Davies solve, where a secondary vehicle at pitch ±π/2 loses one column of a
redundant N_s.  These tests show both on the 3d-pitch90 scene and check the equivalence
with the thesis's coordinate CLIK in the plane.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from uvms_core.kinematics.screws import wrap_angle, zyx_angles
from uvms_core.kinematics.solver import DaviesSolver
from uvms_core.scenario import load_scenario
from uvms_mission.mission_run import MissionStepper

from .independent_fk import SceneFK, rpy_pose
from .test_scenes3d import SCENARIOS, scenario

HALF_PI = math.pi / 2


def test_the_pitch90_run_stays_at_the_singularity_and_every_solve_is_well_conditioned() -> None:
    """Vehicle pitch π/2 throughout (secondary, within 0.02 rad), the task's pitch reference crosses
    π/2, and no solve is damped or worse conditioned than 300 (N_s 6×12, weighted)."""
    name = "3d-pitch90"
    stepper = MissionStepper(scenario(name))
    fk = SceneFK(scenario(name))
    worst_m = worst_rad = 0.0
    conditions, methods, pitch, task_pitch = [], set(), [], []
    for k in range(int(round(scenario(name).spec.time.duration / stepper.dt))):
        tick = stepper.tick(k * stepper.dt)
        conditions.append(tick.solve.condition)
        methods.add(tick.solve.method)
        q = dict(zip(stepper.variables, stepper.positions()))
        pitch.append(q["q_v5"])
        task_pitch.append(q["q_t5"])
        errors = fk.closure_errors(q)["t"]
        worst_m, worst_rad = max(worst_m, errors[0]), max(worst_rad, errors[1])
    print(f"3d-pitch90: max end-effector error {worst_m:.3g} m, {worst_rad:.3g} rad; "
          f"condition number of N_s W^-1/2 {min(conditions):.1f}..{max(conditions):.1f}")
    assert scenario(name).chains[0].spec.initial[4] == HALF_PI
    assert np.abs(np.array(pitch) - HALF_PI).max() < 0.02
    assert min(task_pitch) < HALF_PI - 0.1 and max(task_pitch) > HALF_PI + 0.1
    assert methods == {"weighted pseudo-inverse"} and max(conditions) < 300.0
    assert worst_m <= 1e-3 and worst_rad <= 1e-3


@pytest.mark.parametrize("offset", [-1e-3, -1e-6, 0.0, 1e-6, 1e-3])
def test_a_secondary_vehicle_at_pitch_90_loses_a_chain_direction_but_not_the_solve(offset: float) -> None:
    """At pitch π/2 the vehicle chain's six screws have rank 5 (yaw and roll axes coincide), yet the
    weighted N_s of the mobile state keeps full rank and the condition number it has at pitch 0.3."""
    def solve_at(pitch: float) -> tuple[int, float]:
        stepper = MissionStepper(scenario("3d-pitch90"))
        scene = stepper.scene
        scene.set_positions({"v1.theta": pitch})
        scene.close_virtual_chains()
        vehicle = scene.screws()[scene.chain_slice("v1")]
        result = stepper.solver.solve(np.zeros(len(stepper.solver.partition.primary)))
        assert result.rank == 6 and result.damping == 0.0
        return int(np.linalg.matrix_rank(vehicle, tol=1e-9)), result.condition

    rank, condition = solve_at(HALF_PI + offset)
    _, reference = solve_at(0.3)
    assert rank == (5 if offset == 0.0 else 6)
    assert condition < 1.5 * reference


def test_the_clik_orientation_error_is_the_log_map_where_rpy_differences_blow_up() -> None:
    """Near the task frame's pitch π/2 (|θ − π/2| < 2e-3) a 1e-4 rad turn of the last arm joint gives
    a rotation error of 1e-4 rad (Pinocchio's log map); the wrapped RPY difference of the thesis's
    coordinate CLIK is over ten times larger there."""
    stepper = MissionStepper(scenario("3d-pitch90"))
    k = 0
    while stepper.positions()[stepper.variables.index("q_t5")] < HALF_PI - 2e-3:
        stepper.tick(k * stepper.dt)
        k += 1
    scene, integrator = stepper.scene, stepper.integrator
    part = stepper.solver.partition
    q = scene.positions
    q[scene.indices(["m1.wrist_3_joint"])] += 1e-4
    _, _, error = integrator.rate(k * stepper.dt, q[part.secondary],
                                  lambda t: (q[part.primary], np.zeros(len(part.primary))))
    names = [stepper.variables[i] for i in part.primary]
    angles = [names.index(v) for v in ("q_t4", "q_t5", "q_t6")]
    true_angle = SceneFK(scenario("3d-pitch90")).closure_errors(dict(zip(stepper.variables, q)))["t"][1]
    assert abs(q[scene.indices(["t.theta"])][0] - HALF_PI) < 2e-3
    assert true_angle == pytest.approx(1e-4, rel=1e-2)
    assert np.linalg.norm(error[angles]) == pytest.approx(true_angle, rel=1e-6)
    rpy_difference = wrap_angle(q[part.primary][angles] - integrator.actual()[angles])
    print(f"rotation error {true_angle:.3g} rad; RPY difference {np.abs(rpy_difference).max():.3g} rad")
    assert np.abs(rpy_difference).max() > 10.0 * true_angle


def test_in_the_plane_the_pose_feedback_is_the_coordinate_clik_of_the_thesis() -> None:
    """§7.3.1 with an arm joint off by 1e-3 rad: q̇_s from the integrator (pose error fed back as a
    twist) equals Davies' solve of q̇_p = q̇_d + K_p wrap(q_d − q_a) (Eqs. 7.2–7.3) to 1e-12."""
    stepper = MissionStepper(load_scenario(SCENARIOS / "7.3.1.yaml"))
    scene, integrator, solver = stepper.scene, stepper.integrator, stepper.solver
    part = solver.partition
    q = scene.positions
    q[scene.indices(["m1.q2"])] += 1e-3
    q_p, qdot_d = q[part.primary], np.linspace(-0.1, 0.1, len(part.primary))
    qdot_s, _, error = integrator.rate(0.0, q[part.secondary], lambda t: (q_p, qdot_d))
    coordinates = wrap_angle(q_p - integrator.actual())
    coordinates = np.where(scene.revolute_mask[part.primary], coordinates, q_p - integrator.actual())
    expected = solver.solve(qdot_d + integrator.gains * coordinates).qdot_secondary
    assert np.abs(error).max() > 1e-4
    np.testing.assert_allclose(error, coordinates, atol=1e-12)
    np.testing.assert_allclose(qdot_s, expected, atol=1e-12)


def test_weights_do_not_change_a_square_block_or_make_it_look_singular() -> None:
    """A weight of 1e4 on one joint of a square N_s (stationary vehicle, 6-DOF arm) — as at the start of
    a smooth weight blend — gives the exact solution, condition number and no damping of W = I."""
    built = MissionStepper(scenario("3d-ur5-stationary"))
    primary = built.solver.partition.primary_variables
    rates = np.linspace(0.05, 0.3, len(primary))
    plain = DaviesSolver(built.scene, primary).solve(rates)
    stiff = DaviesSolver(built.scene, primary, weights={"m1.elbow_joint": 1e4}).solve(rates)
    assert stiff.method == plain.method == "inverse" and stiff.damping == 0.0
    assert stiff.condition == pytest.approx(plain.condition)
    np.testing.assert_allclose(stiff.qdot, plain.qdot, atol=1e-12)


@pytest.mark.parametrize("pitch", [HALF_PI, -HALF_PI, HALF_PI - 1e-9, -HALF_PI + 1e-7, 1.2])
def test_rpy_angles_reproduce_the_rotation_at_and_near_the_singularity(pitch: float) -> None:
    rotation = rpy_pose(0.0, 0.0, 0.0, 0.7, pitch, -0.4)[:3, :3]
    roll, theta, yaw = zyx_angles(rotation)
    assert np.abs(pin.rpy.rpyToMatrix(roll, theta, yaw) - rotation).max() < 1e-8
