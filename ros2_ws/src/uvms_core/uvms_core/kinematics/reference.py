"""Rest-to-rest quintic reference paths (Kast ``TrajLinearPoly``, §3.1 of the digest).

Each segment between consecutive waypoints is a straight line time-scaled by
s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, with zero velocity and acceleration at both ends.
"""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .errors import ChainDefinitionError, require_finite


class QuinticPath:
    """Piecewise quintic interpolation of ``waypoints`` (k × n) at strictly increasing ``times`` (s)."""

    def __init__(self, times: npt.ArrayLike, waypoints: npt.ArrayLike) -> None:
        self.times = require_finite("times", times).reshape(-1)
        self.points = require_finite("waypoints", waypoints).reshape(len(self.times), -1)
        if len(self.times) < 2 or np.any(np.diff(self.times) <= 0):
            raise ChainDefinitionError("quintic path needs at least two strictly increasing times")

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity at time ``t`` (held constant outside the time span)."""
        times = self.times
        if t <= times[0]:
            return self.points[0].copy(), np.zeros(self.points.shape[1])
        if t >= times[-1]:
            return self.points[-1].copy(), np.zeros(self.points.shape[1])
        i = int(np.searchsorted(times, t, side="right")) - 1
        duration = times[i + 1] - times[i]
        tau = (t - times[i]) / duration
        s = tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)
        ds = 30.0 * tau ** 2 * (1.0 - tau) ** 2 / duration
        delta = self.points[i + 1] - self.points[i]
        return self.points[i] + s * delta, ds * delta
