"""Guard signals and the values the operating states protect, evaluated on a scene (no ROS).

A hybrid scenario enters an operating state to keep a signal away from a
value: the §7.1.2–§7.3.2 mobile state keeps the elbow q_m2 off the singularity
q_m2 = 0, a limit guard keeps a joint inside its range, an obstacle guard keeps
a link off the obstacle. The scenario declares that value (``events[].protect``,
``obstacles[].protect_distance``); :class:`ProtectedValue` is one of them and
:func:`protected_values` lists a scenario's. Mission and guidance check them
on every tick: guidance on the reference it plans, the mission on the joints
it measures. A crossing is reported, never silent.

:class:`SignalEvaluator` computes the signals a guard reads from the scene's
current positions:

* a variable: its position (m or rad);
* ``limit_margin:<variable>``: ``min(q − lower, upper − q)`` (m or rad);
* ``manipulability:<arm>`` / ``min_singular_value:<arm>``: the product / the
  smallest of the singular values of the arm's screw matrix J (λ × n),
  expressed at its end effector so that they do not depend on the world
  origin; for the planar 3R arm of §7.1 the product is l_1 l_2 |sin q_m2|,
  zero at the thesis's singularity.

Obstacle distances (``distance:<obstacle>``) need the obstacle's current
position, which only the mission tracks; it computes them itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from uvms_core.errors import UvmsError
from uvms_core.kinematics.scene import Scene
from uvms_core.kinematics.screws import inverse_transform, transform_screws
from uvms_core.scenario import MEASURES, Scenario

OBSTACLE_SIGNAL_PREFIX = "distance:"
"""Signal name of the distance (m) from an obstacle's link to the obstacle: ``distance:<obstacle>``."""


class SignalError(UvmsError, ValueError):
    """A guard signal cannot be evaluated (a measure of a variable without limits)."""


@dataclass(frozen=True)
class ProtectedValue:
    """A signal that must stay on one side of ``limit``: above it (``safe_above``) or below it.

    ``guard`` names the event or obstacle that declares it, ``system`` the
    system whose state protects it.
    """

    guard: str
    system: str
    signal: str
    limit: float
    safe_above: bool

    def crossed(self, value: float) -> bool:
        """Whether ``value`` of the signal is at or past the limit (a non-finite value counts as crossed)."""
        if not math.isfinite(value):
            return True
        return value <= self.limit if self.safe_above else value >= self.limit

    def describe(self, value: float) -> str:
        """One line for a diagnostic: the guard, the signal's value and the limit it crossed."""
        side = "above" if self.safe_above else "below"
        return f"{self.guard}: {self.signal} = {value:.6g} must stay {side} {self.limit:g}"


def protected_values(scenario: Scenario) -> tuple[ProtectedValue, ...]:
    """Every value the scenario's events and obstacles declare protected, in declaration order."""
    spec = scenario.spec
    out = [ProtectedValue(e.name, e.system, e.enter.signal, e.protect.limit, e.protect.above is not None)
           for e in spec.events if e.protect is not None]
    out += [ProtectedValue(o.name, o.system, OBSTACLE_SIGNAL_PREFIX + o.name, float(o.protect_distance), True)
            for o in spec.obstacles if o.protect_distance is not None]
    return tuple(out)


class SignalEvaluator:
    """Guard signals of one scenario, computed from a scene's current positions.

    Args:
        scenario: the validated scenario the signals belong to.
        scene: the scene whose positions are read (the caller keeps them current).
        scene_name: scenario variable name → scene variable name.
    """

    def __init__(self, scenario: Scenario, scene: Scene, scene_name: Mapping[str, str]) -> None:
        self.scenario = scenario
        self.scene = scene
        self._scene_name = dict(scene_name)
        self._chain_of = {v: c for c in scenario.chains for v in c.spec.variables}
        self._chains = {c.name: c for c in scenario.chains}

    def value(self, signal: str) -> float:
        """The signal now: a variable's position or a measure ``<measure>:<of>`` (see the module doc)."""
        kind, _, of = signal.partition(":")
        if kind not in MEASURES:
            return float(self.scene.positions[self.scene.indices([self._scene_name[signal]])[0]])
        if kind == "limit_margin":
            lower, upper = self._chain_of[of].limits.get(of, (-math.inf, math.inf))
            if not (math.isfinite(lower) and math.isfinite(upper)):
                raise SignalError(f"limit_margin of {of!r}: the variable has no limits in the scenario")
            q = self.value(of)
            return min(q - lower, upper - q)
        chain = self._chains.get(of) or self._chain_of[of]
        columns = self.scene.indices([self._scene_name[v] for v in chain.spec.variables])
        at_end = transform_screws(inverse_transform(self.scene.link_pose(of)), self.scene.screws()[columns])
        singular = np.linalg.svd(at_end[:, list(self.scene.system.rows)].T, compute_uv=False)
        return float(np.prod(singular)) if kind == "manipulability" else float(singular[-1])

    def crossings(self, protected: Sequence[ProtectedValue]) -> list[tuple[ProtectedValue, float]]:
        """The values of ``protected`` (obstacle distances excluded) crossed now, with the signal's value."""
        out = []
        for value in protected:
            if value.signal.startswith(OBSTACLE_SIGNAL_PREFIX):
                continue
            now = self.value(value.signal)
            if value.crossed(now):
                out.append((value, now))
        return out
