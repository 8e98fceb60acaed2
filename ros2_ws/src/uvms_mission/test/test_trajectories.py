"""Tests of uvms_mission.trajectories: analytic values, derivatives, joins, errors."""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

from uvms_mission.trajectories import (
    Const,
    Delayed,
    Handoff,
    LinearPoly,
    SequenceGenerator,
    Spline,
    TrajectoryError,
    TrajectoryGenerator,
    TrajectorySample,
    Transition,
    transition_duration,
)
from uvms_mission.trajectories.spline import _solve_tridiagonal

# Path of the thesis's Listing 4: x = 0, 1, -0.5, 0 at t = 0, 1.5, 3.5, 4 s.
LISTING4_TIMES = [0.0, 1.5, 3.5, 4.0]
LISTING4_POSITIONS = [0.0, 1.0, -0.5, 0.0]


def s(tau):
    return 10 * tau**3 - 15 * tau**4 + 6 * tau**5


def ds(tau):
    return 30 * tau**2 - 60 * tau**3 + 30 * tau**4


def dds(tau):
    return 60 * tau - 180 * tau**2 + 120 * tau**3


def state(generator: TrajectoryGenerator, t: float) -> np.ndarray:
    sample = generator.at(t)
    return np.array([sample.position, sample.velocity, sample.acceleration])


def one_sided(generator: TrajectoryGenerator, t: float, side: float, eps: float = 1e-7):
    """(position, velocity, acceleration) limits at t from the left (side=-1) or right (+1).

    Extrapolated linearly from two nearby samples to cancel the first-order term.
    """
    near = state(generator, t + side * eps)
    far = state(generator, t + 2 * side * eps)
    return 2 * near - far


def generators() -> dict[str, TrajectoryGenerator]:
    linear = LinearPoly(LISTING4_TIMES, LISTING4_POSITIONS)
    spline = Spline(
        [0.0, 1.0, 2.5, 4.0], [0.0, 1.0, 0.5, 2.0], start_velocity=0.3, end_velocity=-0.2
    )
    natural = Spline([0.0, 1.0, 2.5, 4.0], [0.0, 1.0, 0.5, 2.0], boundary="natural")
    smooth = SequenceGenerator.through_waypoints(
        [0.0, 1.0, 2.0, 4.0, 5.0], [0.0, 1.0, 3.0, 2.0, 2.5]
    )
    mixed = SequenceGenerator(
        [
            Spline([0.0, 2.0, 4.0], [0.0, 1.0, 1.5]),
            LinearPoly([4.0, 6.0], [1.5, 2.5]),
            Const(2.5, 6.0, 8.0),
        ]
    )
    transition = Transition(
        TrajectorySample(0.2, -0.5, 0.3), 1.0, 2.0, TrajectorySample(1.0, 0.4, -0.1)
    )
    handoff = Handoff(TrajectorySample(0.3, 0.8, -0.2), 1.0, linear, 0.7)
    return {
        "linear": linear,
        "spline": spline,
        "natural": natural,
        "const": Const(1.25, -1.0, 3.0),
        "smooth_sequence": smooth,
        "mixed_sequence": mixed,
        "transition": transition,
        "handoff": handoff,
    }


GENERATORS = generators()


# --------------------------------------------------------------------------- #
# LinearPoly
# --------------------------------------------------------------------------- #


def test_linear_poly_matches_the_quintic_formula_on_every_segment():
    g = LinearPoly(LISTING4_TIMES, LISTING4_POSITIONS)
    rng = np.random.default_rng(1)
    for i in range(3):
        t0, t1 = LISTING4_TIMES[i], LISTING4_TIMES[i + 1]
        q0, q1 = LISTING4_POSITIONS[i], LISTING4_POSITIONS[i + 1]
        T, D = t1 - t0, q1 - q0
        tau = rng.uniform(0.0, 1.0, 20)
        p, v, a = g.sample(t0 + tau * T)
        np.testing.assert_allclose(p, q0 + D * s(tau), atol=1e-12)
        np.testing.assert_allclose(v, D * ds(tau) / T, atol=1e-12)
        np.testing.assert_allclose(a, D * dds(tau) / T**2, atol=1e-11)


def test_linear_poly_stops_at_every_waypoint_and_peaks_mid_segment():
    g = LinearPoly(LISTING4_TIMES, LISTING4_POSITIONS)
    for t, q in zip(LISTING4_TIMES, LISTING4_POSITIONS):
        np.testing.assert_allclose(state(g, t), [q, 0.0, 0.0], atol=1e-12)
    # Segment 1: D = -1.5 over T = 2 s, peak velocity 15 D / (8 T) at mid-segment.
    np.testing.assert_allclose(state(g, 2.5), [0.25, 15 * -1.5 / 16, 0.0], atol=1e-12)
    # Peak acceleration 10 D / (sqrt(3) T^2) at tau = (3 - sqrt(3)) / 6.
    tau = (3 - math.sqrt(3)) / 6
    assert g.at(1.5 + 2 * tau).acceleration == pytest.approx(10 * -1.5 / (math.sqrt(3) * 4))


def test_linear_poly_steps_follow_the_thesis_listing4_interval():
    g = LinearPoly(LISTING4_TIMES, LISTING4_POSITIONS)
    steps = list(g.steps(0.1))
    assert len(steps) == 41  # h = 0..40 in Listing 4
    times = [t for t, _ in steps]
    assert times[0] == 0.0 and times[-1] == 4.0
    np.testing.assert_allclose(np.diff(times), 0.1, atol=1e-12)
    assert steps[15][1].position == pytest.approx(1.0)  # h = 15 is the waypoint at 1.5 s
    assert steps[35][1].position == pytest.approx(-0.5)
    for t, sample in steps:
        assert sample == g.at(t)


def test_steps_snap_a_rounded_last_step_onto_the_end_time():
    # 0.1 + 6 * 0.1 = 0.7000000000000001 > 0.7 in floating point.
    g = Spline([0.1, 0.4, 0.7], [0.0, 1.0, 1.5], end_velocity=2.0)
    t, last = list(g.steps(0.1))[-1]
    assert t == 0.7
    assert last.velocity == pytest.approx(2.0)  # the clamped end velocity, not the hold


def test_steps_with_a_step_that_does_not_divide_the_duration_keeps_the_step():
    g = Const(2.0, 0.0, 1.0)
    times = g.step_times(0.3)
    np.testing.assert_allclose(times, [0.0, 0.3, 0.6, 0.9])


# --------------------------------------------------------------------------- #
# Spline
# --------------------------------------------------------------------------- #


def cubic(t):
    return 0.5 - 0.2 * t + 0.3 * t**2 - 0.05 * t**3


def test_clamped_spline_reproduces_a_cubic_with_its_exact_end_velocities():
    times = np.array([0.0, 0.7, 1.5, 2.0, 3.2, 4.0])
    dcubic = lambda t: -0.2 + 0.6 * t - 0.15 * t**2  # noqa: E731
    g = Spline(times, cubic(times), start_velocity=dcubic(0.0), end_velocity=dcubic(4.0))
    t = np.random.default_rng(2).uniform(0.0, 4.0, 50)
    p, v, a = g.sample(t)
    np.testing.assert_allclose(p, cubic(t), atol=1e-12)
    np.testing.assert_allclose(v, dcubic(t), atol=1e-12)
    np.testing.assert_allclose(a, 0.6 - 0.3 * t, atol=1e-11)


def test_clamped_spline_default_starts_and_ends_at_rest_through_the_waypoints():
    times, positions = [0.0, 1.0, 2.5, 4.0], [0.0, 1.0, 0.5, 2.0]
    g = Spline(times, positions)
    p, v, _ = g.sample(np.array(times))
    np.testing.assert_allclose(p, positions, atol=1e-12)
    assert v[0] == pytest.approx(0.0, abs=1e-12) and v[-1] == pytest.approx(0.0, abs=1e-12)


def test_natural_spline_has_zero_end_accelerations_and_is_c2_at_the_knots():
    times, positions = [0.0, 1.0, 2.5, 4.0], [0.0, 1.0, 0.5, 2.0]
    g = Spline(times, positions, boundary="natural")
    np.testing.assert_allclose(g.sample(np.array(times))[0], positions, atol=1e-12)
    assert g.at(0.0).acceleration == pytest.approx(0.0, abs=1e-12)
    assert g.at(4.0).acceleration == pytest.approx(0.0, abs=1e-12)
    assert abs(g.at(1.0).acceleration) > 0.1  # not vacuous: the knots do bend
    for knot in times[1:-1]:
        np.testing.assert_allclose(one_sided(g, knot, -1), one_sided(g, knot, +1), atol=1e-6)


def test_natural_spline_through_collinear_points_is_the_line():
    g = Spline([0.0, 1.0, 3.0], [1.0, 3.0, 7.0], boundary="natural")
    np.testing.assert_allclose(state(g, 2.2), [5.4, 2.0, 0.0], atol=1e-12)


def test_tridiagonal_solver_matches_dense_solve():
    rng = np.random.default_rng(3)
    n = 7
    lower, upper = rng.uniform(-1, 1, n - 1), rng.uniform(-1, 1, n - 1)
    diagonal = 3.0 + rng.uniform(0, 1, n)
    rhs = rng.uniform(-1, 1, n)
    dense = np.diag(diagonal) + np.diag(lower, -1) + np.diag(upper, 1)
    np.testing.assert_allclose(
        _solve_tridiagonal(lower, diagonal, upper, rhs), np.linalg.solve(dense, rhs)
    )


# --------------------------------------------------------------------------- #
# Const and the hold outside the interval
# --------------------------------------------------------------------------- #


def test_const_is_constant_and_held_outside():
    g = Const(-0.7, 1.0, 2.0)
    t = np.array([-5.0, 1.0, 1.3, 2.0, 9.0])
    p, v, a = g.sample(t)
    np.testing.assert_array_equal(p, -0.7)
    np.testing.assert_array_equal(v, 0.0)
    np.testing.assert_array_equal(a, 0.0)


def test_outside_the_interval_the_boundary_position_is_held_at_rest():
    g = Spline([0.0, 1.0, 2.0], [0.0, 1.0, 3.0], start_velocity=1.0, end_velocity=2.0)
    assert g.at(2.0).velocity == pytest.approx(2.0)  # inside: the clamped value
    assert state(g, 2.5).tolist() == [pytest.approx(3.0), 0.0, 0.0]
    assert state(g, -1.0).tolist() == [pytest.approx(0.0), 0.0, 0.0]


def test_sequence_holds_the_last_position_after_its_end():
    g = GENERATORS["smooth_sequence"]
    np.testing.assert_allclose(state(g, 7.0), [2.5, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(state(g, -3.0), [0.0, 0.0, 0.0], atol=1e-12)


# --------------------------------------------------------------------------- #
# Properties shared by every generator
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_velocity_and_acceleration_match_central_differences(name):
    g = GENERATORS[name]
    h = 1e-5
    rng = np.random.default_rng(zlib.crc32(name.encode()))  # str hash() differs per process
    t = rng.uniform(g.start_time + 1e-3, g.end_time - 1e-3, 40)
    p, v, a = g.sample(t)
    p_plus, v_plus, _ = g.sample(t + h)
    p_minus, v_minus, _ = g.sample(t - h)
    scale = 1.0 + np.max(np.abs(v))
    np.testing.assert_allclose(v, (p_plus - p_minus) / (2 * h), atol=1e-6 * scale)
    a_scale = 1.0 + np.max(np.abs(a))
    np.testing.assert_allclose(a, (v_plus - v_minus) / (2 * h), atol=1e-5 * a_scale)
    # Acceleration against the second central difference of position.
    k = 1e-4
    p_plus, _, _ = g.sample(t + k)
    p_minus, _, _ = g.sample(t - k)
    np.testing.assert_allclose(a, (p_plus - 2 * p + p_minus) / k**2, atol=1e-4 * a_scale)


@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_vectorised_sample_equals_at_pointwise(name):
    g = GENERATORS[name]
    margin = 0.5 * g.duration
    t = np.concatenate(
        (
            np.random.default_rng(4).uniform(g.start_time - margin, g.end_time + margin, 30),
            [g.start_time, g.end_time],
        )
    )
    p, v, a = g.sample(t.reshape(4, 8))
    for ti, pi, vi, ai in zip(t, p.ravel(), v.ravel(), a.ravel()):
        assert g.at(ti) == TrajectorySample(pi, vi, ai)


@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_position_velocity_and_acceleration_are_continuous_inside(name):
    g = GENERATORS[name]
    t = np.linspace(g.start_time, g.end_time, 20001)
    p, v, a = g.sample(t)
    dt = t[1] - t[0]
    # Bounded increments over a fine grid: no jump anywhere inside the interval.
    assert np.max(np.abs(np.diff(p))) < 50 * dt * (1 + np.max(np.abs(v)))
    assert np.max(np.abs(np.diff(v))) < 50 * dt * (1 + np.max(np.abs(a)))
    assert np.max(np.abs(np.diff(a))) < 1e-2 * (1 + np.max(np.abs(a)))


# --------------------------------------------------------------------------- #
# SequenceGenerator
# --------------------------------------------------------------------------- #


def test_continuous_sequence_has_no_velocity_jump_at_its_joins():
    times, positions = [0.0, 1.0, 2.0, 4.0, 5.0], [0.0, 1.0, 3.0, 2.0, 2.5]
    g = SequenceGenerator.through_waypoints(times, positions)
    for j, t in enumerate(times[1:-1]):
        before = one_sided(g, t, -1)
        after = one_sided(g, t, +1)
        assert abs(before[0] - after[0]) < 1e-9
        assert abs(before[1] - after[1]) < 1e-9
        assert abs(before[2] - after[2]) < 1e-6
        np.testing.assert_allclose(
            state(g, t)[:2], [positions[j + 1], g.join_velocities[j]], atol=1e-12
        )
    # Not vacuous: monotone joins are passed with a non-zero velocity (PCHIP harmonic mean).
    # Join 0: secants 1 and 2 over 1 s each -> (3 + 3) / (3/1 + 3/2) = 4/3.
    assert g.join_velocities[0] == pytest.approx(4.0 / 3.0)
    # Join 1 reverses the motion (secants 2 and -0.5): the variable stops there.
    assert g.join_velocities[1] == 0.0
    # Join 2: secants -0.5 (2 s) and 0.5 (1 s) -> a reversal too; join 2 stops.
    assert g.join_velocities[2] == 0.0


def test_sequence_pieces_have_equal_left_and_right_limits_exactly():
    g = SequenceGenerator.through_waypoints([0.0, 1.0, 2.5, 3.0], [0.0, 1.0, 2.0, 4.0])
    for j in range(2):
        t = np.array([g.generators[j + 1].start_time])
        # Left piece j evaluated at its end, right piece j+1 at its start.
        left = np.ravel(g.generators[j]._evaluate(t)) + _correction_on_piece(g, j, t)
        right = np.ravel(g.generators[j + 1]._evaluate(t)) + _correction_on_piece(g, j + 1, t)
        assert np.all(np.abs(left - right) < 1e-9), (j, left, right)
        assert abs(left[1]) > 0.5  # moving through the join


def _correction_on_piece(g: SequenceGenerator, piece: int, t: np.ndarray) -> np.ndarray:
    """The sequence's correction polynomial of one piece, evaluated at t (no dispatch)."""
    poly = g._correction
    u = t - poly.knots[piece]
    return np.array(
        [
            np.polynomial.polynomial.polyval(u, poly.position[piece])[0],
            np.polynomial.polynomial.polyval(u, poly.velocity[piece])[0],
            np.polynomial.polynomial.polyval(u, poly.acceleration[piece])[0],
        ]
    )


def test_continuous_segments_are_quintic_hermite_between_the_join_states():
    times, positions = [0.0, 1.0, 3.0], [0.0, 1.0, 2.0]
    g = SequenceGenerator.through_waypoints(times, positions)
    v = g.join_velocities[0]
    # Secants 1 (1 s) and 0.5 (2 s): w_L = 1 + 4 = 5, w_R = 2 + 2 = 4 -> 9 / (5 + 8) = 9/13.
    assert v == pytest.approx(9.0 / 13.0)
    # First segment: p0 = 0, v0 = 0, p1 = 1, v1 = v, accelerations 0, T = 1.
    tau = np.linspace(0.0, 1.0, 11)
    h11 = -4 * tau**3 + 7 * tau**4 - 3 * tau**5  # quintic Hermite basis of v1 (T = 1)
    np.testing.assert_allclose(g.sample(tau)[0], s(tau) + v * h11, atol=1e-12)


def test_stop_join_gives_zero_velocity_and_acceleration():
    times, positions = [0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 2.0, 3.0]
    g = SequenceGenerator.through_waypoints(times, positions, stops=[False, True])
    np.testing.assert_allclose(state(g, 2.0), [2.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(one_sided(g, 2.0, -1), [2.0, 0.0, 0.0], atol=1e-6)
    assert g.at(1.0).velocity == pytest.approx(1.0)  # the other join keeps moving


def test_all_stop_sequence_equals_linear_poly():
    g = SequenceGenerator.through_waypoints(LISTING4_TIMES, LISTING4_POSITIONS, stops=True)
    reference = LinearPoly(LISTING4_TIMES, LISTING4_POSITIONS)
    t = np.linspace(-1.0, 5.0, 301)
    for ours, theirs in zip(g.sample(t), reference.sample(t)):
        np.testing.assert_allclose(ours, theirs, atol=1e-12)


def test_mixed_sequence_spline_linear_const_is_smooth_at_joins():
    g = GENERATORS["mixed_sequence"]
    for t in (4.0, 6.0):
        before, after = one_sided(g, t, -1), one_sided(g, t, +1)
        assert np.all(np.abs(before[:2] - after[:2]) < 1e-9)
    assert g.at(4.0).position == pytest.approx(1.5)
    assert g.at(4.0).velocity > 0.1  # passes the spline->segment join without stopping
    # The Const after a rest-to-rest segment is left untouched.
    np.testing.assert_allclose(g.sample(np.linspace(6.0, 8.0, 9))[0], 2.5, atol=1e-12)


def test_join_into_a_bending_spline_is_continuous_in_acceleration():
    spline = Spline([1.0, 2.0, 3.0], [1.0, 3.0, 2.0])
    assert abs(spline.at(1.0).acceleration) > 1.0  # the spline's own start bends
    g = SequenceGenerator([LinearPoly([0.0, 1.0], [0.0, 1.0]), spline])
    before, after = one_sided(g, 1.0, -1), one_sided(g, 1.0, +1)
    assert np.all(np.abs(before[:2] - after[:2]) < 1e-9)
    np.testing.assert_allclose([before[2], after[2], g.at(1.0).acceleration], 0.0, atol=1e-6)
    assert g.at(1.0).velocity == pytest.approx(g.join_velocities[0]) and g.join_velocities[0] > 1.0


def test_sequence_of_sequences_stays_smooth():
    first = SequenceGenerator.through_waypoints([0.0, 1.0, 2.0], [0.0, 1.0, 2.0])
    second = SequenceGenerator.through_waypoints([2.0, 3.0, 4.0], [2.0, 3.0, 4.0])
    g = SequenceGenerator([first, second])
    assert g.join_velocities == (pytest.approx(1.0),)
    before, after = one_sided(g, 2.0, -1), one_sided(g, 2.0, +1)
    assert np.all(np.abs(before[:2] - after[:2]) < 1e-9)


# --------------------------------------------------------------------------- #
# Transition and handoff
# --------------------------------------------------------------------------- #


def test_transition_starts_at_the_given_state_and_ends_at_the_target():
    start, target = TrajectorySample(0.2, -0.5, 0.3), TrajectorySample(1.0, 0.4, -0.1)
    g = Transition(start, 1.0, 2.0, target)
    np.testing.assert_allclose(state(g, 1.0), [0.2, -0.5, 0.3], atol=1e-12)
    np.testing.assert_allclose(state(g, 3.0), [1.0, 0.4, -0.1], atol=1e-12)
    assert g.initial == start and g.target == target


def test_transition_acceleration_defaults_to_zero():
    g = Transition(TrajectorySample(1.0, 2.0), 0.0, 1.0, TrajectorySample(3.0))
    np.testing.assert_allclose(state(g, 0.0), [1.0, 2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(state(g, 1.0), [3.0, 0.0, 0.0], atol=1e-12)


def test_transition_to_a_generator_reaches_its_state_at_the_end_time():
    ramp = LinearPoly([0.0, 10.0], [0.0, 0.78])  # the section 7.1.2 yaw ramp
    g = Transition(TrajectorySample(0.1, 0.2), 3.0, 1.0, ramp)
    np.testing.assert_allclose(state(g, 4.0), state(ramp, 4.0), atol=1e-12)
    assert abs(ramp.at(4.0).velocity) > 0.05


def test_handoff_is_continuous_in_position_velocity_and_acceleration():
    ramp = LinearPoly([0.0, 10.0], [0.0, 0.78])
    current = TrajectorySample(0.3, -0.4, 0.1)
    g = Handoff(current, 2.0, ramp, 1.5)
    np.testing.assert_allclose(state(g, 2.0), [0.3, -0.4, 0.1], atol=1e-12)
    before, after = one_sided(g, 3.5, -1), one_sided(g, 3.5, +1)
    np.testing.assert_allclose(after, state(ramp, 3.5), atol=1e-6)
    assert np.all(np.abs(before[:2] - after[:2]) < 1e-9)
    assert abs(before[2] - after[2]) < 1e-6
    t = np.linspace(3.5, 10.0, 50)
    for ours, theirs in zip(g.sample(t), ramp.sample(t)):
        np.testing.assert_allclose(ours, theirs, atol=1e-12)
    assert (g.start_time, g.end_time) == (2.0, 10.0)


def test_handoff_past_the_generator_end_lands_on_its_held_position():
    g = Handoff(TrajectorySample(0.0, 1.0), 5.0, Const(2.0, 0.0, 1.0), 2.0)
    np.testing.assert_allclose(state(g, 7.0), [2.0, 0.0, 0.0], atol=1e-12)
    assert g.end_time == 7.0


def test_transition_duration_rest_to_rest_is_the_analytic_bound():
    for distance, v_max, a_max in ((1.0, 1.0, 1.0), (2.2, 0.5, 2.0), (-0.78, 2.0, 0.3)):
        T = transition_duration(
            TrajectorySample(0.5),
            TrajectorySample(0.5 + distance),
            max_velocity=v_max,
            max_acceleration=a_max,
        )
        by_velocity = 15 * abs(distance) / (8 * v_max)
        by_acceleration = math.sqrt(10 * abs(distance) / (math.sqrt(3) * a_max))
        assert T == pytest.approx(max(by_velocity, by_acceleration), rel=1e-8)


def test_transition_duration_respects_limits_and_is_tight():
    start, target = TrajectorySample(0.0, 0.6, 0.2), TrajectorySample(2.0, -0.3, 0.0)
    T = transition_duration(start, target, max_velocity=1.0, max_acceleration=0.8)
    t = np.linspace(0.0, T, 20001)
    _, v, a = Transition(start, 0.0, T, target).sample(t)
    assert np.max(np.abs(v)) <= 1.0 + 1e-12 and np.max(np.abs(a)) <= 0.8 + 1e-12
    shorter = Transition(start, 0.0, 0.99 * T, target).peaks()
    assert shorter[0] > 1.0 or shorter[1] > 0.8


def test_transition_duration_with_a_generator_target():
    ramp = LinearPoly([0.0, 10.0], [0.0, 0.78])
    T = transition_duration(
        TrajectorySample(0.5, 0.0), ramp, max_velocity=0.5, max_acceleration=0.5, t0=2.0
    )
    v, a = Transition(TrajectorySample(0.5, 0.0), 2.0, T, ramp).peaks()
    assert v <= 0.5 and a <= 0.5
    assert max(v / 0.5, a / 0.5) == pytest.approx(1.0, rel=1e-6)


def test_transition_peaks_are_exact():
    g = Transition(TrajectorySample(0.0), 0.0, 2.0, TrajectorySample(3.0))
    v, a = g.peaks()
    assert v == pytest.approx(15 * 3.0 / (8 * 2.0))
    assert a == pytest.approx(10 * 3.0 / (math.sqrt(3) * 4.0))


# --------------------------------------------------------------------------- #
# Errors
# --------------------------------------------------------------------------- #

W = ([0.0, 1.0, 2.0], [0.0, 1.0, 2.0])  # three waypoints: two segments, one join


def _limits(**overrides):
    arguments = {"max_velocity": 1.0, "max_acceleration": 1.0, **overrides}
    return lambda: transition_duration(TrajectorySample(0.0), TrajectorySample(1.0), **arguments)


ERROR_CASES = [
    # (id, call, pattern the message must match: argument name and reason)
    ("nan waypoint", lambda: LinearPoly([0.0, 1.0, 2.0], [0.0, math.nan, 1.0]),
     r"positions\[1\] must be finite"),
    ("inf time", lambda: Spline([0.0, math.inf], [0.0, 1.0]), r"times\[1\] must be finite"),
    ("text position", lambda: LinearPoly([0.0, 1.0], ["a", 1.0]),
     r"positions must be an array of real numbers"),
    ("repeated time", lambda: LinearPoly([0.0, 1.0, 1.0], [0.0, 1.0, 2.0]),
     r"times must be strictly increasing, got times\[2\]=1.0 after times\[1\]=1.0"),
    ("decreasing times", lambda: Spline([0.0, 2.0, 1.0], [0.0, 1.0, 2.0]),
     r"times must be strictly increasing"),
    ("one waypoint", lambda: LinearPoly([0.0], [1.0]),
     r"positions: at least 2 waypoints are needed, got 1"),
    ("one spline waypoint", lambda: Spline([0.0], [1.0]), r"positions: at least 2 waypoints"),
    ("one sequence waypoint", lambda: SequenceGenerator.through_waypoints([0.0], [1.0]),
     r"positions: at least 2 waypoints"),
    ("mismatched lengths", lambda: Spline([0.0, 1.0, 2.0], [0.0, 1.0]),
     r"times and positions must have the same length, got 3 and 2"),
    ("2-d waypoints", lambda: LinearPoly([[0.0, 1.0]], [[0.0, 1.0]]),
     r"times must be one-dimensional"),
    ("bad boundary", lambda: Spline(*W, boundary="periodic"),
     r"boundary must be 'clamped' or 'natural', got 'periodic'"),
    ("natural with velocity", lambda: Spline(*W, boundary="natural", start_velocity=1.0),
     r"start_velocity is only used with boundary='clamped'"),
    ("nan end velocity", lambda: Spline(*W, end_velocity=math.nan), r"end_velocity must be finite"),
    ("const zero duration", lambda: Const(1.0, 2.0, 2.0),
     r"duration must be positive: end_time=2.0 is not after start_time=2.0"),
    ("const negative duration", lambda: Const(1.0, 2.0, 1.0), r"duration must be positive"),
    ("const nan value", lambda: Const(math.nan, 0.0, 1.0), r"value must be finite"),
    ("const inf end", lambda: Const(1.0, 0.0, math.inf), r"end_time must be finite"),
    ("const boolean value", lambda: Const(True, 0.0, 1.0), r"value must be a real number"),
    ("transition zero duration",
     lambda: Transition(TrajectorySample(0.0), 0.0, 0.0, TrajectorySample(1.0)),
     r"duration must be positive, got 0.0"),
    ("transition negative duration",
     lambda: Transition(TrajectorySample(0.0), 0.0, -1.0, TrajectorySample(1.0)),
     r"duration must be positive, got -1.0"),
    ("transition nan t0",
     lambda: Transition(TrajectorySample(0.0), math.nan, 1.0, TrajectorySample(1.0)),
     r"t0 must be finite"),
    ("transition bad start", lambda: Transition((0.0, 0.0), 0.0, 1.0, TrajectorySample(1.0)),
     r"start must be a TrajectorySample, got tuple"),
    ("transition bad target", lambda: Transition(TrajectorySample(0.0), 0.0, 1.0, 3.0),
     r"target must be a TrajectorySample or a TrajectoryGenerator, got float"),
    ("sample nan velocity", lambda: TrajectorySample(0.0, math.nan),
     r"TrajectorySample.velocity must be finite"),
    ("sample inf position", lambda: TrajectorySample(math.inf),
     r"TrajectorySample.position must be finite"),
    ("sample text acceleration", lambda: TrajectorySample(0.0, 0.0, "fast"),
     r"TrajectorySample.acceleration must be a real number"),
    ("at nan", lambda: Const(1.0, 0.0, 1.0).at(math.nan), r"\bt must be finite"),
    ("sample nan time", lambda: Const(1.0, 0.0, 1.0).sample([0.0, math.nan]),
     r"times\[1\] must be finite"),
    ("steps zero dt", lambda: list(Const(1.0, 0.0, 1.0).steps(0.0)), r"dt must be positive"),
    ("steps negative dt", lambda: Const(1.0, 0.0, 1.0).step_times(-0.1), r"dt must be positive"),
    ("empty sequence", lambda: SequenceGenerator([]),
     r"generators must contain at least one generator"),
    ("sequence of numbers", lambda: SequenceGenerator([Const(1.0, 0.0, 1.0), 2.0]),
     r"generators\[1\] must be a TrajectoryGenerator, got float"),
    ("sequence not iterable", lambda: SequenceGenerator(5), r"generators must be an iterable"),
    ("sequence gap", lambda: SequenceGenerator([Const(1.0, 0.0, 1.0), Const(1.0, 1.5, 2.0)]),
     r"join 0 does not abut in time: generator 0 ends at t=1.0 s but generator 1 starts at t=1.5"),
    ("sequence overlap",
     lambda: SequenceGenerator([Const(0.0, 0.0, 1.0), Const(0.0, 1.0, 2.0), Const(0.0, 1.9, 3.0)]),
     r"join 1 does not abut in time"),
    ("sequence position mismatch",
     lambda: SequenceGenerator([LinearPoly(*W), Const(2.5, 2.0, 3.0)]),
     r"position mismatch at join 0 .*generator 0 ends at 2.0 but generator 1 starts at 2.5"),
    ("sequence bad tolerance",
     lambda: SequenceGenerator([Const(0.0, 0.0, 1.0)], time_tolerance=math.nan),
     r"time_tolerance must be finite"),
    ("sequence negative tolerance",
     lambda: SequenceGenerator([Const(0.0, 0.0, 1.0)], position_tolerance=-1e-9),
     r"position_tolerance must not be negative"),
    ("stops length", lambda: SequenceGenerator.through_waypoints(*W, stops=[True, False]),
     r"stops must have one flag per join \(1 for 2 generators\), got 2"),
    ("stops not flags", lambda: SequenceGenerator.through_waypoints(*W, stops=["no"]),
     r"stops\[0\] must be True or False"),
    ("stops not iterable", lambda: SequenceGenerator.through_waypoints(*W, stops=1),
     r"stops must be True, False or one flag per join"),
    ("handoff bad generator",
     lambda: Handoff(TrajectorySample(0.0), 0.0, TrajectorySample(1.0), 1.0),
     r"generator must be a TrajectoryGenerator, got TrajectorySample"),
    ("handoff zero duration",
     lambda: Handoff(TrajectorySample(0.0), 0.0, Const(1.0, 0.0, 2.0), 0.0),
     r"duration must be positive"),
    ("negative velocity limit", _limits(max_velocity=-1.0), r"max_velocity must be positive"),
    ("nan acceleration limit", _limits(max_acceleration=math.nan),
     r"max_acceleration must be finite"),
    ("duration bounds", _limits(min_duration=2.0, max_duration=1.0),
     r"max_duration must be larger than min_duration=2.0 s"),
    ("start too fast",
     lambda: transition_duration(TrajectorySample(0.0, 2.0), TrajectorySample(1.0),
                                 max_velocity=1.0, max_acceleration=1.0),
     r"max_velocity=1.0 is below \|start.velocity\|=2.0"),
    ("target accelerating too much",
     lambda: transition_duration(TrajectorySample(0.0), TrajectorySample(1.0, 0.0, -3.0),
                                 max_velocity=1.0, max_acceleration=1.0),
     r"max_acceleration=1.0 is below \|target.acceleration\|=3.0"),
    ("duration bad target",
     lambda: transition_duration(TrajectorySample(0.0), 1.0, max_velocity=1.0,
                                 max_acceleration=1.0),
     r"target must be a TrajectorySample or a TrajectoryGenerator"),
    ("infeasible within max_duration",
     lambda: transition_duration(TrajectorySample(0.0), TrajectorySample(100.0), max_velocity=1.0,
                                 max_acceleration=1.0, max_duration=10.0),
     r"no duration in \[min_duration=0.001, max_duration=10.0\] s keeps"),
]


@pytest.mark.parametrize(
    ("build", "message"), [pytest.param(b, m, id=i) for i, b, m in ERROR_CASES]
)
def test_bad_input_raises_a_trajectory_error_naming_the_argument(build, message):
    with pytest.raises(TrajectoryError, match=message):
        build()


def test_trajectory_error_is_a_value_error():
    assert issubclass(TrajectoryError, ValueError)


def test_a_delayed_generator_is_the_generator_later_by_its_delay() -> None:
    inner = LinearPoly([1.0, 3.0], [0.5, 2.5])
    later = Delayed(inner, 4.0)
    assert (later.start_time, later.end_time) == (5.0, 7.0)
    for t in (4.0, 5.0, 5.7, 6.3, 7.0, 9.0):
        assert later.at(t) == pytest.approx(inner.at(t - 4.0))
    with pytest.raises(TrajectoryError, match="delay"):
        Delayed(inner, float("nan"))
    with pytest.raises(TrajectoryError, match="TrajectoryGenerator"):
        Delayed(1.0, 2.0)  # type: ignore[arg-type]
