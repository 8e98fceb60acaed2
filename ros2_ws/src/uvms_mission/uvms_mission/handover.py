"""Smooth switching that completes before the guarded quantity reaches its threshold.

The thesis switches abruptly (§7.1.2, §7.3.2): at the tick where q_m2 falls
below the entry threshold θ, q_m2 becomes primary with a ramp that starts at
rest, so q̇_m2 jumps from its approach rate (−2.5 rad/s in §7.1.2b) to 0.
A smooth switch must remove that jump without letting q_m2 travel on towards
the singularity the state exists to avoid. This module builds the handover
from the guard's measured rate, with a hard bound on where it ends.

The stop
    A variable at ``p`` moving at ``v`` is brought to rest over ``T`` by the
    quintic Hermite :class:`~uvms_mission.trajectories.Transition` from
    ``(p, v, 0)`` to ``(p + v T / 2, 0, 0)``. With that end point the quintic's
    velocity reduces to the cubic

        q̇(τ) = v (1 − τ)² (1 + 2τ),   τ = (t − t_0) / T ∈ [0, 1],

    which never changes sign: the variable moves monotonically to the
    stopping point ``p + v T / 2`` (:func:`stopping_point`) and no further.
    Its acceleration ``q̈ = −6 v τ (1 − τ) / T`` is 0 at both ends and peaks
    at ``3 |v| / (2 T)``, so the shortest stop within an acceleration bound
    ``a`` lasts ``T = 3 |v| / (2 a)`` and travels ``3 v² / (4 a)``
    (:func:`stop_duration`). Velocity and acceleration are continuous; the
    per-tick velocity change is at most ``a Δt``.

Entry (:func:`stop_then_ramp`)
    The event's ramp (thesis: q_m2 to 0.78 rad in 1 s or 3 s) starts where the
    stop ends, at rest, and still ends at the ramp's time: stop over
    ``[t_0, t_0 + T]``, then the rest-to-rest quintic ``LinearPoly`` to the
    target over ``[t_0 + T, t_0 + duration]``.
    Safe by construction: the planned minimum of the variable is the stopping
    point, known in closed form when the switch is made. The stop is
    shortened, above ``a`` if need be, so that it ends no further than half
    the distance from ``p`` to the protected value (``stop ≤ (p − L) / |v|``).

Anticipation (:func:`anticipated_value`)
    So that the stop ends before the threshold θ rather than after it, the
    smooth mission tests its entry condition on the predicted stopping value
    ``s + ṡ T / 2`` instead of ``s``: the state is entered about
    ``3 ṡ² / (4 a)`` ahead of θ (§7.1.2b: 6.93 s instead of 7.00 s with
    ``a`` = 10 rad/s²). The abrupt mode (the thesis) tests ``s`` itself.

Exit (:func:`stop_and_hold`)
    A variable that becomes primary with a hold (the vehicle leaving the
    mobile state) stops by the same profile, within ``longest`` (0.1 s by
    default), instead of being sent back to the position it had at the
    switch.
"""

from __future__ import annotations

import math

from uvms_mission.trajectories import Const, Handoff, LinearPoly, TrajectoryGenerator, TrajectorySample

DEFAULT_MAX_ACCELERATION = 10.0
"""Acceleration bound (m/s² or rad/s²) of a stop when the scenario gives none."""

DEFAULT_LONGEST_STOP = 0.1
"""Longest stop (s) of a variable that becomes primary with a hold: a vehicle leaving a mobile state
is at rest within this time, whatever its speed (its acceleration exceeds the bound if need be)."""

SHORTEST_STOP = 1e-6
"""A stop shorter than this (s) is no stop: the variable is already at rest."""


def stop_duration(velocity: float, max_acceleration: float, longest: float = math.inf) -> float:
    """Shortest stop (s) from ``velocity`` (m/s or rad/s) whose acceleration stays within
    ``max_acceleration``: ``T = 3 |v| / (2 a)``, at most ``longest``."""
    if not (math.isfinite(velocity) and math.isfinite(max_acceleration) and max_acceleration > 0.0):
        raise ValueError(f"a stop needs a finite velocity and a positive acceleration bound, "
                         f"got {velocity!r}, {max_acceleration!r}")
    return min(1.5 * abs(velocity) / max_acceleration, longest)


def stopping_point(position: float, velocity: float, duration: float) -> float:
    """Where the stop of ``duration`` (s) from ``position`` at ``velocity`` ends: ``p + v T / 2``."""
    return position + 0.5 * velocity * duration


def anticipated_value(value: float, rate: float, duration: float) -> float:
    """Guard signal predicted at the end of a stop of ``duration`` (s): ``s + ṡ T / 2``."""
    return value + 0.5 * rate * duration


def safe_stop_duration(state: TrajectorySample, max_acceleration: float, longest: float,
                       limit: float | None) -> float:
    """Stop duration (s) within ``max_acceleration`` and ``longest``, shortened so that the stop ends no
    further than half way from ``state.position`` to ``limit`` (the protected value, when moving towards it)."""
    duration = stop_duration(state.velocity, max_acceleration, longest)
    if limit is not None and state.velocity != 0.0 and (limit - state.position) * state.velocity > 0.0:
        duration = min(duration, abs(limit - state.position) / abs(state.velocity))
    return duration


def stop_then_ramp(state: TrajectorySample, t0: float, target: float, ramp_duration: float,
                   max_acceleration: float, limit: float | None = None) -> TrajectoryGenerator:
    """The entry handover of an event's ramped variable (see the module doc).

    Args:
        state: the variable's position (m or rad) and velocity at the switch.
        t0: switch time, s.
        target: the ramp's end position; reached at ``t0 + ramp_duration``.
        ramp_duration: s, positive; the stop takes at most half of it.
        max_acceleration: bound of the stop, m/s² or rad/s².
        limit: the protected value the stop must keep clear of, if any.
    """
    duration = safe_stop_duration(state, max_acceleration, 0.5 * ramp_duration, limit)
    if duration < SHORTEST_STOP:
        return LinearPoly([t0, t0 + ramp_duration], [state.position, target])
    rest = stopping_point(state.position, state.velocity, duration)
    ramp = LinearPoly([t0 + duration, t0 + ramp_duration], [rest, target])
    return Handoff(TrajectorySample(state.position, state.velocity), t0, ramp, duration)


def stop_and_hold(state: TrajectorySample, t0: float, end_time: float,
                  max_acceleration: float = DEFAULT_MAX_ACCELERATION,
                  longest: float = DEFAULT_LONGEST_STOP) -> TrajectoryGenerator:
    """A hold entered from ``state`` at ``t0`` (s): stop within ``longest`` s, then hold to ``end_time``."""
    duration = stop_duration(state.velocity, max_acceleration, longest)
    rest = stopping_point(state.position, state.velocity, duration)
    hold = Const(rest, t0 + duration, max(end_time, t0 + duration + 1e-9))
    if duration < SHORTEST_STOP:
        return hold
    return Handoff(TrajectorySample(state.position, state.velocity), t0, hold, duration)
