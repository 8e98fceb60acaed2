"""Guards of the operating-state model: condition precedence and hysteresis on scalar signals.

A guard watches one signal (a variable position, m or rad, an obstacle distance,
m, or a measure ``<measure>:<of>``) and switches with hysteresis between two
thresholds (:class:`Hysteresis`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Iterable

from uvms_core.errors import UvmsError
from uvms_core.protected import ProtectedValue
from uvms_core.scenario import ObstacleSpec, Threshold


class OperatingStateError(UvmsError, ValueError):
    """Bad input to the operating-state model (unknown variable, system or state, missing signal)."""


class Precedence(IntEnum):
    """Strength of a condition kind: a lower value dominates the system's state."""

    FAULT = 0
    OBSTACLE = 1
    EVENT = 2
    OPERATOR = 3   # an operator's request: every guard outranks it


# --------------------------------------------------------------------------- guards


@dataclass(frozen=True)
class Hysteresis:
    """A two-threshold guard on a scalar signal.

    With ``enter_below`` the guard becomes active when the signal drops below
    ``enter`` and inactive when it rises above ``leave`` (``leave > enter``);
    otherwise the converse (``leave < enter``). Inside the band the guard keeps
    its value, so the number of switches of a signal oscillating around one
    threshold is bounded by the number of times it crosses the whole band.
    """

    enter: float
    leave: float
    enter_below: bool

    def __post_init__(self) -> None:
        if not (math.isfinite(self.enter) and math.isfinite(self.leave)):
            raise OperatingStateError(f"guard thresholds must be finite, got {self.enter}, {self.leave}")
        if (self.leave <= self.enter) if self.enter_below else (self.leave >= self.enter):
            side = "above" if self.enter_below else "below"
            raise OperatingStateError(f"a guard entered at {self.enter} must leave {side} it (hysteresis), "
                                      f"got leave = {self.leave}")

    @classmethod
    def from_thresholds(cls, enter: Threshold, leave: Threshold) -> "Hysteresis":
        """The guard of a scenario event (``enter: {below|above}``, ``leave: {above|below}``)."""
        if enter.below is not None:
            return cls(enter.below, float(leave.above), True)
        return cls(float(enter.above), float(leave.below), False)

    def next(self, active: bool, value: float) -> bool:
        """Guard value after seeing ``value`` (m, rad, ...) while it was ``active``."""
        if not math.isfinite(value):
            raise OperatingStateError(f"guard signal is not finite: {value}")
        if self.enter_below:
            return value <= self.leave if active else value < self.enter
        return value >= self.leave if active else value > self.enter


def count_switches(hysteresis: Hysteresis, values: Iterable[float]) -> int:
    """Number of guard changes over a signal (for tests and diagnostics of the hysteresis)."""
    active, switches = False, 0
    for value in values:
        new = hysteresis.next(active, value)
        switches += new != active
        active = new
    return switches


@dataclass
class _Guard:
    """A scenario event or obstacle guard with its current value."""

    kind: Precedence
    name: str
    system: str
    state: str
    signal: str
    hysteresis: Hysteresis
    order: int
    ramp: tuple[str, float, float] | None = None  # (variable, target, duration s)
    obstacle: ObstacleSpec | None = None  # an obstacle that adds its chain o while the guard holds
    max_acceleration: float = 0.0  # bound of the smooth handover's stop (m/s² or rad/s² of the ramped variable)
    protect: ProtectedValue | None = None
    active: bool = False


def _guard_reason(guard: _Guard, value: float) -> str:
    """Why a guard fired, for the published state."""
    side = "below" if guard.hysteresis.enter_below else "above"
    return f"{guard.name}: {guard.signal} = {value:.4f} {side} {guard.hysteresis.enter}"
