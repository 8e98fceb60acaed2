"""Piecewise polynomials, the quintic Hermite segment and the polynomial generators.

:class:`LinearPoly` (thesis ``TrajLinearPoly``) stops at every waypoint;
:class:`Const` (thesis ``TrajConst``) holds one value.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.polynomial import polynomial as power_series  # imported now, not lazily in a tick
from numpy.typing import ArrayLike, NDArray

from uvms_mission.trajectories.base import (
    Evaluation,
    FloatArray,
    TrajectoryGenerator,
    _finite,
    _waypoints,
)

# --------------------------------------------------------------------------- #
# Piecewise polynomials and the shared quintic Hermite helper
# --------------------------------------------------------------------------- #


def _segment_index(knots: FloatArray, t: FloatArray) -> NDArray[np.intp]:
    """Index ``i`` of the piece ``[knots[i], knots[i+1])`` holding each time.

    A time equal to an inner knot belongs to the piece that starts there; times
    before the first or after the last knot go to the first or last piece.
    """
    return np.clip(np.searchsorted(knots, t, side="right") - 1, 0, knots.size - 2)


def _horner(coefficients: FloatArray, u: FloatArray) -> FloatArray:
    """Row-wise ``sum_k coefficients[j, k] * u[j]**k`` (zero for no columns)."""
    result = np.zeros_like(u)
    for column in coefficients.T[::-1]:
        result = result * u + column
    return result


def _quintic_hermite(
    start: tuple[ArrayLike, ArrayLike, ArrayLike],
    end: tuple[ArrayLike, ArrayLike, ArrayLike],
    duration: ArrayLike,
) -> FloatArray:
    """Coefficients of the quintic Hermite polynomials joining two states.

    For each segment, the polynomial ``p(u) = sum_{k=0..5} c_k u**k`` in the local
    time ``u = t - t0`` (s), ``0 <= u <= T``, matches position, velocity and
    acceleration at both ends: ``p(0) = p0, p'(0) = v0, p''(0) = a0`` and
    ``p(T) = p1, p'(T) = v1, p''(T) = a1``.  With ``D = p1 - p0``:

    * ``c0 = p0``, ``c1 = v0``, ``c2 = a0/2``,
    * ``c3 = (20 D - (12 v0 + 8 v1) T - (3 a0 - a1) T²) / (2 T³)``,
    * ``c4 = (-30 D + (16 v0 + 14 v1) T + (3 a0 - 2 a1) T²) / (2 T⁴)``,
    * ``c5 = (12 D - 6 (v0 + v1) T - (a0 - a1) T²) / (2 T⁵)``.

    Rest to rest (all velocities and accelerations zero) this is
    ``p = p0 + D s(τ)`` with ``τ = u/T`` and ``s(τ) = 10τ³ - 15τ⁴ + 6τ⁵``.

    Args:
        start: ``(p0, v0, a0)``, scalars or arrays of one value per segment.
        end: ``(p1, v1, a1)``, likewise.
        duration: ``T`` (s, positive), likewise.

    Returns:
        Array of shape ``(segments, 6)``, column ``k`` holding ``c_k``.
    """
    p0, v0, a0 = (np.atleast_1d(np.asarray(x, dtype=float)) for x in start)
    p1, v1, a1 = (np.atleast_1d(np.asarray(x, dtype=float)) for x in end)
    T = np.atleast_1d(np.asarray(duration, dtype=float))
    D = p1 - p0
    c3 = (20.0 * D - (12.0 * v0 + 8.0 * v1) * T - (3.0 * a0 - a1) * T**2) / (2.0 * T**3)
    c4 = (-30.0 * D + (16.0 * v0 + 14.0 * v1) * T + (3.0 * a0 - 2.0 * a1) * T**2) / (
        2.0 * T**4
    )
    c5 = (12.0 * D - 6.0 * (v0 + v1) * T - (a0 - a1) * T**2) / (2.0 * T**5)
    return np.stack(np.broadcast_arrays(p0, v0, 0.5 * a0, c3, c4, c5), axis=1)


class _PiecewisePolynomial:
    """``p(t) = sum_k c[i, k] (t - knots[i])**k`` on ``[knots[i], knots[i+1]]``.

    Evaluation is vectorised; times outside the knots extrapolate the end pieces.
    """

    def __init__(self, knots: FloatArray, coefficients: FloatArray) -> None:
        self.knots = knots
        self.position = coefficients
        self.velocity = power_series.polyder(coefficients, axis=1)
        self.acceleration = power_series.polyder(self.velocity, axis=1)

    def evaluate(self, t: FloatArray) -> Evaluation:
        """Positions, velocities and accelerations at the 1-D times ``t``."""
        index = _segment_index(self.knots, t)
        u = t - self.knots[index]
        return (
            _horner(self.position[index], u),
            _horner(self.velocity[index], u),
            _horner(self.acceleration[index], u),
        )


class _PiecewiseGenerator(TrajectoryGenerator):
    """A generator defined by one piecewise polynomial over its knots."""

    def __init__(self, knots: FloatArray, coefficients: FloatArray) -> None:
        super().__init__(float(knots[0]), float(knots[-1]))
        self._polynomial = _PiecewisePolynomial(knots, coefficients)

    def _evaluate(self, t: FloatArray) -> Evaluation:
        return self._polynomial.evaluate(t)

    def _secants(self) -> tuple[tuple[float, float], tuple[float, float]]:
        knots = self._polynomial.knots
        p, _, _ = self._evaluate(knots[[0, 1, -2, -1]])
        first = knots[1] - knots[0]
        last = knots[-1] - knots[-2]
        return (
            (float(p[1] - p[0]) / first, float(first)),
            (float(p[3] - p[2]) / last, float(last)),
        )


def _dispatch(
    t: FloatArray, knots: FloatArray, evaluators: list[Callable[[FloatArray], Evaluation]]
) -> Evaluation:
    """Evaluate piece ``i`` (``evaluators[i]``) at the times in ``[knots[i], knots[i+1])``."""
    index = _segment_index(knots, t)
    p = np.empty_like(t)
    v = np.empty_like(t)
    a = np.empty_like(t)
    for i in np.flatnonzero(np.bincount(index)):   # the pieces present (np.unique imports numpy.ma lazily)
        mask = index == i
        p[mask], v[mask], a[mask] = evaluators[i](t[mask])
    return p, v, a


# --------------------------------------------------------------------------- #
# Thesis generators
# --------------------------------------------------------------------------- #


class LinearPoly(_PiecewiseGenerator):
    """Rest-to-rest quintic segments between waypoints (thesis ``TrajLinearPoly``).

    On segment ``i``, with ``T = t[i+1] - t[i]``, ``D = q[i+1] - q[i]`` and
    ``τ = (t - t[i]) / T``::

        q(t)  = q[i] + D s(τ),          s(τ)   = 10τ³ - 15τ⁴ + 6τ⁵
        q'(t) = D s'(τ) / T,            s'(τ)  = 30τ² - 60τ³ + 30τ⁴
        q''(t) = D s''(τ) / T²,         s''(τ) = 60τ - 180τ² + 120τ³

    Velocity and acceleration are zero at every waypoint: the variable stops there
    (as in all chapter-7 uses of the thesis).  The peak velocity is ``15 D / (8 T)``
    at mid-segment and the peak acceleration ``10 D / (√3 T²)``.  For motion that
    passes through waypoints without stopping use :meth:`SequenceGenerator.through_waypoints`.

    Args:
        times: waypoint times, s, strictly increasing (at least 2).
        positions: waypoint positions, m or rad, same length.
    """

    def __init__(self, times: ArrayLike, positions: ArrayLike) -> None:
        t, q = _waypoints(times, positions)
        self.times = t
        self.positions = q
        zero = np.zeros(q.size - 1)
        super().__init__(t, _quintic_hermite((q[:-1], zero, zero), (q[1:], zero, zero), np.diff(t)))


class Const(_PiecewiseGenerator):
    """Constant position with zero velocity and acceleration (thesis ``TrajConst``).

    Args:
        value: the position, m or rad.
        start_time: s.
        end_time: s, after ``start_time``.
    """

    def __init__(self, value: float, start_time: float, end_time: float) -> None:
        self.value = _finite("value", value)
        knots = np.array([_finite("start_time", start_time), _finite("end_time", end_time)])
        super().__init__(knots, np.array([[self.value]]))
