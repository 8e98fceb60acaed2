"""Schema of what happens during a run: state-machine events (guards with hysteresis), scheduled
faults, systems joining a cooperative task, and obstacles."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from uvms_core.reconfiguration import template

from .base import Name, PositiveFloat, _Strict

MEASURES = ("manipulability", "min_singular_value", "limit_margin")
"""Guard measures: of an arm chain (``manipulability`` = √det(J Jᵀ) and ``min_singular_value``
σ_min of its screw matrix at the end effector) or of a variable (``limit_margin``: distance, m or
rad, to the nearer of its limits)."""


class Threshold(_Strict):
    """A signal below or above a value: a ``variable`` (m or rad) or a ``measure`` ``of`` a chain/variable."""

    variable: Name | None = None
    measure: Literal[MEASURES] | None = None  # type: ignore[valid-type]
    of: Name | None = None
    below: float | None = None
    above: float | None = None

    @model_validator(mode="after")
    def _one_side(self) -> "Threshold":
        if (self.below is None) == (self.above is None):
            raise ValueError("give exactly one of 'below' or 'above'")
        if (self.variable is None) == (self.measure is None):
            raise ValueError("give exactly one of 'variable' or 'measure'")
        if (self.measure is None) != (self.of is None):
            raise ValueError("'of' names the chain or variable of a 'measure', and only of one")
        return self

    @property
    def signal(self) -> str:
        """Name of the watched signal: the variable, or ``<measure>:<of>``."""
        return self.variable if self.variable is not None else f"{self.measure}:{self.of}"


class RampSpec(_Strict):
    """Generator of a variable made primary by an event: reach ``target`` in ``duration`` s."""

    variable: Name
    target: float
    duration: PositiveFloat


class ProtectSpec(_Strict):
    """The value an event's state exists to keep its signal away from (a singularity, a joint limit).

    Exactly one of ``above`` / ``below``: the signal must stay above (below) it.
    An event entered ``below`` θ protects a value ``above`` L < θ, and conversely.
    """

    above: float | None = None
    below: float | None = None

    @model_validator(mode="after")
    def _one_side(self) -> "ProtectSpec":
        if (self.above is None) == (self.below is None):
            raise ValueError("give exactly one of 'above' or 'below'")
        return self

    @property
    def limit(self) -> float:
        """The protected value (units of the signal)."""
        return float(self.above if self.above is not None else self.below)  # type: ignore[arg-type]


class HandoverSpec(_Strict):
    """How smooth switching hands an event's ramped variable over (``uvms_mission.handover``).

    ``max_acceleration`` (m/s² or rad/s², of the ramped variable) bounds the stop
    that precedes the ramp, and so sets how far ahead of the entry threshold the
    state is entered.
    """

    max_acceleration: PositiveFloat = 10.0


class EventSpec(_Strict):
    """Guard of an operating state with hysteresis: enter on ``enter``, leave on ``leave``.

    ``protect``: the value the state keeps the signal from crossing (checked at
    every tick, planned and measured); ``handover``: the smooth-switching bounds.
    """

    name: Name
    system: Name
    state: Name
    enter: Threshold
    leave: Threshold
    ramp: RampSpec | None = None
    protect: ProtectSpec | None = None
    handover: HandoverSpec = Field(default_factory=HandoverSpec)

    @model_validator(mode="after")
    def _hysteresis(self) -> "EventSpec":
        if self.enter.signal != self.leave.signal:
            raise ValueError("enter and leave must watch the same variable or measure")
        if self.enter.below is not None:
            if self.leave.above is None or self.leave.above <= self.enter.below:
                raise ValueError("an event entered 'below' must leave 'above' a larger value (hysteresis)")
        elif self.leave.below is None or self.leave.below >= (self.enter.above or 0.0):
            raise ValueError("an event entered 'above' must leave 'below' a smaller value (hysteresis)")
        if self.protect is not None:
            if self.enter.below is not None and not (self.protect.above is not None
                                                     and self.protect.above < self.enter.below):
                raise ValueError(f"an event entered below {self.enter.below} protects a value 'above' a smaller one")
            if self.enter.above is not None and not (self.protect.below is not None
                                                     and self.protect.below > self.enter.above):
                raise ValueError(f"an event entered above {self.enter.above} protects a value 'below' a larger one")
        return self


class FaultSpec(_Strict):
    """A scheduled fault: joint ``lock`` frozen from time ``at`` (s) on; ``system`` enters ``state``."""

    at: Annotated[float, Field(ge=0.0)]
    lock: Name
    system: Name
    state: Name


class JoinGraspSpec(_Strict):
    """The grasp chain r a joining system adds (thesis §4.1.2): from the piece's link to its end effector."""

    name: Name
    base: str                  # link of the piece, e.g. t
    end: str                   # end effector of the joining arm, e.g. m3
    variables: Annotated[list[Name], Field(min_length=1, max_length=6)]   # λ names, checked with the scene


class JoinSpec(_Strict):
    """A system joining a cooperative task at ``at`` (s): its grasp chain is added (reconfiguration,
    Eqs. 4.22–4.23), held at the relative pose it closes then, and ``system`` enters ``state``;
    with ``leave_at`` it lets go (chain removed, back to its initial state)."""

    system: Name
    at: Annotated[float, Field(ge=0.0)]
    state: Name
    grasp: JoinGraspSpec
    leave_at: float | None = None

    @model_validator(mode="after")
    def _leaves_after_joining(self) -> "JoinSpec":
        if self.leave_at is not None and not self.leave_at > self.at:
            raise ValueError(f"leave_at {self.leave_at} s must be after at {self.at} s")
        return self


CLEAR_RATIO = 1.2
"""Default ``clear_distance`` of an obstacle as a multiple of its ``safe_distance`` (hysteresis band)."""


class ObstacleSpec(_Strict):
    """A point obstacle (m) and the link that must keep ``safe_distance`` (m) from it."""

    name: Name
    position: Annotated[list[float], Field(min_length=2, max_length=3)]
    link: str
    safe_distance: PositiveFloat
    clear_distance: PositiveFloat | None = None   # guard leaves above it; default CLEAR_RATIO × safe_distance
    system: Name
    state: Name
    chain: bool = False                 # reconfiguration: add the obstacle chain o while the guard holds
    clearing_time: PositiveFloat = 1.0  # s for the imposed distance ρ to ramp out past clear_distance
    protect_distance: PositiveFloat | None = None  # m the link must never come closer than (< safe_distance)

    @model_validator(mode="after")
    def _hysteresis(self) -> "ObstacleSpec":
        if self.clear_distance is not None and self.clear_distance <= self.safe_distance:
            raise ValueError(f"clear_distance {self.clear_distance} m must exceed safe_distance "
                             f"{self.safe_distance} m (hysteresis)")
        if self.protect_distance is not None and self.protect_distance >= self.safe_distance:
            raise ValueError(f"protect_distance {self.protect_distance} m must be below safe_distance "
                             f"{self.safe_distance} m (the guard acts before the protected distance)")
        return self

    @property
    def leave_distance(self) -> float:
        """Distance (m) above which the obstacle guard clears."""
        return CLEAR_RATIO * self.safe_distance if self.clear_distance is None else self.clear_distance

    @property
    def chain_name(self) -> str:
        """Name of the obstacle chain o this obstacle adds (with ``chain: true``)."""
        return f"o_{self.name}"

    def chain_variables(self, order: int) -> tuple[str, ...]:
        """Scenario names of the obstacle chain's joints, ``<name>_<joint>`` (``<name>_rho`` is the distance)."""
        return tuple(f"{self.name}_{joint}" for joint in template("obstacle", order).names)

    @property
    def clearing_target(self) -> float:
        """Distance (m) the imposed ρ ramps to: past ``clear_distance`` by 1 % of the hysteresis band,
        so that the guard clears once the ramp is done."""
        return self.leave_distance + 0.01 * (self.leave_distance - self.safe_distance)
