"""Cubic spline through waypoints (thesis ``TrajSpline``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from uvms_mission.trajectories.base import FloatArray, TrajectoryError, _finite, _waypoints
from uvms_mission.trajectories.polynomial import _PiecewiseGenerator


def _solve_tridiagonal(
    lower: FloatArray, diagonal: FloatArray, upper: FloatArray, rhs: FloatArray
) -> FloatArray:
    """Solve ``A x = rhs`` for tridiagonal ``A`` (Thomas algorithm, no pivoting).

    ``A[i, i] = diagonal[i]``, ``A[i, i-1] = lower[i-1]``, ``A[i, i+1] = upper[i]``
    (``lower`` and ``upper`` have one element fewer than ``diagonal``).  Stable for
    diagonally dominant matrices, such as the spline systems of :class:`Spline`.
    """
    n = diagonal.size
    c = np.zeros(n)
    d = np.zeros(n)
    c[0] = upper[0] / diagonal[0] if n > 1 else 0.0
    d[0] = rhs[0] / diagonal[0]
    for i in range(1, n):
        pivot = diagonal[i] - lower[i - 1] * c[i - 1]
        if i < n - 1:
            c[i] = upper[i] / pivot
        d[i] = (rhs[i] - lower[i - 1] * d[i - 1]) / pivot
    x = np.empty(n)
    x[-1] = d[-1]
    for i in range(n - 2, -1, -1):
        x[i] = d[i] - c[i] * x[i + 1]
    return x


class Spline(_PiecewiseGenerator):
    """Cubic spline through waypoints, C² in time (thesis ``TrajSpline``).

    The waypoint times are the knots.  With ``h_i = t[i+1] - t[i]``, slopes
    ``d_i = (q[i+1] - q[i]) / h_i`` and the unknown knot accelerations
    ``M_i = q''(t[i])`` (rad/s² or m/s²), continuity of velocity at the inner knots
    gives the tridiagonal system::

        h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i - d_{i-1})

    closed by the boundary conditions:

    * ``"clamped"`` (default): given end velocities ``q'(t[0]) = start_velocity``
      and ``q'(t[-1]) = end_velocity`` (default 0, the variable starts and ends at
      rest): ``2 h_0 M_0 + h_0 M_1 = 6 (d_0 - start_velocity)`` and
      ``h_{n-1} M_{n-1} + 2 h_{n-1} M_n = 6 (end_velocity - d_{n-1})``;
    * ``"natural"``: zero end accelerations, ``M_0 = M_n = 0`` (the end velocities
      follow from the data; passing ``start_velocity``/``end_velocity`` is an error).

    The system is solved by the Thomas algorithm; on segment ``i`` with
    ``u = t - t[i]``::

        q(t) = q[i] + (d_i - h_i (2 M_i + M_{i+1}) / 6) u + M_i u² / 2
               + (M_{i+1} - M_i) u³ / (6 h_i)

    Args:
        times: waypoint times, s, strictly increasing (at least 2).
        positions: waypoint positions, m or rad, same length.
        boundary: ``"clamped"`` or ``"natural"``.
        start_velocity: clamped start velocity, m/s or rad/s (default 0).
        end_velocity: clamped end velocity, m/s or rad/s (default 0).
    """

    def __init__(
        self,
        times: ArrayLike,
        positions: ArrayLike,
        *,
        boundary: str = "clamped",
        start_velocity: float | None = None,
        end_velocity: float | None = None,
    ) -> None:
        t, q = _waypoints(times, positions)
        h = np.diff(t)
        slope = np.diff(q) / h
        n = q.size
        lower = np.zeros(n - 1)
        diagonal = np.ones(n)
        upper = np.zeros(n - 1)
        rhs = np.zeros(n)
        lower[:-1] = h[:-1]
        diagonal[1:-1] = 2.0 * (h[:-1] + h[1:])
        upper[1:] = h[1:]
        rhs[1:-1] = 6.0 * np.diff(slope)
        if boundary == "clamped":
            v0 = 0.0 if start_velocity is None else _finite("start_velocity", start_velocity)
            v1 = 0.0 if end_velocity is None else _finite("end_velocity", end_velocity)
            diagonal[0], upper[0], rhs[0] = 2.0 * h[0], h[0], 6.0 * (slope[0] - v0)
            lower[-1], diagonal[-1], rhs[-1] = h[-1], 2.0 * h[-1], 6.0 * (v1 - slope[-1])
        elif boundary == "natural":
            for name, value in (("start_velocity", start_velocity), ("end_velocity", end_velocity)):
                if value is not None:
                    raise TrajectoryError(
                        f"{name} is only used with boundary='clamped', not with boundary='natural'"
                    )
        else:
            raise TrajectoryError(
                f"boundary must be 'clamped' or 'natural', got {boundary!r}"
            )
        M = _solve_tridiagonal(lower, diagonal, upper, rhs)
        coefficients = np.stack(
            [
                q[:-1],
                slope - h * (2.0 * M[:-1] + M[1:]) / 6.0,
                0.5 * M[:-1],
                (M[1:] - M[:-1]) / (6.0 * h),
            ],
            axis=1,
        )
        self.times = t
        self.positions = q
        self.boundary = boundary
        super().__init__(t, coefficients)
