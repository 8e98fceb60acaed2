"""Kinematic plant: the simulated vehicle and arm joints follow their references.

The plant holds one position per chain variable (m for prismatic/vehicle
translation variables, rad for revolute/orientation variables). A reference
``q_r`` for a subset of the variables moves those variables towards ``q_r`` in
one step Δt; variables without a reference keep their position. Non-finite or
unknown references are rejected and reported, never applied or clamped.

Per joint, optionally (ideal actuators when absent):

- a first-order actuator lag ``τ q̇ + q = q_r`` with q_r held over the step,
  discretised exactly: ``q ← q + (1 − e^{−Δt/τ}) (q_r − q)``;
- a rate limit ``|q̇| ≤ r``: the step is clipped to ``±r Δt`` and the joint is
  reported in :attr:`ReferenceReport.rate_limited` (never silently);
- a lock (scheduled joint fault): the joint stays where it is, its reference
  is ignored and reported in :attr:`ReferenceReport.locked`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

from uvms_core.errors import UvmsError


class PlantInputError(UvmsError, ValueError):
    """A reference could not be applied to the plant (the message says why)."""


@dataclass
class ReferenceReport:
    """Outcome of applying one reference message."""

    applied: list[str] = field(default_factory=list)
    unknown: list[str] = field(default_factory=list)
    rate_limited: list[str] = field(default_factory=list)  # joints whose step the rate limit clipped
    locked: list[str] = field(default_factory=list)        # joints whose reference a lock ignored


class KinematicPlant:
    """Joint positions that follow references exactly (ideal actuators)."""

    def __init__(self, names: Sequence[str], positions: Sequence[float],
                 time_constants: Mapping[str, float] | None = None,
                 rate_limits: Mapping[str, float] | None = None, ignored: Sequence[str] = ()) -> None:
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
        self._tau = self._per_joint("time constant", time_constants or {}, allow_zero=True)
        self._rate = self._per_joint("rate limit", rate_limits or {}, allow_zero=False)
        self._locked: set[str] = set()
        self._ignored = frozenset(ignored)  # names references may carry that are no joints (virtual chains)

    def _per_joint(self, what: str, values: Mapping[str, float], allow_zero: bool) -> dict[str, float]:
        """Validate a per-joint parameter: known names, finite, positive (or zero when allowed)."""
        unknown = sorted(set(values) - set(self._names))
        if unknown:
            raise PlantInputError(f"{what} given for joints the plant does not have: {unknown}")
        bad = sorted(n for n, v in values.items() if not (math.isfinite(v) and (v > 0 or (allow_zero and v == 0))))
        if bad:
            raise PlantInputError(f"{what} must be {'non-negative' if allow_zero else 'positive'} and finite for {bad}")
        return {n: float(v) for n, v in values.items()}

    def lock(self, name: str) -> None:
        """Freeze joint ``name`` where it is from now on (a joint-lock fault)."""
        if name not in self._index:
            raise PlantInputError(f"cannot lock {name!r}: the plant has no such joint")
        self._locked.add(name)

    @property
    def locked(self) -> list[str]:
        """Locked joints, in plant order."""
        return [n for n in self._names if n in self._locked]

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
        """Move the named variables towards their reference positions over one step (s).

        The velocity reported for a variable is the finite difference
        ``(q_new - q) / step``. The whole message is rejected, leaving the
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
                if name not in self._ignored:
                    report.unknown.append(name)
                continue
            if name in self._locked:
                report.locked.append(name)
                continue
            current = self._positions[i]
            tau = self._tau.get(name, 0.0)
            new = float(target) if tau == 0.0 else current + (1.0 - math.exp(-step / tau)) * (target - current)
            limit = self._rate.get(name)
            if limit is not None and abs(new - current) > limit * step:
                new = current + math.copysign(limit * step, new - current)
                report.rate_limited.append(name)
            new_velocities[i] = (new - current) / step
            self._positions[i] = new
            report.applied.append(name)
        self._velocities = new_velocities
        return report


class FaultSchedule:
    """Scheduled joint locks ``(at, joint)`` (s, scenario name) of a scenario's ``faults``."""

    def __init__(self, locks: Sequence[tuple[float, str]], joints: Sequence[str]) -> None:
        unknown = sorted({joint for _, joint in locks} - set(joints))
        if unknown:
            raise PlantInputError(f"faults lock joints the plant does not have: {unknown}")
        bad = [at for at, _ in locks if not (math.isfinite(at) and at >= 0.0)]
        if bad:
            raise PlantInputError(f"fault times must be finite and non-negative (s), got {bad}")
        self._pending = sorted(locks)

    def due(self, t: float) -> list[str]:
        """Joints whose lock time has come at ``t`` (s), each returned once, in time order."""
        due = [joint for at, joint in self._pending if at <= t + 1e-12]
        self._pending = [(at, joint) for at, joint in self._pending if at > t + 1e-12]
        return due
