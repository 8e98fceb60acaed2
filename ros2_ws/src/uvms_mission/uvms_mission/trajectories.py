"""Trajectory generators for one scalar variable (a joint, a vehicle or a task coordinate).

Every generator implements :class:`TrajectoryGenerator`: ``at(t)`` returns a
:class:`Sample` (position, velocity, acceleration), ``sample(times)`` evaluates a
whole array of times at once and ``steps(dt)`` iterates over fixed time steps.

Units: time in s; position in m or rad (whatever the variable is), velocity in
m/s or rad/s, acceleration in m/s² or rad/s².

Generators (the names of the thesis's Kast classes in brackets):

* :class:`LinearPoly` (``TrajLinearPoly``) -- rest-to-rest quintic per segment
  between waypoints: the variable stops at every waypoint.
* :class:`Spline` (``TrajSpline``) -- cubic spline through the waypoints, clamped
  (given end velocities, default zero) or natural.
* :class:`Const` (``TrajConst``) -- a constant value.
* :class:`Sequence` (``TrajSequence``) -- generators placed back to back in time.
  Unlike the thesis, every join is continuous in position, velocity and
  acceleration, and the variable stops at a join only when asked to.
* :class:`Transition` -- a quintic Hermite polynomial from a variable's current
  position, velocity and acceleration to a target state; :func:`transition_duration`
  picks its duration from velocity and acceleration limits.
* :class:`Handoff` -- a transition from the current state into a generator, then
  the generator itself: the tool that removes the velocity jumps the thesis
  reports at segment and operating-state switches.

Outside ``[start_time, end_time]`` every generator holds its boundary position
with zero velocity and zero acceleration: before the start it holds the start
position, after the end the end position.  If a generator ends (or starts) with a
non-zero velocity, the held values therefore jump at the boundary; use
:class:`Handoff` or :class:`Sequence` to continue a motion smoothly.

Invalid input raises :class:`TrajectoryError` (a ``ValueError``) with a message
that names the argument and the reason.  Nothing is clamped silently.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from uvms_core.errors import UvmsError

__all__ = [
    "Const",
    "Handoff",
    "LinearPoly",
    "Sample",
    "Sequence",
    "Spline",
    "TrajectoryError",
    "TrajectoryGenerator",
    "Transition",
    "transition_duration",
]

FloatArray = NDArray[np.float64]
Evaluation = tuple[FloatArray, FloatArray, FloatArray]
"""Positions, velocities and accelerations at an array of times."""


class TrajectoryError(UvmsError, ValueError):
    """Invalid trajectory input; the message names the argument and the reason."""


# --------------------------------------------------------------------------- #
# Input validation
# --------------------------------------------------------------------------- #


def _finite(name: str, value: object) -> float:
    """Return ``value`` as a finite float or raise a TrajectoryError naming ``name``."""
    if isinstance(value, (bool, np.bool_)):
        raise TrajectoryError(f"{name} must be a real number, got the boolean {value!r}")
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TrajectoryError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(number):
        raise TrajectoryError(f"{name} must be finite, got {number!r}")
    return number


def _positive(name: str, value: object) -> float:
    """Return ``value`` as a finite float > 0 or raise a TrajectoryError naming ``name``."""
    number = _finite(name, value)
    if number <= 0.0:
        raise TrajectoryError(f"{name} must be positive, got {number!r}")
    return number


def _finite_array(name: str, values: ArrayLike) -> FloatArray:
    """Return ``values`` as a finite float array, naming the first bad element."""
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{name} must be an array of real numbers, got {values!r}") from None
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        index = np.unravel_index(bad[0], array.shape)
        where = f"[{', '.join(str(int(i)) for i in index)}]" if index else ""
        raise TrajectoryError(f"{name}{where} must be finite, got {float(array[index])!r}")
    return array


def _waypoints(times: ArrayLike, positions: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Validate waypoint times (strictly increasing, s) and positions (m or rad)."""
    t = _finite_array("times", times)
    q = _finite_array("positions", positions)
    for name, array in (("times", t), ("positions", q)):
        if array.ndim != 1:
            raise TrajectoryError(
                f"{name} must be one-dimensional, got an array of shape {array.shape}"
            )
    if t.size != q.size:
        raise TrajectoryError(
            f"times and positions must have the same length, got {t.size} and {q.size}"
        )
    if t.size < 2:
        raise TrajectoryError(f"positions: at least 2 waypoints are needed, got {t.size}")
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise TrajectoryError(
            f"times must be strictly increasing, got times[{i}]={float(t[i])!r} "
            f"after times[{i - 1}]={float(t[i - 1])!r}"
        )
    t.setflags(write=False)
    q.setflags(write=False)
    return t, q


# --------------------------------------------------------------------------- #
# Samples and the common interface
# --------------------------------------------------------------------------- #


@dataclass(frozen=True)
class Sample:
    """State of one variable at one instant.

    Attributes:
        position: m or rad.
        velocity: m/s or rad/s (default 0).
        acceleration: m/s² or rad/s² (default 0).
    """

    position: float
    velocity: float = 0.0
    acceleration: float = 0.0

    def __post_init__(self) -> None:
        for field in ("position", "velocity", "acceleration"):
            object.__setattr__(self, field, _finite(f"Sample.{field}", getattr(self, field)))


class TrajectoryGenerator(ABC):
    """Position, velocity and acceleration of one variable as functions of time.

    A generator is defined on the closed interval ``[start_time, end_time]``
    (s, ``end_time > start_time``).  Outside it, ``at`` and ``sample`` hold the
    boundary position with zero velocity and zero acceleration.

    Subclasses implement :meth:`_evaluate`, the defining formula on the interval.
    """

    def __init__(self, start_time: float, end_time: float) -> None:
        start = _finite("start_time", start_time)
        end = _finite("end_time", end_time)
        if end <= start:
            raise TrajectoryError(
                f"duration must be positive: end_time={end!r} is not after start_time={start!r}"
            )
        self._start_time = start
        self._end_time = end

    @property
    def start_time(self) -> float:
        """First instant of the trajectory, s."""
        return self._start_time

    @property
    def end_time(self) -> float:
        """Last instant of the trajectory, s."""
        return self._end_time

    @property
    def duration(self) -> float:
        """``end_time - start_time``, s (always positive)."""
        return self._end_time - self._start_time

    @abstractmethod
    def _evaluate(self, t: FloatArray) -> Evaluation:
        """Evaluate the defining formula at the 1-D times ``t``.

        Called with times in ``[start_time, end_time]``; :class:`Sequence` may also
        pass times outside the interval by at most its time tolerance, where the
        formula is extrapolated (never held).
        """

    def _secants(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((slope, interval), (slope, interval))`` at the start and at the end.

        The slope (m/s or rad/s) is the mean velocity over the interval (s) next to
        each boundary.  :class:`Sequence` uses it to choose join velocities.  The
        default uses the whole trajectory; waypoint generators use their first and
        last segments.
        """
        p, _, _ = self._evaluate(np.array([self._start_time, self._end_time]))
        secant = ((float(p[1] - p[0]) / self.duration), self.duration)
        return secant, secant

    def sample(self, times: ArrayLike) -> Evaluation:
        """Evaluate the trajectory at many times at once (whole-trajectory generation).

        Args:
            times: array of finite times, s, in any order and of any shape.

        Returns:
            ``(positions, velocities, accelerations)``, arrays of the shape of
            ``times``.  Times before ``start_time`` give the start position and
            times after ``end_time`` the end position, both with zero velocity and
            acceleration.
        """
        t = _finite_array("times", times)
        flat = t.ravel()
        p = np.empty_like(flat)
        v = np.zeros_like(flat)
        a = np.zeros_like(flat)
        inside = (flat >= self._start_time) & (flat <= self._end_time)
        if inside.any():
            p[inside], v[inside], a[inside] = self._evaluate(flat[inside])
        if not inside.all():
            held, _, _ = self._evaluate(np.array([self._start_time, self._end_time]))
            p[flat < self._start_time] = held[0]
            p[flat > self._end_time] = held[1]
        return p.reshape(t.shape), v.reshape(t.shape), a.reshape(t.shape)

    def at(self, t: float) -> Sample:
        """State at time ``t`` (s); see :meth:`sample` for times outside the interval."""
        p, v, a = self.sample(np.array([_finite("t", t)]))
        return Sample(float(p[0]), float(v[0]), float(a[0]))

    def step_times(self, dt: float) -> FloatArray:
        """Fixed-step times ``start_time + k*dt`` for ``k = 0, 1, ...`` up to ``end_time``.

        ``end_time`` is the last time when the duration is a multiple of ``dt``
        (up to a relative rounding error of 1e-9, which is snapped to
        ``end_time`` exactly); otherwise the last time is the last step before it.
        The step itself is never changed.
        """
        step = _positive("dt", dt)
        ratio = self.duration / step
        count = int(math.floor(ratio + 1e-9 * max(1.0, ratio)))
        times = self._start_time + step * np.arange(count + 1, dtype=float)
        if abs(times[-1] - self._end_time) <= 1e-9 * step:
            times[-1] = self._end_time
        return times

    def steps(self, dt: float) -> Iterator[tuple[float, Sample]]:
        """Iterate ``(t, Sample)`` over :meth:`step_times` (``dt`` in s)."""
        times = self.step_times(dt)
        positions, velocities, accelerations = self.sample(times)
        for t, p, v, a in zip(times, positions, velocities, accelerations):
            yield float(t), Sample(float(p), float(v), float(a))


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
        self.velocity = np.polynomial.polynomial.polyder(coefficients, axis=1)
        self.acceleration = np.polynomial.polynomial.polyder(self.velocity, axis=1)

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
    passes through waypoints without stopping use :meth:`Sequence.through_waypoints`.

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


# --------------------------------------------------------------------------- #
# Sequence with continuous joins
# --------------------------------------------------------------------------- #


def _dispatch(
    t: FloatArray, knots: FloatArray, evaluators: list[Callable[[FloatArray], Evaluation]]
) -> Evaluation:
    """Evaluate piece ``i`` (``evaluators[i]``) at the times in ``[knots[i], knots[i+1])``."""
    index = _segment_index(knots, t)
    p = np.empty_like(t)
    v = np.empty_like(t)
    a = np.empty_like(t)
    for i in np.unique(index):
        mask = index == i
        p[mask], v[mask], a[mask] = evaluators[i](t[mask])
    return p, v, a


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


class Sequence(TrajectoryGenerator):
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
    ) -> Sequence:
        """Quintic Hermite segments through waypoints, starting and ending at rest.

        One :class:`LinearPoly` segment per pair of waypoints, joined as described
        in the class docstring: the variable passes the inner waypoints with the
        PCHIP velocity and zero acceleration, and stops at waypoint ``j+1`` only if
        ``stops[j]`` is true (or ``stops`` is ``True``).

        Args:
            times: waypoint times, s, strictly increasing (at least 2).
            positions: waypoint positions, m or rad, same length.
            stops: as for :class:`Sequence` (one flag per inner waypoint).
        """
        t, q = _waypoints(times, positions)
        return cls([LinearPoly(t[i : i + 2], q[i : i + 2]) for i in range(t.size - 1)], stops=stops)

    def _evaluate(self, t: FloatArray) -> Evaluation:
        p, v, a = _dispatch(t, self._knots, [child._evaluate for child in self.generators])
        dp, dv, da = self._correction.evaluate(t)
        return p + dp, v + dv, a + da

    def _secants(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return self.generators[0]._secants()[0], self.generators[-1]._secants()[1]


# --------------------------------------------------------------------------- #
# Transitions from the current state
# --------------------------------------------------------------------------- #


def _target_state(target: Sample | TrajectoryGenerator, time: float) -> Sample:
    """``target`` itself, or the generator's state at ``time`` (s)."""
    if isinstance(target, Sample):
        return target
    if isinstance(target, TrajectoryGenerator):
        return target.at(time)
    raise TrajectoryError(
        f"target must be a Sample or a TrajectoryGenerator, got {type(target).__name__}"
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
        start: the variable's current state (``Sample(position, velocity)``; the
            acceleration defaults to 0).
        t0: start time, s.
        duration: ``T``, s, positive.
        target: a :class:`Sample` or a generator evaluated at ``t0 + duration``.
    """

    def __init__(
        self,
        start: Sample,
        t0: float,
        duration: float,
        target: Sample | TrajectoryGenerator,
    ) -> None:
        if not isinstance(start, Sample):
            raise TrajectoryError(f"start must be a Sample, got {type(start).__name__}")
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
        jerk = np.polynomial.polynomial.polyder(acceleration)
        T = self.duration

        def peak(poly: FloatArray, derivative: FloatArray) -> float:
            roots = np.polynomial.polynomial.polyroots(derivative).real
            candidates = np.concatenate(([0.0, T], roots[(roots > 0.0) & (roots < T)]))
            return float(np.max(np.abs(np.polynomial.polynomial.polyval(candidates, poly))))

        return peak(velocity, acceleration), peak(acceleration, jerk)


def transition_duration(
    start: Sample,
    target: Sample | TrajectoryGenerator,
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
        target: target :class:`Sample` or generator.
        max_velocity: m/s or rad/s, positive.
        max_acceleration: m/s² or rad/s², positive.
        t0: start time of the transition, s (used with a generator target).
        min_duration: shortest duration considered, s, positive.
        max_duration: longest duration considered, s, larger than ``min_duration``.

    Raises:
        TrajectoryError: bad argument, or no duration up to ``max_duration`` is
            feasible (e.g. the start velocity already exceeds ``max_velocity``).
    """
    if not isinstance(start, Sample):
        raise TrajectoryError(f"start must be a Sample, got {type(start).__name__}")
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
    if isinstance(target, Sample):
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
        self, current: Sample, t0: float, generator: TrajectoryGenerator, duration: float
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
