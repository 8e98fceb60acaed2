"""The common interface of the trajectory generators, their samples and input validation.

Units: time in s; position in m or rad (whatever the variable is), velocity in
m/s or rad/s, acceleration in m/s² or rad/s².
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uvms_core.errors import UvmsError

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
class TrajectorySample:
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
            value = _finite(f"TrajectorySample.{field}", getattr(self, field))
            object.__setattr__(self, field, value)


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

        Called with times in ``[start_time, end_time]``; :class:`SequenceGenerator` may also
        pass times outside the interval by at most its time tolerance, where the
        formula is extrapolated (never held).
        """

    def _secants(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((slope, interval), (slope, interval))`` at the start and at the end.

        The slope (m/s or rad/s) is the mean velocity over the interval (s) next to
        each boundary.  :class:`SequenceGenerator` uses it to choose join velocities.  The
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

    def at(self, t: float) -> TrajectorySample:
        """State at time ``t`` (s); see :meth:`sample` for times outside the interval."""
        p, v, a = self.sample(np.array([_finite("t", t)]))
        return TrajectorySample(float(p[0]), float(v[0]), float(a[0]))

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

    def steps(self, dt: float) -> Iterator[tuple[float, TrajectorySample]]:
        """Iterate ``(t, TrajectorySample)`` over :meth:`step_times` (``dt`` in s)."""
        times = self.step_times(dt)
        positions, velocities, accelerations = self.sample(times)
        for t, p, v, a in zip(times, positions, velocities, accelerations):
            yield float(t), TrajectorySample(float(p), float(v), float(a))
