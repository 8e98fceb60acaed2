"""The mission's side of a run, without ROS: operating states, model changes, active chain, q_d samples.

:class:`MissionSupervisor` is thesis Algorithm 5's ``mission.verifyState()``
(§6.3) and what follows from it, at tick boundaries only:

1. the guard signals (variable positions, obstacle distances, manipulability
   and limit measures, :meth:`MissionSupervisor.signals`) go to the
   :class:`~uvms_mission.operating_states.OperatingStateMachine`;
2. a change of model (repartitioning, reconfiguration, §4.3) is applied to the
   mission's scene, the task (:class:`~uvms_mission.task.Task`) follows the
   new primaries from their current position and velocity, and the weights of
   Eq. 6.1 change at once (``abrupt``, the thesis) or blend in
   (``smooth``, :class:`~uvms_core.guidance_core.WeightBlend`); with
   ``smooth`` the guards are anticipated by the handover's stop
   (:mod:`uvms_mission.handover`), whose rates are the measured velocities
   (variables) or the backward differences of the signals (measures);
   the protected values the measured state crosses are left in
   :attr:`MissionSupervisor.measured_crossings`;
3. :meth:`MissionSupervisor.active_chain` and :meth:`MissionSupervisor.samples`
   give what the mission node publishes: the latched active chain of the
   revision in force and the task-reference samples tagged with it.

The library-only run (:class:`uvms_mission.mission_run.MissionStepper`) and
the mission node both drive this class, so the two decide the same model at
the same ticks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Iterable, Mapping, Sequence

import numpy as np

from uvms_core.chain_config import WeightBlend
from uvms_core.errors import UvmsError
from uvms_core.kinematics.scene import ROOT
from uvms_core.kinematics.screws import wrap_angle
from uvms_core.lockstep import new_sample_stamps, seconds, stage_stamps, tick_count
from uvms_core.messages import STATE_CODES
from uvms_core.poses import PoseData
from uvms_core.protected import OBSTACLE_SIGNAL_PREFIX, ProtectedValue, SignalError, SignalEvaluator
from uvms_core.reconfiguration import (
    ReconfigurationError,
    RuntimeChain,
    add_runtime_chain,
    mount_poses,
    remove_runtime_chain,
)
from uvms_core.robot_description import frame_pose
from uvms_core.scenario import MEASURES, WORLD, Scenario, ScenarioError
from uvms_core.scene_builder import BuiltScene, build_scene
from uvms_core.scene_geometry import task_chain
from uvms_mission.operating_states import ChainChange, ModelUpdate, OperatingStateMachine
from uvms_mission.servo import ServoError, ServoLimits, TwistServo, twist_rates
from uvms_mission.task import SwitchingMode, Task, TickTable
from uvms_mission.task_goal import GoalTracker, TaskGoal, check_goal, goal_generators
from uvms_mission.trajectories import TrajectorySample

STIFF_WEIGHT = 1.0e4
"""Weight (Eq. 6.1) standing for "was primary" at the start of a smooth weight blend."""

DEFAULT_TRANSITION_TIME = 0.5
"""Duration (s) of the task's handoff into every new generator with smooth switching."""

DEFAULT_WEIGHT_BLEND_TIME = 0.2
"""Duration (s) of the smooth blend of pseudo-inverse weights after a switch."""



@dataclass(frozen=True)
class ActiveChainData:
    """The fields of ``uvms_msgs/ActiveChain`` for one partition (columns = scenario variables)."""

    revision: int
    scenario_name: str
    scenario_file: str
    screw_system_dimension: int
    variable_names: list[str]
    subchain_of_variable: list[str]
    subchain_names: list[str]
    active_subchains: list[str]
    circuit_count: int
    circuit_matrix: list[int]      # B, row-major l × F
    primary_mask: list[bool]
    weights: list[float]
    clik_gains: list[float]
    initial_weights: list[float]   # smooth switching: weights at the blend start (empty: no blend)
    weight_blend_start: float      # s
    weight_blend_duration: float   # s, 0: the weights apply at once
    added_chain_names: list[str]   # run-time chains (reconfiguration), in the order they were added
    added_chain_kinds: list[str]
    added_chain_bases: list[str]
    added_chain_ends: list[str]    # '' for an open chain
    added_chain_mounts: list[PoseData]  # one per chain: its base offset (m, unit quaternion)


@dataclass(frozen=True)
class TaskSample:
    """q_d and q̇_d of the primary variables at one stamp (ns), for one chain revision."""

    stamp_ns: int
    revision: int
    names: list[str]
    positions: list[float]
    velocities: list[float]


def state_code(file: str, system: str, state: str) -> int:
    """The message constant of a scenario state name; :class:`ScenarioError` for a name without one."""
    try:
        return STATE_CODES[state]
    except KeyError:
        raise ScenarioError(file, ("systems", system, "states", state),
                            f"state {state!r} has no operating-state constant (known: {sorted(STATE_CODES)})") from None


class MissionError(UvmsError, RuntimeError):
    """The mission cannot go on: bad option, or a model change the kinematics refuses."""


class MissionSupervisor:
    """Operating states, model changes, task and weights of one scenario, decided tick by tick.

    Args:
        scenario: a validated scenario.
        switching: ``smooth`` (handoffs and weight blends) or ``abrupt`` (the thesis).
        transition_time: handoff duration (s) of the task's new generators (smooth).
        weight_blend_time: duration (s) of the weight blend after a switch (smooth).
        built: the scene to supervise (default: built from ``scenario``); the
            library run shares it with its integrator, the mission node keeps
            its own and sets the measured joints with :meth:`observe`.
        step: Δt (s) of the tick grid the task is tabulated on (:attr:`table`);
            default the scenario's ``time.step``.
        servo_limits: timeout and rate limits of the twist servo (:mod:`uvms_mission.servo`).
    """

    def __init__(self, scenario: Scenario, switching: SwitchingMode = "smooth",
                 transition_time: float = DEFAULT_TRANSITION_TIME,
                 weight_blend_time: float = DEFAULT_WEIGHT_BLEND_TIME, built: BuiltScene | None = None,
                 step: float | None = None, servo_limits: ServoLimits | None = None) -> None:
        if switching not in ("smooth", "abrupt"):
            raise MissionError(f"switching must be 'smooth' or 'abrupt', got {switching!r}")
        if not (math.isfinite(weight_blend_time) and weight_blend_time > 0.0):
            raise MissionError(f"weight_blend_time must be a positive number of seconds, got {weight_blend_time!r}")
        self.scenario = scenario
        self.switching = switching
        self.weight_blend_time = weight_blend_time
        self.built = build_scene(scenario) if built is None else built
        self.scene = self.built.scene
        self.machine = OperatingStateMachine(scenario, anticipate=switching == "smooth")
        self.evaluator = SignalEvaluator(scenario, self.scene, self.built.scene_name)  # guard signals on the scene
        self._previous_signals: tuple[float, dict[str, float]] | None = None  # (t, signals) of the last tick
        # Protected values the measured state crossed at the last tick, with the signal's value.
        self.measured_crossings: list[tuple[ProtectedValue, float]] = []
        for system, state in scenario.initial_states().items():
            state_code(scenario.file, system, state)
        self.update: ModelUpdate = self.machine.current
        self._revision_offset = 0  # join_at: revisions above a predecessor's
        self.task = Task(scenario.spec, self.built.positions(), self.update.primary, switching=switching,
                         transition_time=transition_time)
        self.weights = self._full_weights(self.update.weights)
        self.blend: WeightBlend | None = None
        self.monitors: list[str] = []  # run-time closing chains with no primary variable (e.g. chain o)
        self.added: dict[str, RuntimeChain] = {}  # run-time chains in the order they were added
        self._measures = [n for n in self.machine.signals_needed() if n.partition(":")[0] in MEASURES]
        self.step = scenario.spec.time.step if step is None else float(step)
        self.servo = TwistServo(servo_limits or ServoLimits(), self.step)
        self._last_tick = tick_count(scenario.spec.time.duration, self.step) + 1  # RK4's last stage
        self._tabulate(0.0)

    # ------------------------------------------------------------------ state

    @property
    def variables(self) -> list[str]:
        """Scenario names of the scene's variables in column order (grows/shrinks with chain changes)."""
        return self.built.variables

    @property
    def primary(self) -> tuple[str, ...]:
        """Primary variables of the model in force (column order)."""
        return self.update.primary

    @property
    def revision(self) -> int:
        """Revision of the active chain in force: 1 for the initial model, + 1 at every change
        (the state machine's revision + 1; 0 is no chain at all), above every revision of a
        predecessor after :meth:`join_at`."""
        return self.update.revision + 1 + self._revision_offset

    def join_at(self, k: int, measured: Mapping[str, TrajectorySample]) -> None:
        """Join a run in progress at tick ``k``, whose measured variables are in ``measured`` (scenario names).

        A mission restarted mid-run cannot read the model its predecessor was in
        (a latched sample dies with its writer), so it starts again from the
        scenario's initial states. Its task is entered again at ``t_k`` from the
        measured state (:meth:`Task.rejoin`): a vehicle its predecessor left
        stationary elsewhere than where the scenario started it is held where it
        is, not sent back. Its first revision is ``k + 3``: the state machine
        changes the model at most once per tick boundary, so a predecessor that
        ran ticks 0..k reached at most revision ``k + 2``, and guidance sees a
        new revision, never an old number with a new meaning.
        """
        if self.update.revision:
            raise MissionError(f"join_at({k}) after {self.update.revision} model changes: only a fresh mission joins")
        self._revision_offset = k + 2
        t = k * self.step
        self.task.rejoin(t, measured)
        self._tabulate(t)

    def _full_weights(self, weights: Mapping[str, float]) -> dict[str, float]:
        """Weights of every scenario variable (default 1; run-time chains keep the solver's default)."""
        return {v: float(weights.get(v, 1.0)) for v in self.scenario.variables()}

    def _tabulate(self, t: float, ticks: int | None = None) -> None:
        """After a model change at ``t`` (s): tabulate the task from ``t`` on (the next ``ticks`` ticks
        only, given: the table evaluates the generators beyond) and index the columns :meth:`observe`
        writes (the scene's columns change with its chains)."""
        first = int(round(t / self.step))
        last = self._last_tick if ticks is None else min(self._last_tick, first + ticks)
        self.table = TickTable(self.task, self.step, first, last)
        columns = {v: k for k, v in enumerate(self.variables)}
        virtual = {v for c in self.scenario.chains if c.virtual for v in c.spec.variables}
        virtual.update(v for chain in self.added.values() for v in chain.variables)
        rows = [k for k, v in enumerate(self.table.names) if v in virtual]
        self._imposed_rows = np.array(rows, dtype=int)
        self._imposed_columns = np.array([columns[self.table.names[k]] for k in rows], dtype=int)
        self._columns = columns
        self._measured: tuple[tuple[str, ...], np.ndarray] | None = None

    def _measured_columns(self, names: Sequence[str]) -> np.ndarray:
        """Scene columns of measured variable ``names`` (checked once per name list and model)."""
        key = tuple(names)
        if self._measured is None or self._measured[0] != key:
            unknown = [n for n in key if n not in self._columns]
            if unknown:
                raise MissionError(f"measured variables {unknown} are not variables of the scenario")
            self._measured = key, np.array([self._columns[n] for n in key], dtype=int)
        return self._measured[1]

    def observe(self, names: Sequence[str], positions: Sequence[float], t: float) -> None:
        """Set the mission's scene to the measured variables (scenario names, e.g. ``q_a(t_k)``) at ``t`` (s).

        Virtual variables are not measured: the primary ones are where the task
        imposes them, ``q_d(t)``, so that a chain added now (a grasp, chain o)
        closes on the scene as guidance integrates it.
        """
        self.scene.set_position_values(self._measured_columns(names), np.asarray(positions, float))
        imposed, _ = self.table.at(t)
        self.scene.set_position_values(self._imposed_columns, imposed[self._imposed_rows])

    def weights_at(self, t: float) -> dict[str, float]:
        """Pseudo-inverse weights in force at ``t`` (s): the blend's while it runs, else the target's."""
        if self.blend is not None and not self.blend.done(t):
            return self.blend.at(t)
        return dict(self.weights)

    def signals(self) -> dict[str, float]:
        """Guard signals now: every variable position, ``distance:<obstacle>`` (m) and the
        guarded measures ``<measure>:<of>`` (:mod:`uvms_core.protected`)."""
        values = dict(zip(self.variables, self.scene.positions.tolist()))
        for obstacle in self.scenario.spec.obstacles:
            link = self.scene.link_pose(obstacle.link if obstacle.link != WORLD else ROOT)
            point = self.machine.obstacle_positions[obstacle.name]
            values[OBSTACLE_SIGNAL_PREFIX + obstacle.name] = float(np.linalg.norm(link[:3, 3] - point))
        try:
            values.update({signal: self.evaluator.value(signal) for signal in self._measures})
        except SignalError as error:
            raise MissionError(str(error)) from None
        return values

    def _rates(self, t: float, signals: Mapping[str, float], velocities: Mapping[str, float]) -> dict[str, float]:
        """Rates of the guard signals at ``t`` (per s): a variable's measured velocity; a measure's or a
        distance's backward difference since the last tick (0 at the first)."""
        rates = {v: float(velocities.get(v, 0.0)) for v in self.variables}
        if self._previous_signals is not None and t > self._previous_signals[0]:
            before, dt = self._previous_signals[1], t - self._previous_signals[0]
            rates.update({n: (signals[n] - before[n]) / dt for n in signals if n not in rates and n in before})
        return rates

    def _check_measured(self, signals: Mapping[str, float]) -> None:
        """:attr:`measured_crossings`: the protected values the measured state (``signals``) crossed."""
        self.measured_crossings = [(value, signals[value.signal]) for value in self.machine.protected
                                   if value.crossed(signals[value.signal])]

    # ------------------------------------------------------------------ model changes

    def verify_state(self, t: float, velocities: Mapping[str, float]) -> ModelUpdate:
        """Algorithm 5's ``verifyState`` at tick ``t`` (s): evaluate the guards and apply any change.

        ``velocities`` (scenario names, m/s or rad/s; absent ones count as 0) are
        the current rates the task's new generators start from, and those the
        smooth switching anticipates the guards with. The protected values the
        measured state crossed are left in :attr:`measured_crossings`.
        """
        signals = self.signals()
        self._check_measured(signals)
        update = self.machine.update(t, signals, self._rates(t, signals, velocities))
        self._previous_signals = (t, signals)
        if update.changed:
            self._apply(update, t, velocities)
        self.update = update
        return update

    def hold(self, t: float) -> bool:
        """Operator hold at tick ``t`` (s): every primary stops smoothly from its reference and holds
        (:meth:`Task.hold <uvms_mission.task.Task.hold>`); the guards go on deciding the partition.
        False when the task is held already."""
        changed = self.task.hold(t)
        self.servo.stop()
        if changed:
            self._tabulate(t)
        return changed

    def resume(self, t: float) -> bool:
        """End the operator hold at tick ``t`` (s): the task goes on where the hold stopped it
        (:meth:`Task.resume <uvms_mission.task.Task.resume>`). False when the task is not held."""
        changed = self.task.resume(t)
        if changed:
            self._tabulate(t)
        return changed

    # ------------------------------------------------------------------ goals sent at run time

    def movable_variables(self) -> list[str]:
        """Variables a goal's reach check may solve: those the model in force leaves secondary, and
        each hardware variable of a system that one of its operating states leaves secondary (not in
        the scenario's ``primary``, not locked by a fault in force)."""
        spec = self.scenario.spec
        always = set(spec.primary)
        now = self._previous_signals[0] if self._previous_signals is not None else 0.0
        always.update(fault.lock for fault in spec.faults if fault.at <= now)
        chains = {chain.name: chain.spec.variables for chain in self.scenario.chains}
        freeable: set[str] = set()
        for system in spec.systems.values():
            hardware = [v for name in [system.vehicle, *system.arms] for v in chains.get(name, [])]
            for state in system.states.values():
                freeable.update(v for v in hardware if v not in state.primary)
        primary = set(self.primary)
        return [v for v in self.variables if v not in primary or (v in freeable and v not in always)]

    def start_goal(self, goal: TaskGoal, t: float) -> GoalTracker:
        """Start ``goal`` at tick ``t`` (s): checked again on the model in force (:class:`GoalRejected`),
        then its generators drive its variables from their reference (:meth:`Task.set_goal
        <uvms_mission.task.Task.set_goal>`)."""
        check_goal(replace(goal, start=None), self, t - self.step)
        self.servo.stop()
        reference = self._references(goal.variables, t)
        self.task.set_goal(t, goal_generators(goal, t, reference))
        self._tabulate(t)
        return GoalTracker(goal, t, t + goal.duration)

    def cancel_goal(self, goal: TaskGoal, t: float) -> None:
        """Cancel ``goal`` at tick ``t`` (s): the task holds, the goal's variables where they stop
        (:meth:`Task.cancel <uvms_mission.task.Task.cancel>`)."""
        self.task.cancel(t, goal.variables)
        self._tabulate(t)

    def servo_command(self, now: float, stamp: float | None, frame: str, linear: Sequence[float],
                      angular: Sequence[float]) -> None:
        """A twist of the task chain's end frame (m/s at its origin, rad/s; its axes those of ``frame``, a
        frame of :func:`~uvms_core.robot_description.frame_pose` where it is now) for the servo, at task time
        ``now`` (s), stamped ``stamp`` (None: now); :class:`~uvms_mission.servo.ServoError` with the reason
        when refused (see :mod:`uvms_mission.servo`). Applied from the next :meth:`servo_tick`."""
        if not all(math.isfinite(x) for x in [*linear, *angular, *([stamp] if stamp is not None else [])]):
            raise ServoError("the twist and its stamp must be finite numbers")
        placed = frame_pose(self.built, frame)
        if placed is None:
            raise ServoError(f"frame_id {frame!r} is not world or a link of the robot description "
                             "(<chain>_base, <chain>_link_<k>)")
        linear, angular = placed[:3, :3] @ np.asarray(linear, float), placed[:3, :3] @ np.asarray(angular, float)
        if self.task.held_since is not None:
            raise ServoError("the task is held (uvms/resume first)")
        chain = task_chain(self.built)
        if chain is None:
            raise ServoError("the scenario has no task chain to servo")
        names = next(c.spec.variables for c in self.scenario.chains if c.name == chain)
        rates = twist_rates(self.scene, chain, linear, angular, self.scene.system.rows)
        primary = set(self.primary)
        moved = [v for v, r in zip(names, rates) if v not in primary and abs(r) > 1e-12]
        if moved:
            raise ServoError(f"the twist moves {moved}, which the task does not impose now")
        self.servo.command(now, stamp, {v: float(r) for v, r in zip(names, rates) if v in primary})

    def servo_tick(self, t: float) -> bool:
        """Tick ``t`` (s) of an active servo: its variables follow the shaped rates (:class:`Task.set_servo
        <uvms_mission.task.Task.set_servo>`), tabulated over the next step only; True when the task changed."""
        if not self.servo.active:
            return False
        reference = self._references(self.servo.target, t)
        generators = self.servo.generators(t, reference, self.scenario.spec.time.duration)
        self.task.set_servo(generators)
        self._tabulate(t, ticks=2 if generators else None)
        return True

    def _references(self, names: Iterable[str], t: float) -> dict[str, TrajectorySample]:
        """(q_d, q̇_d) of primary ``names`` at ``t`` (s), from one evaluation of the task table."""
        positions, velocities = self.table.at(t)
        row = {v: k for k, v in enumerate(self.table.names)}
        return {v: TrajectorySample(float(positions[row[v]]), float(velocities[row[v]])) for v in names}

    def task_errors(self, names: Sequence[str], t: float) -> np.ndarray:
        """``e = q_d(t) − q_a`` of primary ``names`` (m or rad, angles wrapped) on the scene set by
        :meth:`observe`: a hardware variable's measured value, a virtual one's closure coordinate
        (its chain's actual pose, thesis Eq. 7.3)."""
        reference = self._references(names, t)
        desired = np.array([reference[v].position for v in names])
        actual = np.empty(len(names))
        positions = self.scene.positions   # a copy, once
        closed: dict[str, np.ndarray] = {}
        for k, name in enumerate(names):
            chain = self.built.scene_name[name].partition(".")[0]
            column = self._columns[name]
            if self.scene.chain(chain).role.virtual and chain in self.scene.closing_chains:
                if chain not in closed:
                    closed[chain] = self.scene.closure_coordinates(chain)
                start = self.scene.chain_slice(chain).start or 0
                actual[k] = closed[chain][column - start]
            else:
                actual[k] = positions[column]
        errors = desired - actual
        revolute = self.scene.revolute_mask[[self._columns[n] for n in names]]
        errors[revolute] = wrap_angle(errors[revolute])
        return errors

    def _apply_chain_change(self, change: ChainChange) -> None:
        """Add or remove a run-time virtual chain (reconfiguration: new D, B and N, §4.3)."""
        try:
            if change.action == "remove":
                remove_runtime_chain(self.scene, self.built.scene_name, change.chain)
                self.monitors = [name for name in self.monitors if name != change.chain]
                del self.added[change.chain]
                return
            chain = RuntimeChain.with_mount(change.chain, change.kind, change.base, change.end, change.mount,
                                            change.variables)
            add_runtime_chain(self.scene, self.built.scene_name, chain)
        except ReconfigurationError as error:
            raise MissionError(str(error)) from None
        self.added[chain.name] = chain
        if chain.end is not None and not change.primary:
            self.monitors.append(chain.name)

    def _apply(self, update: ModelUpdate, t: float, velocities: Mapping[str, float]) -> None:
        """Apply a model update at tick boundary ``t`` (s): chains, generators, weights."""
        was_secondary = set(self.variables) - set(self.update.primary)
        for change in update.chain_changes:
            self._apply_chain_change(change)
        current = {v: TrajectorySample(self.scene.positions[k], float(velocities.get(v, 0.0)))
                   for k, v in enumerate(self.variables)}
        current.update(update.current)
        self.task.set_primary(update.primary, t, current, update.generators, update.entered)
        self._tabulate(t)
        target = self._full_weights(update.weights)
        if self.switching == "smooth":
            now = self.weights_at(t)
            start = {v: (now[v] if v in was_secondary else STIFF_WEIGHT) for v in target}
            self.blend = WeightBlend(t, self.weight_blend_time, start, target)
        self.weights = target

    # ------------------------------------------------------------------ what the mission publishes

    def active_chain(self) -> ActiveChainData:
        """The latched active chain of the model in force (with its weight blend, if any)."""
        scene = self.scene
        chain_of = {v: c.name for c in self.scenario.chains for v in c.spec.variables}
        gains = self.scenario.spec.clik_gains
        primary = set(self.primary)
        blend = self.blend
        return ActiveChainData(
            revision=self.revision,
            scenario_name=self.scenario.spec.name,
            scenario_file=self.scenario.file,
            screw_system_dimension=self.scenario.order,
            variable_names=list(self.variables),
            subchain_of_variable=[chain_of.get(v, self.built.scene_name[v].split(".")[0]) for v in self.variables],
            subchain_names=[c.name for c in self.scenario.chains],
            active_subchains=list(scene.chain_names),
            circuit_count=scene.n_circuits,
            circuit_matrix=[int(b) for b in np.asarray(scene.circuit_matrix).ravel()],
            primary_mask=[v in primary for v in self.variables],
            weights=[float(self.weights.get(v, 1.0)) for v in self.variables],
            clik_gains=[float(gains.get(v, 0.0)) if v in primary else 0.0 for v in self.variables],
            initial_weights=[float(blend.initial.get(v, 1.0)) for v in self.variables] if blend else [],
            weight_blend_start=blend.start if blend else 0.0,
            weight_blend_duration=blend.duration if blend else 0.0,
            added_chain_names=list(self.added),
            added_chain_kinds=[c.kind for c in self.added.values()],
            added_chain_bases=[c.base for c in self.added.values()],
            added_chain_ends=[c.end or "" for c in self.added.values()],
            added_chain_mounts=mount_poses(list(self.added.values())),
        )

    def samples(self, stamps: Sequence[int]) -> list[TaskSample]:
        """q_d, q̇_d of the primaries at each stamp (ns), tagged with the revision in force."""
        out = []
        for stamp in stamps:
            positions, velocities = self.table.at(seconds(stamp))
            out.append(TaskSample(stamp, self.revision, list(self.table.names), positions.tolist(),
                                  velocities.tolist()))
        return out


def tick_sample_stamps(k: int, step_ns: int, method: str, resend: bool) -> list[int]:
    """Stamps the mission sends on ``q_a(t_k)``: with ``resend`` (a change of model at ``t_k``, whose
    new primaries need ``t_k`` too, or a tick k − 1 never seen) every stage of step k, else those not
    sent yet (:func:`new_sample_stamps`)."""
    return stage_stamps(k, step_ns, method) if resend else new_sample_stamps(k, step_ns, method)
