"""Transitions from a variable's current state: the quintic Hermite transition, its
duration from velocity and acceleration limits, and the handoff into a generator."""

from __future__ import annotations

import math

import numpy as np
from numpy.polynomial import polynomial as power_series  # imported now, not lazily in a tick

from uvms_mission.trajectories.base import (
    Evaluation,
    FloatArray,
    TrajectoryError,
    TrajectoryGenerator,
    TrajectorySample,
    _finite,
    _positive,
)
from uvms_mission.trajectories.polynomial import _dispatch, _PiecewiseGenerator, _quintic_hermite


def _target_state(target: TrajectorySample | TrajectoryGenerator, time: float) -> TrajectorySample:
    """``target`` itself, or the generator's state at ``time`` (s)."""
    if isinstance(target, TrajectorySample):
        return target
    if isinstance(target, TrajectoryGenerator):
        return target.at(time)
    raise TrajectoryError(
        f"target must be a TrajectorySample or a TrajectoryGenerator, got {type(target).__name__}"
    )


class Transition(_PiecewiseGenerator):
    """Quintic Hermite polynomial from the current state to a target state.

    Starts at time ``t0`` (s) exactly at ``start`` (position, velocity and
    acceleration) and reaches the target at ``t0 + duration`` with the target's
    position, velocity and acceleration (formula in :func:`_quintic_hermite`).
    With a generator as target, the target state is ``target.at(t0 + duration)``,
    so the transition can be followed by that generator without any jump (see
    :class:`Handoff`).  After the end the target position is held with zero
    velocity, like every generator.

    Args:
        start: the variable's current state (``TrajectorySample(position, velocity)``; the
            acceleration defaults to 0).
        t0: start time, s.
        duration: ``T``, s, positive.
        target: a :class:`TrajectorySample` or a generator evaluated at ``t0 + duration``.
    """

    def __init__(
        self,
        start: TrajectorySample,
        t0: float,
        duration: float,
        target: TrajectorySample | TrajectoryGenerator,
    ) -> None:
        if not isinstance(start, TrajectorySample):
            raise TrajectoryError(f"start must be a TrajectorySample, got {type(start).__name__}")
        begin = _finite("t0", t0)
        length = _positive("duration", duration)
        end = _target_state(target, begin + length)
        self.initial = start
        self.target = end
        coefficients = _quintic_hermite(
            (start.position, start.velocity, start.acceleration),
            (end.position, end.velocity, end.acceleration),
            length,
        )
        super().__init__(np.array([begin, begin + length]), coefficients)

    def peaks(self) -> tuple[float, float]:
        """Exact peak ``|velocity|`` and ``|acceleration|`` over the transition.

        The extrema of the quartic velocity and of the cubic acceleration lie at
        the ends or at the real roots of their derivatives (found with numpy).
        """
        velocity = self._polynomial.velocity[0]
        acceleration = self._polynomial.acceleration[0]
        jerk = power_series.polyder(acceleration)
        T = self.duration

        def peak(poly: FloatArray, derivative: FloatArray) -> float:
            roots = power_series.polyroots(derivative).real
            candidates = np.concatenate(([0.0, T], roots[(roots > 0.0) & (roots < T)]))
            return float(np.max(np.abs(power_series.polyval(candidates, poly))))

        return peak(velocity, acceleration), peak(acceleration, jerk)


def transition_duration(
    start: TrajectorySample,
    target: TrajectorySample | TrajectoryGenerator,
    *,
    max_velocity: float,
    max_acceleration: float,
    t0: float = 0.0,
    min_duration: float = 1e-3,
    max_duration: float = 1e4,
) -> float:
    """Shortest :class:`Transition` duration (s) that respects velocity and acceleration limits.

    Feasible means ``|q'| <= max_velocity`` and ``|q''| <= max_acceleration`` over
    the whole transition (exact peaks, :meth:`Transition.peaks`).  Feasibility is
    not monotone in ``T`` in general (a start acceleration ``a0`` contributes
    ``~a0 T`` to the velocity), so the durations ``min_duration * 2**(k/16)`` are
    scanned upwards to ``max_duration``; the first feasible one is refined by
    bisection against the previous (infeasible) one to a relative 1e-9.  For a
    generator target the target state is re-evaluated at ``t0 + T`` for each
    candidate ``T``.

    Rest to rest over a distance ``D`` this gives
    ``T = max(15 |D| / (8 v_max), sqrt(10 |D| / (√3 a_max)))``.

    Args:
        start: current state.
        target: target :class:`TrajectorySample` or generator.
        max_velocity: m/s or rad/s, positive.
        max_acceleration: m/s² or rad/s², positive.
        t0: start time of the transition, s (used with a generator target).
        min_duration: shortest duration considered, s, positive.
        max_duration: longest duration considered, s, larger than ``min_duration``.

    Raises:
        TrajectoryError: bad argument, or no duration up to ``max_duration`` is
            feasible (e.g. the start velocity already exceeds ``max_velocity``).
    """
    if not isinstance(start, TrajectorySample):
        raise TrajectoryError(f"start must be a TrajectorySample, got {type(start).__name__}")
    v_max = _positive("max_velocity", max_velocity)
    a_max = _positive("max_acceleration", max_acceleration)
    begin = _finite("t0", t0)
    shortest = _positive("min_duration", min_duration)
    longest = _positive("max_duration", max_duration)
    if longest <= shortest:
        raise TrajectoryError(
            f"max_duration must be larger than min_duration={shortest!r} s, got {longest!r} s"
        )
    _target_state(target, begin)  # type check before the search
    # The transition takes on both boundary states, so they must respect the limits.
    boundary = {"start": start}
    if isinstance(target, TrajectorySample):
        boundary["target"] = target
    for label, state in boundary.items():
        for field, limit_name, limit in (
            ("velocity", "max_velocity", v_max),
            ("acceleration", "max_acceleration", a_max),
        ):
            value = abs(getattr(state, field))
            if value > limit:
                raise TrajectoryError(
                    f"{limit_name}={limit!r} is below |{label}.{field}|={value!r}"
                )

    def feasible(duration: float) -> bool:
        velocity, acceleration = Transition(start, begin, duration, target).peaks()
        return velocity <= v_max and acceleration <= a_max

    previous = None
    for k in range(int(math.ceil(16.0 * math.log2(longest / shortest))) + 1):
        candidate = min(shortest * 2.0 ** (k / 16.0), longest)
        if feasible(candidate):
            if previous is None:
                return candidate
            low, high = previous, candidate
            while high - low > 1e-9 * high:
                middle = 0.5 * (low + high)
                if feasible(middle):
                    high = middle
                else:
                    low = middle
            return high
        previous = candidate
    raise TrajectoryError(
        f"no duration in [min_duration={shortest!r}, max_duration={longest!r}] s keeps "
        f"|velocity| <= max_velocity={v_max!r} and |acceleration| <= "
        f"max_acceleration={a_max!r} for this target"
    )


class Handoff(TrajectoryGenerator):
    """A transition from the current state into a generator, then the generator.

    On ``[t0, t0 + duration)`` the variable follows
    ``Transition(current, t0, duration, generator)``; from ``t0 + duration`` on it
    follows ``generator`` (held as usual outside the generator's own interval).
    Because the transition ends at ``generator.at(t0 + duration)``, the handoff
    is continuous in position, velocity and acceleration; at ``t0`` it starts
    exactly at ``current``.  This replaces the thesis's position-only re-seeding
    at operating-state switches.

    ``start_time`` is ``t0`` and ``end_time`` is the later of ``t0 + duration``
    and ``generator.end_time``.

    Args:
        current: the variable's state at ``t0``.
        t0: handoff start time, s.
        generator: the generator to follow afterwards.
        duration: transition duration, s, positive (see :func:`transition_duration`).
    """

    def __init__(
        self, current: TrajectorySample, t0: float, generator: TrajectoryGenerator, duration: float
    ) -> None:
        if not isinstance(generator, TrajectoryGenerator):
            raise TrajectoryError(
                f"generator must be a TrajectoryGenerator, got {type(generator).__name__}"
            )
        self.transition = Transition(current, t0, duration, generator)
        self.generator = generator
        self.switch_time = self.transition.end_time
        super().__init__(self.transition.start_time, max(self.switch_time, generator.end_time))

    def _evaluate(self, t: FloatArray) -> Evaluation:
        knots = np.array([self.start_time, self.switch_time, self.end_time])
        return _dispatch(t, knots, [self.transition._evaluate, self.generator.sample])
