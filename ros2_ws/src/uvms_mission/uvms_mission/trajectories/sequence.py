"""Generators placed in time: back to back with joins continuous in position, velocity and acceleration,
or one generator later by a delay."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike

from uvms_mission.trajectories.base import (
    Evaluation,
    FloatArray,
    TrajectoryError,
    TrajectoryGenerator,
    _finite,
    _waypoints,
)
from uvms_mission.trajectories.polynomial import (
    LinearPoly,
    _dispatch,
    _PiecewisePolynomial,
    _quintic_hermite,
)


def _join_velocity(left: tuple[float, float], right: tuple[float, float]) -> float:
    """Velocity at a continuous join from the neighbouring secants (PCHIP rule).

    With the secant slopes ``m_L, m_R`` (m/s or rad/s) over the intervals
    ``h_L, h_R`` (s) on each side: zero when ``m_L m_R <= 0`` (the join is a local
    extremum or next to a rest), otherwise the weighted harmonic mean
    (Fritsch–Butland)::

        v = (w_L + w_R) / (w_L / m_L + w_R / m_R),  w_L = h_L + 2 h_R,  w_R = 2 h_L + h_R

    which lies between ``m_L`` and ``m_R``.
    """
    (m_left, h_left), (m_right, h_right) = left, right
    if m_left * m_right <= 0.0:
        return 0.0
    w_left = h_left + 2.0 * h_right
    w_right = 2.0 * h_left + h_right
    return float((w_left + w_right) / (w_left / m_left + w_right / m_right))


class SequenceGenerator(TrajectoryGenerator):
    """Generators placed back to back in time (thesis ``TrajSequence``), smooth joins.

    Generator ``i+1`` must start when generator ``i`` ends (within
    ``time_tolerance``, s) and at the position where it ends (within
    ``position_tolerance``, m or rad).  The sequence is then made continuous in
    position, velocity and acceleration at every join ``j`` (between generators
    ``j`` and ``j+1``):

    1. Join state.  At a stop join (``stops[j]`` true) the velocity and the
       acceleration are zero.  At a continuous join the acceleration is zero and
       the velocity is chosen from the secant slopes of the two neighbours next
       to the join (their first/last waypoint segment, or their whole duration)
       by the PCHIP rule of :func:`_join_velocity`: zero at a reversal of the
       direction of motion, otherwise the weighted harmonic mean of the slopes.
    2. Correction.  Each generator ``g_i`` on ``[s_i, e_i]`` is replaced by
       ``g_i + δ_i``, where ``δ_i`` is the quintic Hermite polynomial with
       ``δ_i = 0`` at both ends (positions, hence waypoints, are kept) whose
       velocity and acceleration make up the difference between ``g_i``'s own
       boundary values and the join state; the sequence's first start and last
       end keep the generators' own values (zero correction).

    When the generators are :class:`LinearPoly` segments, ``g_i + δ_i`` is exactly
    the quintic Hermite segment between the join states.  A join whose generators
    already have the join state is left untouched: e.g. a stop between rest-to-rest
    segments, or any join next to a :class:`Const`, whose zero slope makes the
    join velocity zero (the constant itself is never bent).

    At a join time the later generator is used.  Before the start the first
    position is held and after the end the last one, with zero velocity and
    acceleration.

    Args:
        generators: at least one generator, in time order.
        stops: ``True``/``False`` for every join, or one flag per join
            (``len(generators) - 1`` flags).  Default: no stops.
        time_tolerance: largest allowed gap or overlap at a join, s.
        position_tolerance: largest allowed position mismatch at a join, m or rad.
    """

    def __init__(
        self,
        generators: Iterable[TrajectoryGenerator],
        *,
        stops: bool | Iterable[bool] = False,
        time_tolerance: float = 1e-9,
        position_tolerance: float = 1e-9,
    ) -> None:
        try:
            children = list(generators)
        except TypeError:
            raise TrajectoryError(
                f"generators must be an iterable of generators, got {type(generators).__name__}"
            ) from None
        if not children:
            raise TrajectoryError("generators must contain at least one generator, got none")
        for i, child in enumerate(children):
            if not isinstance(child, TrajectoryGenerator):
                raise TrajectoryError(
                    f"generators[{i}] must be a TrajectoryGenerator, got {type(child).__name__}"
                )
        joins = len(children) - 1
        if isinstance(stops, (bool, np.bool_)):
            flags = [bool(stops)] * joins
        else:
            try:
                flags = list(stops)
            except TypeError:
                raise TrajectoryError(
                    f"stops must be True, False or one flag per join, got {stops!r}"
                ) from None
            if len(flags) != joins:
                raise TrajectoryError(
                    f"stops must have one flag per join ({joins} for {len(children)} "
                    f"generators), got {len(flags)}"
                )
            for j, flag in enumerate(flags):
                if not isinstance(flag, (bool, np.bool_)):
                    raise TrajectoryError(f"stops[{j}] must be True or False, got {flag!r}")
        time_tol = _finite("time_tolerance", time_tolerance)
        position_tol = _finite("position_tolerance", position_tolerance)
        for name, value in (("time_tolerance", time_tol), ("position_tolerance", position_tol)):
            if value < 0.0:
                raise TrajectoryError(f"{name} must not be negative, got {value!r}")

        # Each generator's own (position, velocity, acceleration) at its start and end.
        own_start = np.array([np.ravel(c._evaluate(np.array([c.start_time]))) for c in children])
        own_end = np.array([np.ravel(c._evaluate(np.array([c.end_time]))) for c in children])
        for j in range(joins):
            before, after = children[j], children[j + 1]
            gap = after.start_time - before.end_time
            if abs(gap) > time_tol:
                raise TrajectoryError(
                    f"generators: join {j} does not abut in time: generator {j} ends at "
                    f"t={before.end_time!r} s but generator {j + 1} starts at "
                    f"t={after.start_time!r} s (gap {gap!r} s, time_tolerance {time_tol!r} s)"
                )
            end_position = float(own_end[j, 0])
            start_position = float(own_start[j + 1, 0])
            if abs(start_position - end_position) > position_tol:
                raise TrajectoryError(
                    f"generators: position mismatch at join {j} (t={after.start_time!r} s): "
                    f"generator {j} ends at {end_position!r} but generator {j + 1} starts at "
                    f"{start_position!r} (position_tolerance {position_tol!r})"
                )

        self.generators = tuple(children)
        self.stops = tuple(bool(flag) for flag in flags)
        knots = np.array([child.start_time for child in children] + [children[-1].end_time])
        super().__init__(float(knots[0]), float(knots[-1]))
        self._knots = knots

        self.join_velocities = tuple(
            0.0
            if self.stops[j]
            else _join_velocity(children[j]._secants()[1], children[j + 1]._secants()[0])
            for j in range(joins)
        )
        # Velocity and acceleration corrections at each generator's start and end:
        # join state minus own value at the joins (join acceleration 0), none at
        # the first start and the last end.
        join = np.array(self.join_velocities)
        dv_start, da_start, dv_end, da_end = np.zeros((4, len(children)))
        dv_start[1:] = join - own_start[1:, 1]
        da_start[1:] = -own_start[1:, 2]
        dv_end[:-1] = join - own_end[:-1, 1]
        da_end[:-1] = -own_end[:-1, 2]
        zero = np.zeros(len(children))
        self._correction = _PiecewisePolynomial(
            knots,
            _quintic_hermite((zero, dv_start, da_start), (zero, dv_end, da_end), np.diff(knots)),
        )

    @classmethod
    def through_waypoints(
        cls, times: ArrayLike, positions: ArrayLike, *, stops: bool | Iterable[bool] = False
    ) -> SequenceGenerator:
        """Quintic Hermite segments through waypoints, starting and ending at rest.

        One :class:`LinearPoly` segment per pair of waypoints, joined as described
        in the class docstring: the variable passes the inner waypoints with the
        PCHIP velocity and zero acceleration, and stops at waypoint ``j+1`` only if
        ``stops[j]`` is true (or ``stops`` is ``True``).

        Args:
            times: waypoint times, s, strictly increasing (at least 2).
            positions: waypoint positions, m or rad, same length.
            stops: as for :class:`SequenceGenerator` (one flag per inner waypoint).
        """
        t, q = _waypoints(times, positions)
        return cls([LinearPoly(t[i : i + 2], q[i : i + 2]) for i in range(t.size - 1)], stops=stops)

    def _evaluate(self, t: FloatArray) -> Evaluation:
        p, v, a = _dispatch(t, self._knots, [child._evaluate for child in self.generators])
        dp, dv, da = self._correction.evaluate(t)
        return p + dp, v + dv, a + da

    def _secants(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return self.generators[0]._secants()[0], self.generators[-1]._secants()[1]


class Delayed(TrajectoryGenerator):
    """``generator`` ``delay`` s later: its state at ``t`` is the generator's state at ``t - delay``.

    ``start_time`` and ``end_time`` are the generator's plus ``delay``; a task
    held for ``delay`` s and then resumed goes on where it was stopped.
    """

    def __init__(self, generator: TrajectoryGenerator, delay: float) -> None:
        if not isinstance(generator, TrajectoryGenerator):
            raise TrajectoryError(f"generator must be a TrajectoryGenerator, got {type(generator).__name__}")
        self.generator = generator
        self.delay = _finite("delay", delay)
        super().__init__(generator.start_time + self.delay, generator.end_time + self.delay)

    def _evaluate(self, t: FloatArray) -> Evaluation:
        return self.generator.sample(t - self.delay)
