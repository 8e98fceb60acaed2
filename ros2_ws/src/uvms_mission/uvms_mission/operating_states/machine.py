"""The per-system hybrid operating-state machine (thesis §4.3, §6.3 ``Mission.verifyState``).

The composition rules it follows are described in :mod:`uvms_mission.operating_states`.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Iterable, Mapping

import numpy as np

from uvms_core.protected import OBSTACLE_SIGNAL_PREFIX, protected_values
from uvms_core.scenario import WORLD, ObstacleSpec, Scenario
from uvms_mission.handover import anticipated_value, safe_stop_duration, stop_then_ramp
from uvms_mission.operating_states.guards import (
    Hysteresis,
    OperatingStateError,
    Precedence,
    _Guard,
    _guard_reason,
)
from uvms_mission.operating_states.model import ChainChange, Condition, ModelUpdate, SystemState
from uvms_mission.trajectories import Const, LinearPoly, TrajectoryGenerator, TrajectorySample

PLAN_CHECK_STEP = 1e-3
"""Sampling step (s) of the check that a new generator keeps its variable clear of a protected value."""


class OperatingStateMachine:
    """Per-system hybrid state machine driven by a validated :class:`Scenario`.

    Per tick (the mission node, or :class:`uvms_mission.mission_run.MissionStepper`):

    1. plant-reported locks → :meth:`report_fault`; chain requests →
       :meth:`add_chain` / :meth:`remove_chain` (any time between ticks);
    2. ``update = machine.update(t, signals)`` at the tick boundary, with
       ``signals`` ⊇ :meth:`signals_needed` (variable positions, obstacle distances);
    3. if ``update.changed``: apply ``update.chain_changes``, repartition the
       solver with ``update.primary``, set ``update.weights`` (others 1), call
       ``Task.set_primary(update.primary, t, current, update.generators)`` with
       ``current`` the measured position/velocity overridden by ``update.current``,
       and publish ``update.states`` (latched) with ``update.revision``.

    With ``anticipate`` (smooth switching) an event is entered when the value
    its signal will have at the end of the handover's stop crosses the entry
    threshold, and its ramp starts with that stop
    (:func:`~uvms_mission.handover.stop_then_ramp`); without it (abrupt, the
    thesis) when the signal itself crosses, and the ramp starts at rest.
    """

    def __init__(self, scenario: Scenario, anticipate: bool = False) -> None:
        spec = scenario.spec
        self._scenario = scenario
        self.anticipate = anticipate
        self.protected = protected_values(scenario)
        protect = {value.guard: value for value in self.protected}
        self._end_time = spec.time.duration
        self._variables = list(scenario.variables())
        self._owner = {v: name for name, system in spec.systems.items() for chain in scenario.chains
                       if chain.name in (system.vehicle, *system.arms) for v in chain.spec.variables}
        self._guards: list[_Guard] = []
        # Where each obstacle is now (m, world frame; z = 0 in planar scenes): the file's, until moved.
        self.obstacle_positions: dict[str, np.ndarray] = {
            o.name: np.array([*o.position, 0.0][:3], dtype=float) for o in spec.obstacles}
        for i, event in enumerate(spec.events):
            ramp = None if event.ramp is None else (event.ramp.variable, event.ramp.target, event.ramp.duration)
            self._guards.append(_Guard(Precedence.EVENT, event.name, event.system, event.state, event.enter.signal,
                                       Hysteresis.from_thresholds(event.enter, event.leave), i, ramp,
                                       max_acceleration=event.handover.max_acceleration,
                                       protect=protect.get(event.name)))
        for i, obstacle in enumerate(spec.obstacles):
            self._guards.append(_Guard(Precedence.OBSTACLE, obstacle.name, obstacle.system, obstacle.state,
                                       OBSTACLE_SIGNAL_PREFIX + obstacle.name,
                                       Hysteresis(obstacle.safe_distance, obstacle.leave_distance, True), i,
                                       obstacle=obstacle if obstacle.chain else None,
                                       protect=protect.get(obstacle.name)))
        self._scheduled = sorted(enumerate(spec.faults), key=lambda item: (item[1].at, item[0]))
        self._reported: list[tuple[float, str, float, str, str]] = []
        self._joins_done: set[tuple[int, str]] = set()  # (join index, "join" | "leave") already applied
        self._conditions: dict[tuple[Precedence, str], Condition] = {}
        self._added_chains: dict[str, ChainChange] = {}
        self._pending_chains: list[ChainChange] = []
        self._revision = 0
        self._states = {name: SystemState(name, s.initial_state, "initial state", 0.0, ())
                        for name, s in spec.systems.items()}
        self._primary, self._weights, self._holder = self._compose()
        self._last: ModelUpdate = ModelUpdate(0.0, 0, False, dict(self._states), self._primary, self._weights)

    # ------------------------------------------------------------------ inputs

    @property
    def revision(self) -> int:
        """Model revision: 0 at start, +1 at every tick boundary that changed the model."""
        return self._revision

    @property
    def current(self) -> ModelUpdate:
        """The model now in force (the last update)."""
        return self._last

    def signals_needed(self) -> list[str]:
        """Signal names :meth:`update` reads: guarded variables or measures, ramped and locked
        variables, obstacle distances."""
        names = [g.signal for g in self._guards] + [g.ramp[0] for g in self._guards if g.ramp is not None]
        names += [spec.lock for _, spec in self._scheduled]
        return list(dict.fromkeys(names))

    def report_fault(self, t: float, variable: str, position: float, system: str | None = None,
                     state: str | None = None) -> None:
        """A joint lock observed by the plant at ``t`` (s), the joint stopped at ``position`` (m or rad).

        Applied at the next tick boundary. ``system`` and ``state`` default to a
        scenario fault of the same variable (else to the variable's system, and
        ``state`` must be given).
        """
        if variable not in self._owner:
            raise OperatingStateError(f"cannot lock {variable!r}: not a joint of any system")
        spec = next((f for _, f in self._scheduled if f.lock == variable), None)
        system = system or (spec.system if spec is not None else self._owner[variable])
        state = state or (spec.state if spec is not None else None)
        if state is None or state not in self._scenario.spec.systems[system].states:
            raise OperatingStateError(f"no operating state {state!r} of {system} for the lock of {variable!r}")
        if not math.isfinite(position):
            raise OperatingStateError(f"lock position of {variable!r} is not finite: {position}")
        self._reported.append((float(t), variable, float(position), system, state))

    def state_request_problem(self, system: str, state: str) -> str:
        """Why an operator may not keep ``system`` in ``state`` now ('' when it may): an unknown system
        or state, or a guard condition (fault, obstacle, event) holding on the system for another state,
        which outranks any request. An empty ``state`` (release) is refused only for an unknown system."""
        problem = self._unknown_state(system, state)
        guard = None if problem or not state else self._dominant(system, below=Precedence.OPERATOR)
        if guard is not None and guard.state != state:
            return (f"{system} is {guard.state} because of {guard.name} ({guard.reason}); a guard outranks an "
                    "operator request")
        return problem

    def _unknown_state(self, system: str, state: str) -> str:
        """Why (``system``, ``state``) names no state of the scenario ('' when it does; '' state: any)."""
        systems = self._scenario.spec.systems
        if system not in systems:
            return f"{system!r} is not a system of the scenario (systems: {sorted(systems)})"
        if state and state not in systems[system].states:
            return f"{state!r} is not a state of {system} (states: {sorted(systems[system].states)})"
        return ""

    def request_state(self, t: float, system: str, state: str) -> None:
        """From tick ``t`` (s) on, keep ``system`` in ``state`` whenever no guard condition holds on it
        (a guard that holds outranks the request: the request waits under it), or release the system to
        its guards (``state`` ''); :class:`OperatingStateError` for an unknown system or state. Applied
        at the next :meth:`update`."""
        problem = self._unknown_state(system, state)
        if problem:
            raise OperatingStateError(problem)
        key = (Precedence.OPERATOR, system)
        self._conditions.pop(key, None)
        if state:
            self._conditions[key] = Condition(Precedence.OPERATOR, "operator", system, state, t,
                                              f"operator request: keep {state}", {}, len(self._conditions))

    def move_obstacle(self, name: str, position: Iterable[float]) -> None:
        """A new position (m, world frame, 3 values) of the scenario's obstacle ``name``, e.g. from
        perception; its guard reads it from the next tick. A chain o already added keeps its base."""
        if name not in self.obstacle_positions:
            raise OperatingStateError(f"unknown obstacle {name!r} (obstacles: {sorted(self.obstacle_positions)})")
        point = np.asarray(list(position), dtype=float)
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise OperatingStateError(f"obstacle {name!r}: position must be 3 finite numbers (m), got {point.tolist()}")
        self.obstacle_positions[name] = point

    def add_chain(self, change: ChainChange) -> None:
        """Request a reconfiguration (add a sub-chain); applied at the next tick boundary."""
        if change.action != "add":
            raise OperatingStateError(f"add_chain needs action 'add', got {change.action!r}")
        if change.chain in self._added_chains or any(c.name == change.chain for c in self._scenario.chains):
            raise OperatingStateError(f"a chain named {change.chain!r} already exists")
        clash = set(change.variables) & (set(self._variables) | {v for c in self._added_chains.values()
                                                                 for v in c.variables})
        if clash or not set(change.primary) <= set(change.variables):
            raise OperatingStateError(f"chain {change.chain!r}: variables {sorted(clash)} already exist, or "
                                      f"primary {list(change.primary)} not among {list(change.variables)}")
        self._pending_chains.append(change)

    def remove_chain(self, chain: str, reason: str) -> None:
        """Request the removal of a chain added by :meth:`add_chain`; applied at the next tick boundary."""
        if chain not in self._added_chains and not any(c.chain == chain for c in self._pending_chains):
            raise OperatingStateError(f"chain {chain!r} was not added at run time (only those can be removed)")
        self._pending_chains.append(ChainChange("remove", chain, reason))

    # ------------------------------------------------------------------ the tick

    def update(self, t: float, signals: Mapping[str, float], rates: Mapping[str, float] | None = None) -> ModelUpdate:
        """Evaluate faults and guards at tick ``t`` (s) from ``signals`` (name → value) and compose the model.

        ``signals`` holds at least :meth:`signals_needed` (every variable position
        is the simplest); ``rates`` their rates of change (per s; absent ones
        count as 0), read only with ``anticipate``. Returns the
        :class:`ModelUpdate` now in force.
        """
        missing = [name for name in self.signals_needed() if name not in signals]
        if missing:
            raise OperatingStateError(f"signals missing at t = {t} s: {missing}")
        rates = rates or {}
        current: dict[str, TrajectorySample] = {}
        entered: list[tuple[str, TrajectoryGenerator]] = []  # handovers built from the state now
        crossings: list[str] = []
        for _, fault in [item for item in self._scheduled if item[1].at <= t + 1e-9]:
            self._reported.append((fault.at, fault.lock, float(signals[fault.lock]), fault.system, fault.state))
        self._scheduled = [item for item in self._scheduled if item[1].at > t + 1e-9]
        for when, variable, position, system, state in self._reported:
            key = (Precedence.FAULT, variable)
            if key not in self._conditions:
                self._conditions[key] = Condition(
                    Precedence.FAULT, f"lock_{variable}", system, state, t,
                    f"joint {variable} locked at {position:.4f} (fault at {when:.2f} s)",
                    {variable: Const(position, t, max(self._end_time, t + 1e-9))}, len(self._conditions))
                current[variable] = TrajectorySample(position, 0.0)
        self._reported.clear()
        for guard in self._guards:
            value = float(signals[guard.signal])
            tested = value if guard.active else self._anticipated(guard, value, signals, rates)
            active = guard.hysteresis.next(guard.active, tested)
            key = (guard.kind, guard.name)
            if active and not guard.active:
                held = {}
                if guard.ramp is not None:
                    variable, target, duration = guard.ramp
                    held[variable] = self._ramp(guard, t, TrajectorySample(float(signals[variable]),
                                                                 float(rates.get(variable, 0.0))))
                    entered += [(variable, held[variable])] if self.anticipate else []
                    crossings += self._plan_crossings(guard, variable, held[variable], t, duration)
                if guard.obstacle is not None:
                    held.update(self._add_obstacle_chain(guard.obstacle, t, value, _guard_reason(guard, value)))
                self._conditions[key] = Condition(guard.kind, guard.name, guard.system, guard.state, t,
                                                  _guard_reason(guard, value), held, guard.order)
            elif guard.active and not active:
                del self._conditions[key]
                if guard.obstacle is not None:
                    self._pending_chains.append(ChainChange("remove", guard.obstacle.chain_name,
                                                            f"{guard.name}: {guard.signal} = {value:.4f} clear"))
            guard.active = active
        self._apply_joins(t)
        chain_changes = tuple(self._pending_chains)
        for change in chain_changes:
            if change.action == "add":
                self._added_chains[change.chain] = change
            else:
                self._added_chains.pop(change.chain, None)
        self._pending_chains.clear()
        return self._publish(t, current, chain_changes, tuple(entered), tuple(crossings))

    def _stop_limit(self, guard: _Guard, variable: str) -> float | None:
        """The protected value the stop of ``variable`` must keep clear of: the guard's own, when it
        protects that variable."""
        return guard.protect.limit if guard.protect is not None and guard.protect.signal == variable else None

    def _anticipated(self, guard: _Guard, value: float, signals: Mapping[str, float],
                     rates: Mapping[str, float]) -> float:
        """The value an inactive guard tests: with ``anticipate`` and a ramp, the signal predicted at the
        end of the handover's stop (:func:`~uvms_mission.handover.anticipated_value`) when the signal
        moves towards the entry threshold; else the signal itself."""
        if not self.anticipate or guard.ramp is None:
            return value
        variable, _, duration = guard.ramp
        state = TrajectorySample(float(signals[variable]), float(rates.get(variable, 0.0)))
        stop = safe_stop_duration(state, guard.max_acceleration, 0.5 * duration, self._stop_limit(guard, variable))
        predicted = anticipated_value(value, float(rates.get(guard.signal, 0.0)), stop)
        return min(value, predicted) if guard.hysteresis.enter_below else max(value, predicted)

    def _ramp(self, guard: _Guard, t: float, state: TrajectorySample) -> TrajectoryGenerator:
        """The generator of an event's ramped variable entered at ``t`` (s) from ``state``: a stop, then
        the ramp (``anticipate``), or the thesis's rest-to-rest ramp from the current position."""
        variable, target, duration = guard.ramp  # type: ignore[misc]
        if not self.anticipate:
            return LinearPoly([t, t + duration], [state.position, target])
        return stop_then_ramp(state, t, target, duration, guard.max_acceleration, self._stop_limit(guard, variable))

    def _plan_crossings(self, guard: _Guard, variable: str, plan: TrajectoryGenerator, t: float,
                        duration: float) -> list[str]:
        """The hard check of a new ramp: sampled every :data:`PLAN_CHECK_STEP` s over ``[t, t + duration]``,
        does it reach any protected value of ``variable``? One line per value it reaches."""
        times = t + np.arange(0.0, duration + PLAN_CHECK_STEP, PLAN_CHECK_STEP)
        positions = plan.sample(times)[0]
        out = []
        for value in self.protected:
            if value.signal == variable:
                worst = float(positions.min() if value.safe_above else positions.max())
                if value.crossed(worst):
                    out.append(f"{guard.name}: the planned {variable} reaches {worst:.6g}; "
                               + value.describe(worst))
        return out

    def _apply_joins(self, t: float) -> None:
        """Systems joining (grasp chain added and held where it closes, Eqs. 4.22–4.23) or leaving at ``t``."""
        for i, join in enumerate(self._scenario.spec.joins):
            key = (Precedence.EVENT, f"join_{join.grasp.name}")
            if join.at <= t + 1e-9 and (i, "join") not in self._joins_done:
                self._joins_done.add((i, "join"))
                reason = f"{join.system} joins: grasp {join.grasp.name} from {join.grasp.base} to {join.grasp.end}"
                grasp = tuple(join.grasp.variables)
                self._pending_chains.append(ChainChange("add", join.grasp.name, reason, kind="grasp",
                                                        base=join.grasp.base, end=join.grasp.end,
                                                        variables=grasp, primary=grasp))
                self._conditions[key] = Condition(Precedence.EVENT, key[1], join.system, join.state, t, reason,
                                                  {}, len(self._guards) + i)
            if join.leave_at is not None and join.leave_at <= t + 1e-9 and (i, "leave") not in self._joins_done:
                self._joins_done.add((i, "leave"))
                self._conditions.pop(key, None)
                self._pending_chains.append(ChainChange("remove", join.grasp.name,
                                                        f"{join.system} leaves: grasp {join.grasp.name} released"))

    def _add_obstacle_chain(self, obstacle: ObstacleSpec, t: float, distance: float,
                            reason: str) -> dict[str, TrajectoryGenerator]:
        """Request obstacle chain o (Eqs. 4.13–4.15, 4.21) from the point to the link; its distance ρ
        becomes primary, ramping from ``distance`` (m) past ``clear_distance`` over ``clearing_time`` s."""
        order = self._scenario.order
        variables = obstacle.chain_variables(order)
        rho = next(v for v in variables if v.endswith("_rho"))
        mount = np.eye(4)
        mount[:3, 3] = self.obstacle_positions[obstacle.name]
        self._pending_chains.append(ChainChange("add", obstacle.chain_name, reason, kind="obstacle", base=WORLD,
                                                end=obstacle.link, mount=mount, variables=variables, primary=(rho,)))
        return {rho: LinearPoly([t, t + obstacle.clearing_time], [distance, obstacle.clearing_target])}

    # ------------------------------------------------------------------ composition

    def _dominant(self, system: str, below: Precedence | None = None) -> Condition | None:
        """The condition deciding ``system``'s state (of the kinds stronger than ``below``, if given)."""
        mine = [c for c in self._conditions.values() if c.system == system and (below is None or c.kind < below)]
        return min(mine, key=lambda c: (c.kind, c.since, c.order), default=None)

    def _compose(self) -> tuple[tuple[str, ...], dict[str, float], dict[str, Condition]]:
        """Primary variables, weights and the holder of every held variable (see the module doc)."""
        spec = self._scenario.spec
        states = {name: s.state for name, s in self._states.items()}
        chosen = set(spec.primary)
        weights: dict[str, float] = {}
        for system, state in states.items():
            chosen.update(spec.systems[system].states[state].primary)
            weights.update(spec.systems[system].states[state].weights)
        holder: dict[str, Condition] = {}
        for condition in sorted(self._conditions.values(), key=lambda c: (c.kind, c.since, c.order), reverse=True):
            holder.update({v: condition for v in condition.held})  # stronger conditions written last
        chosen.update(holder)
        for change in self._added_chains.values():
            chosen.update(change.primary)
        order = self._variables + [v for c in self._added_chains.values() for v in c.variables]
        primary = tuple(v for v in order if v in chosen)
        return primary, {v: w for v, w in weights.items() if v not in chosen}, holder

    def _publish(self, t: float, current: dict[str, TrajectorySample], chain_changes: tuple[ChainChange, ...],
                 entered: tuple[tuple[str, TrajectoryGenerator], ...] = (),
                 planned_crossings: tuple[str, ...] = ()) -> ModelUpdate:
        switched = []
        for system, previous in self._states.items():
            dominant = self._dominant(system)
            state = self._scenario.spec.systems[system].initial_state if dominant is None else dominant.state
            reason = "no condition holds" if dominant is None else dominant.reason
            conditions = tuple(c.name for c in sorted(self._conditions.values(), key=lambda c: (c.kind, c.since))
                               if c.system == system)
            if state != previous.state:
                switched.append(system)
                self._states[system] = SystemState(system, state, reason, t, conditions)
            elif conditions != previous.conditions:
                self._states[system] = replace(previous, reason=reason, conditions=conditions)
        before, before_holder = self._primary, self._holder
        old_weights = self._weights
        self._primary, self._weights, self._holder = self._compose()
        became_primary = tuple(v for v in self._primary if v not in before)
        became_secondary = tuple(v for v in before if v not in self._primary)
        generators = {v: c.held[v] for v, c in self._holder.items()
                      if v in became_primary or before_holder.get(v) is not c}
        changed = bool(switched or became_primary or became_secondary or generators or chain_changes
                       or old_weights != self._weights
                       or any(s.conditions != self._last.states[n].conditions for n, s in self._states.items()))
        if changed:
            self._revision += 1
        self._last = ModelUpdate(t, self._revision, changed, dict(self._states), self._primary, dict(self._weights),
                                 became_primary, became_secondary, generators,
                                 {v: s for v, s in current.items() if v in generators},
                                 tuple(v for v, g in entered if generators.get(v) is g), chain_changes,
                                 tuple(switched), planned_crossings)
        return self._last
