"""The task: trajectory generators mapped to the chain's primary variables (thesis §6.3, class Task).

Only primary variables have a reference. When the partition changes
(repartitioning, §4.3) the task follows it:

- a variable that stays primary keeps its generator;
- a variable that becomes secondary loses its generator (guidance solves it);
- a variable that becomes primary gets a new generator: the one the caller
  gives (an event's ramp, a fault's lock), else the scenario's generator for
  it, else a hold at its current position.

Switching is ``smooth`` by default: the new generator is entered through a
quintic :class:`~uvms_mission.trajectories.Handoff` that starts from the
variable's current position and velocity, so joint velocities have no jump at
the switch. A variable that becomes primary with a hold (a vehicle leaving
its mobile state) is stopped where its motion takes it within
``longest_stop`` s (:func:`~uvms_mission.handover.stop_and_hold`), not sent
back to where it was at the switch. A generator the operating-state machine
already built from the variable's state (its handover, ``entered``) is used
as it is. ``abrupt`` reproduces the thesis: the new generator starts at the
current position with its own velocity (the spikes of the thesis's
Figs. 45–51 and 65–69).

An operator hold (:meth:`Task.hold`) stops every primary variable smoothly
from its reference and holds it, whatever the switching; a variable that
becomes primary while held is stopped and held too (a generator the
operating-state machine gives, a ramp or a joint lock, still applies: the
guards keep the chain safe). :meth:`Task.resume` goes on with the task where
the hold stopped it: every generator later by the time held
(:class:`~uvms_mission.trajectories.Delayed`), entered from the reference.
"""

from __future__ import annotations

import math
from typing import Iterable, Literal, Mapping

import numpy as np

from uvms_core.scenario import ConstGenerator, ScenarioSpec, SegmentsGenerator, WaypointGenerator
from uvms_mission.handover import DEFAULT_LONGEST_STOP, DEFAULT_MAX_ACCELERATION, stop_and_hold
from uvms_mission.trajectories import (
    Const,
    Delayed,
    Handoff,
    LinearPoly,
    SequenceGenerator,
    Spline,
    TrajectoryGenerator,
    TrajectorySample,
)

SwitchingMode = Literal["smooth", "abrupt"]


def generator_from_spec(spec: ConstGenerator | WaypointGenerator | SegmentsGenerator, initial: float,
                        end_time: float) -> TrajectoryGenerator:
    """The generator a scenario file describes, for a variable starting at ``initial`` (m or rad).

    ``segments`` is a :class:`~uvms_mission.trajectories.SequenceGenerator` stopping at every
    join: each segment starts and ends at rest at its waypoint's time.
    """
    if isinstance(spec, ConstGenerator):
        return Const(initial if spec.value is None else spec.value, 0.0, end_time)
    offset = initial if spec.relative else 0.0
    if isinstance(spec, SegmentsGenerator):
        segments = [_waypoint_generator(segment, offset) for segment in spec.segments]
        return SequenceGenerator(segments, stops=True)
    return _waypoint_generator(spec, offset)


def _waypoint_generator(spec: WaypointGenerator, offset: float) -> TrajectoryGenerator:
    """The generator of a waypoint spec, its positions shifted by ``offset`` (m or rad)."""
    positions = [offset + p for p in spec.positions]
    if spec.generator == "linear_poly":
        return LinearPoly(spec.times, positions)
    if spec.generator == "spline":
        return Spline(spec.times, positions, boundary=spec.boundary)
    return SequenceGenerator.through_waypoints(spec.times, positions, stops=spec.stops)


def hold(position: float, start_time: float, end_time: float) -> Const:
    """A hold at ``position`` (TrajConst) from ``start_time`` on."""
    return Const(position, start_time, max(end_time, start_time + 1e-9))


class Task:
    """Generators of the primary variables, following the partition."""

    def __init__(
        self,
        spec: ScenarioSpec,
        initial: Mapping[str, float],
        primary: Iterable[str],
        switching: SwitchingMode = "smooth",
        transition_time: float = 1.0,
        longest_stop: float = DEFAULT_LONGEST_STOP,
        stop_acceleration: float = DEFAULT_MAX_ACCELERATION,
    ) -> None:
        if switching not in ("smooth", "abrupt"):
            raise ValueError(f"switching must be 'smooth' or 'abrupt', got {switching!r}")
        for name, value in (("transition_time", transition_time), ("longest_stop", longest_stop),
                            ("stop_acceleration", stop_acceleration)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        self.longest_stop = longest_stop
        self.stop_acceleration = stop_acceleration
        self._end_time = spec.time.duration
        self._file_generators = {
            variable: generator_from_spec(generator, initial[variable], self._end_time)
            for variable, generator in spec.task.items()
        }
        self.switching: SwitchingMode = switching
        self.transition_time = transition_time
        self._active: dict[str, TrajectoryGenerator] = {}
        self.held_since: float | None = None    # s: the operator hold in force began then (None: not held)
        self._paused: dict[str, TrajectoryGenerator] = {}   # the generators a hold stopped
        self._delay = 0.0                       # s the task was held in all: its generators run that much later
        for variable in primary:
            self._active[variable] = self._file_generators.get(variable) or hold(initial[variable], 0.0, self._end_time)

    @property
    def primary(self) -> list[str]:
        """Variables that have a reference now."""
        return list(self._active)

    def generator(self, variable: str) -> TrajectoryGenerator:
        """The generator now driving ``variable`` (KeyError when it is secondary)."""
        return self._active[variable]

    def set_primary(
        self,
        primary: Iterable[str],
        t: float,
        current: Mapping[str, TrajectorySample],
        given: Mapping[str, TrajectoryGenerator] | None = None,
        entered: Iterable[str] = (),
    ) -> list[str]:
        """Follow a new partition at time ``t`` (s); returns the variables that became primary.

        ``current`` holds the state of every variable that becomes primary;
        ``given`` supplies generators for some of them (ramps, locks); those
        named in ``entered`` already start from the variable's state at ``t``.
        """
        primary = list(primary)
        given = dict(given or {})
        entered = set(entered)
        new = [v for v in primary if v not in self._active]
        missing = [v for v in new if v not in current]
        if missing:
            raise KeyError(f"no current state for variables becoming primary: {missing}")
        kept = {v: g for v, g in self._active.items() if v in primary}
        for variable in new:
            if variable in given:
                kept[variable] = self._enter(current[variable], t, given[variable], variable in entered)
            else:
                kept[variable] = self._resume(variable, t, current[variable])
        for variable, generator in given.items():
            if variable in kept and variable not in new:
                kept[variable] = self._enter(current[variable], t, generator, variable in entered)
        self._active = {v: kept[v] for v in primary}
        return new

    def rejoin(self, t: float, measured: Mapping[str, TrajectorySample]) -> None:
        """Enter the generators of the primaries in ``measured`` again at ``t`` (s), from their measured state.

        For a task built at the start of a run that joins it at ``t`` (a restarted
        mission): each such variable is entered as one that becomes primary is,
        its scenario generator while that still runs, else a hold where it was
        measured, not where the scenario started it.
        """
        for variable in self._active:
            if variable in measured:
                self._active[variable] = self._resume(variable, t, measured[variable])

    def hold(self, t: float) -> bool:
        """Operator hold at ``t`` (s): every primary stops from its reference ``q_d(t), q̇_d(t)`` within
        :attr:`longest_stop` s (at most :attr:`stop_acceleration`) and holds there. False when the task
        is held already (nothing changes)."""
        if self.held_since is not None:
            return False
        self._paused = dict(self._active)
        self.held_since = t
        self._active = {variable: stop_and_hold(self._reference_state(variable, t), t, self._end_time,
                                                self.stop_acceleration, self.longest_stop)
                        for variable in self._active}
        return True

    def resume(self, t: float) -> bool:
        """Go on at ``t`` (s) where the hold stopped the task: each primary's generator of before the hold
        (a variable that became primary since: its scenario generator) later by the time held, entered
        from its reference at ``t``. False when the task is not held (nothing changes)."""
        if self.held_since is None:
            return False
        delay = t - self.held_since
        self._delay += delay
        self.held_since = None
        resumed = {}
        for variable in self._active:
            state = self._reference_state(variable, t)
            paused = self._paused.get(variable)
            resumed[variable] = (self._enter(state, t, Delayed(paused, delay)) if paused is not None
                                 else self._resume(variable, t, state))
        self._active, self._paused = resumed, {}
        return True

    def set_goal(self, t: float, generators: Mapping[str, TrajectoryGenerator]) -> None:
        """A goal's ``generators`` drive their primaries from ``t`` (s), each entered from its reference
        ``q_d(t), q̇_d(t)`` through a :class:`~uvms_mission.trajectories.Handoff` (whatever the switching:
        a goal is not a thesis switch); they replace the scenario's generators of those variables, so a
        variable that becomes primary again goes on with the goal. A hold in force ends: the variables
        the goal does not drive stay where the hold stopped them. KeyError for a secondary variable."""
        missing = [v for v in generators if v not in self._active]
        if missing:
            raise KeyError(f"goal variables {missing} are not primary")
        if self.held_since is not None:
            self.held_since, self._paused = None, {}
        for variable, generator in generators.items():
            self._active[variable] = Handoff(self._reference_state(variable, t), t, generator, self.transition_time)
            # Stored so that the delay of the holds before now does not apply to it (_file_generator).
            self._file_generators[variable] = Delayed(generator, -self._delay) if self._delay else generator

    def set_servo(self, generators: Mapping[str, TrajectoryGenerator]) -> None:
        """A servo tick's ``generators`` (each starting at its variable's reference state) drive their
        primaries as they are; the scenario's generators of those variables are dropped, so a variable
        that becomes primary again stops where the servo left it. KeyError for a secondary variable."""
        missing = [v for v in generators if v not in self._active]
        if missing:
            raise KeyError(f"servo variables {missing} are not primary")
        for variable, generator in generators.items():
            self._active[variable] = generator
            self._file_generators.pop(variable, None)

    def cancel(self, t: float, variables: Iterable[str]) -> None:
        """Cancel a goal at ``t`` (s): the task holds (:meth:`hold`, if not held already), and the goal's
        ``variables`` stay where they stop, also after a :meth:`resume` or when they become primary again."""
        self.hold(t)
        for variable in variables:
            self._file_generators.pop(variable, None)
            if variable in self._paused:
                self._paused[variable] = hold(self._active[variable].at(self._end_time).position, t, self._end_time)

    def _reference_state(self, variable: str, t: float) -> TrajectorySample:
        """Position and velocity of ``variable``'s reference at ``t`` (s), where a new generator starts."""
        sample = self._active[variable].at(t)
        return TrajectorySample(sample.position, sample.velocity)

    def _file_generator(self, variable: str) -> TrajectoryGenerator | None:
        """The scenario's generator of ``variable``, later by the time the task was held."""
        generator = self._file_generators.get(variable)
        if generator is None or not self._delay or isinstance(generator, Const):
            return generator
        return Delayed(generator, self._delay)

    def _resume(self, variable: str, t: float, state: TrajectorySample) -> TrajectoryGenerator:
        """Generator of a variable that becomes primary at ``t`` (s) without one given: while the task is
        held, a smooth stop from ``state``; else its scenario generator while that still runs, entered
        from ``state``; else a hold, where a smooth stop from ``state`` ends (at ``state`` itself when
        abrupt)."""
        if self.held_since is not None:
            return stop_and_hold(state, t, self._end_time, self.stop_acceleration, self.longest_stop)
        from_file = self._file_generator(variable)
        if from_file is not None and not isinstance(from_file, Const) and from_file.end_time > t:
            return self._enter(state, t, from_file)
        if self.switching == "abrupt":
            return hold(state.position, t, self._end_time)
        return stop_and_hold(state, t, self._end_time, self.stop_acceleration, self.longest_stop)

    def _enter(self, state: TrajectorySample, t: float, generator: TrajectoryGenerator,
               entered: bool = False) -> TrajectoryGenerator:
        """The generator entered at ``t`` from ``state``: through a handoff (smooth, unless already
        ``entered``) or directly."""
        if self.switching == "abrupt" or entered:
            return generator
        return Handoff(state, t, generator, self.transition_time)

    def reference(self, t: float) -> dict[str, TrajectorySample]:
        """Position, velocity and acceleration of every primary variable at ``t``."""
        return {variable: generator.at(t) for variable, generator in self._active.items()}


class TickTable:
    """The task's primaries sampled on the tick grid ``t_k = k Δt``, ``k = first … last``.

    One vectorised :meth:`~uvms_mission.trajectories.TrajectoryGenerator.sample`
    call per primary variable, made when the partition changes, replaces the
    per-tick evaluation of every generator. Times off the grid (Runge–Kutta
    stages) are evaluated from the generators. Valid until the task's
    generators change (:meth:`Task.set_primary`): build a new table then.

    Args:
        task: the task whose primaries (in :attr:`Task.primary` order) are tabulated.
        step: Δt (s).
        first, last: first and last tick index of the grid.
    """

    def __init__(self, task: Task, step: float, first: int, last: int) -> None:
        self.names = task.primary
        self._task = task
        self._step = step
        self._first = first
        times = np.arange(first, last + 1) * step
        columns = [task.generator(v).sample(times)[:2] for v in self.names]
        self._positions = np.array([c[0] for c in columns]).T.reshape(times.size, -1)
        self._velocities = np.array([c[1] for c in columns]).T.reshape(times.size, -1)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(q_d, q̇_d) of :attr:`names` at ``t`` (s): a grid row when ``t`` is a tick time
        (within 1 ns), else from the generators."""
        k = int(round(t / self._step)) - self._first
        if 0 <= k < len(self._positions) and abs((k + self._first) * self._step - t) < 1e-9:
            return self._positions[k], self._velocities[k]
        samples = self._task.reference(t)
        return (np.array([samples[v].position for v in self.names]),
                np.array([samples[v].velocity for v in self.names]))
