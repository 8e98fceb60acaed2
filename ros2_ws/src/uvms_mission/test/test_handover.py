"""The smooth handover's profiles (uvms_mission.handover), checked on dense samples."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_mission.handover import (
    anticipated_value,
    safe_stop_duration,
    stop_and_hold,
    stop_duration,
    stop_then_ramp,
    stopping_point,
)
from uvms_mission.trajectories import TrajectorySample

DENSE = 1e-4  # s


def profile(generator, start: float, end: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    times = np.arange(start, end + DENSE / 2, DENSE)
    q, v, a = generator.sample(times)[:3]
    return times, q, v, a


@pytest.mark.parametrize("velocity", [-2.5, -0.4, 0.7])
def test_the_stop_is_monotone_and_within_its_acceleration_bound(velocity: float) -> None:
    """q̇ = v (1 − τ)² (1 + 2τ): never changes sign, peak |q̈| = 3|v| / (2T) = the bound, ends at p + vT/2."""
    bound, t0 = 10.0, 3.0
    duration = stop_duration(velocity, bound)
    assert duration == pytest.approx(1.5 * abs(velocity) / bound)
    hold = stop_and_hold(TrajectorySample(0.2, velocity), t0, 10.0, bound, longest=1.0)
    times, q, v, a = profile(hold, t0, t0 + duration)
    tau = (times - t0) / duration
    assert np.allclose(v, velocity * (1 - tau) ** 2 * (1 + 2 * tau), atol=1e-9)
    assert np.all(v * velocity >= -1e-12)
    assert np.abs(a).max() == pytest.approx(bound, rel=1e-3)
    assert a[0] == pytest.approx(0.0, abs=1e-9) and a[-1] == pytest.approx(0.0, abs=1e-6)
    assert q[-1] == pytest.approx(stopping_point(0.2, velocity, duration), abs=1e-9)
    assert hold.at(t0 + duration + 1.0).position == pytest.approx(q[-1]) and hold.at(8.0).velocity == 0.0


def test_a_fast_vehicle_still_stops_within_the_longest_stop() -> None:
    hold = stop_and_hold(TrajectorySample(1.0, 3.0), 0.0, 10.0, max_acceleration=10.0, longest=0.1)
    assert hold.at(0.1).velocity == pytest.approx(0.0, abs=1e-12) and hold.at(0.05).velocity > 0.0
    assert stop_and_hold(TrajectorySample(1.0, 0.0), 0.0, 10.0).at(0.0) == TrajectorySample(1.0, 0.0, 0.0)


def test_stop_then_ramp_starts_at_the_state_and_ends_at_the_target_in_the_ramp_time() -> None:
    ramp = stop_then_ramp(TrajectorySample(0.3, -1.0), 5.0, 0.78, 1.0, max_acceleration=10.0)
    assert ramp.at(5.0).position == pytest.approx(0.3) and ramp.at(5.0).velocity == pytest.approx(-1.0)
    end = ramp.at(6.0)
    assert (end.position, end.velocity) == (pytest.approx(0.78), pytest.approx(0.0, abs=1e-9))
    _, q, _, _ = profile(ramp, 5.0, 6.0)
    assert q.min() == pytest.approx(stopping_point(0.3, -1.0, stop_duration(-1.0, 10.0)), abs=1e-9)


def test_the_stop_is_shortened_to_keep_half_the_distance_to_the_protected_value() -> None:
    """From 0.1 rad at −2 rad/s a 10 rad/s² stop would end at −0.2: it ends at 0.05 instead, half way to 0."""
    state = TrajectorySample(0.1, -2.0)
    assert stopping_point(0.1, -2.0, stop_duration(-2.0, 10.0)) < 0.0
    assert safe_stop_duration(state, 10.0, 1.0, limit=0.0) == pytest.approx(0.05)
    _, q, _, _ = profile(stop_then_ramp(state, 0.0, 0.78, 1.0, 10.0, limit=0.0), 0.0, 1.0)
    assert q.min() == pytest.approx(0.05, abs=1e-9)
    moving_away = TrajectorySample(0.1, 2.0)
    assert safe_stop_duration(moving_away, 10.0, 1.0, limit=0.0) == pytest.approx(stop_duration(2.0, 10.0))


def test_anticipation_predicts_the_stopping_value() -> None:
    assert anticipated_value(0.3, -1.0, 0.2) == pytest.approx(0.2)
    with pytest.raises(ValueError, match="acceleration bound"):
        stop_duration(1.0, 0.0)
