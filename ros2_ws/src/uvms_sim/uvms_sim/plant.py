"""Kinematic plant: the simulated vehicle and arm joints follow their references.

The plant holds one position per chain variable (m for prismatic/vehicle
translation variables, rad for revolute/orientation variables). A reference
``q_r`` for a subset of the variables moves those variables to ``q_r`` at the
next step; variables without a reference keep their position. Non-finite or
unknown references are rejected and reported, never applied or clamped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence


class PlantInputError(ValueError):
    """A reference could not be applied to the plant (the message says why)."""


@dataclass
class ReferenceReport:
    """Outcome of applying one reference message."""

    applied: list[str] = field(default_factory=list)
    unknown: list[str] = field(default_factory=list)


class KinematicPlant:
    """Joint positions that follow references exactly (ideal actuators)."""

    def __init__(self, names: Sequence[str], positions: Sequence[float]) -> None:
        if len(names) != len(positions):
            raise PlantInputError(
                f"joint_names has {len(names)} entries but initial_positions has {len(positions)}"
            )
        if len(set(names)) != len(names):
            duplicated = sorted({n for n in names if list(names).count(n) > 1})
            raise PlantInputError(f"joint_names repeats {duplicated}")
        bad = [n for n, q in zip(names, positions) if not math.isfinite(q)]
        if bad:
            raise PlantInputError(f"initial_positions are not finite for {bad}")
        self._names = list(names)
        self._index = {name: i for i, name in enumerate(self._names)}
        self._positions = [float(q) for q in positions]
        self._velocities = [0.0] * len(self._names)

    @property
    def names(self) -> list[str]:
        """Chain variable names in plant order."""
        return list(self._names)

    @property
    def positions(self) -> list[float]:
        """Current positions (m or rad), in ``names`` order."""
        return list(self._positions)

    @property
    def velocities(self) -> list[float]:
        """Velocities of the last step (m/s or rad/s), in ``names`` order."""
        return list(self._velocities)

    def apply_reference(
        self, names: Sequence[str], positions: Sequence[float], step: float
    ) -> ReferenceReport:
        """Move the named variables to their reference positions in one step.

        The velocity reported for a moved variable is the finite difference
        ``(q_r - q) / step`` (s). The whole message is rejected, leaving the
        plant unchanged, if its lengths differ or any value is not finite.
        """
        if step <= 0.0 or not math.isfinite(step):
            raise PlantInputError(f"step must be a positive finite time in s, got {step}")
        if len(names) != len(positions):
            raise PlantInputError(
                f"reference has {len(names)} names but {len(positions)} positions"
            )
        non_finite = [n for n, q in zip(names, positions) if not math.isfinite(q)]
        if non_finite:
            raise PlantInputError(f"reference positions are not finite for {non_finite}")
        report = ReferenceReport()
        new_velocities = [0.0] * len(self._names)
        for name, target in zip(names, positions):
            i = self._index.get(name)
            if i is None:
                report.unknown.append(name)
                continue
            new_velocities[i] = (target - self._positions[i]) / step
            self._positions[i] = float(target)
            report.applied.append(name)
        self._velocities = new_velocities
        return report
