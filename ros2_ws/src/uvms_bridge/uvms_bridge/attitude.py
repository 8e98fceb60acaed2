"""Vehicle pitch and roll the controller cannot track: the once-per-vehicle warning of the bridge (no rclpy).

A ``setpoint: raw`` vehicle (ArduSub guided mode via MAVROS) gets position,
velocity, yaw and yaw rate only: ArduSub holds roll and pitch level. A
scenario that plans a spatial vehicle's pitch or roll away from 0 then runs
with a vehicle that does not follow: the end effector errs by the difference.
:class:`AttitudeWatch` says so once per vehicle, from the first evidence:

- at start, from the scenario: an initial pitch or roll beyond
  :data:`LEVEL_TOLERANCE`, or a task generator for the pitch or roll variable
  other than a ``const`` holding a level value;
- else at run time: the first reference whose pitch or roll is beyond
  :data:`LEVEL_TOLERANCE` (guidance moved a secondary pitch or roll).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from uvms_bridge.config import VehicleConfig

LEVEL_TOLERANCE = 0.01  # rad (0.57°): pitch or roll beyond this is not level


class AttitudeWatch:
    """Warns once per ``setpoint: raw`` spatial vehicle that the scenario asks for pitch or roll."""

    def __init__(self, vehicles: Sequence[VehicleConfig]) -> None:
        # (chain, pitch variable, roll variable, initial pitch, initial roll) of the watched vehicles
        self._watched = [(v.chain, v.variables[4], v.variables[5], v.initial[4], v.initial[5])
                         for v in vehicles if v.setpoint == "raw" and v.spatial]
        self._warned: set[str] = set()

    def at_start(self, task: Mapping[str, Any]) -> list[str]:
        """Warnings from the scenario: initial values and the ``task`` generators (scenario ``task`` section)."""
        warnings = []
        for chain, pitch, roll, pitch0, roll0 in self._watched:
            reasons = []
            for name, variable, initial in (("pitch", pitch, pitch0), ("roll", roll, roll0)):
                if abs(initial) > LEVEL_TOLERANCE:
                    reasons.append(f"initial {name} {variable} = {initial:.4g} rad")
                generator = task.get(variable)
                if generator is not None and not _holds_level(generator):
                    reasons.append(f"{name} {variable} planned by a {generator.generator} generator")
            if reasons:
                warnings.append(self._warn(chain, "; ".join(reasons)))
        return warnings

    def check(self, names: Sequence[str], positions: Sequence[float]) -> list[str]:
        """Warnings from one reference (scenario names, values in rad): the first pitch or roll beyond tolerance.

        Cheap once every watched vehicle has been warned about (then it returns at once).
        """
        pending = [w for w in self._watched if w[0] not in self._warned]
        if not pending:
            return []
        values = dict(zip(names, positions))
        warnings = []
        for chain, pitch, roll, _, _ in pending:
            off = [f"{name} {variable} = {values[variable]:.4g} rad" for name, variable in (("pitch", pitch),
                                                                                            ("roll", roll))
                   if abs(values[variable]) > LEVEL_TOLERANCE]
            if off:
                warnings.append(self._warn(chain, "a reference has " + " and ".join(off)))
        return warnings

    def _warn(self, chain: str, reason: str) -> str:
        self._warned.add(chain)
        return (f"vehicle {chain}: {reason}, but ArduSub's guided mode (setpoint: raw) holds pitch and roll level: "
                f"the vehicle will not track them (warned once; |angle| > {LEVEL_TOLERANCE} rad)")


def _holds_level(generator: Any) -> bool:
    """A ``const`` generator holding the initial value (checked apart) or a level value."""
    if generator.generator != "const":
        return False
    return generator.value is None or abs(generator.value) <= LEVEL_TOLERANCE
