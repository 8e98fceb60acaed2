"""Library-only mission run: thesis Algorithm 5 (``Intervention.execute``, §6.3) without DDS.

Per tick ``t_k = k Δt`` (:class:`MissionStepper.tick`), the same library calls
the mission and guidance nodes make, with a plant that follows the reference
exactly (Algorithm 3: ``a = system.execute(t, qr)``):

1. ``mission.verifyState()`` -- :meth:`MissionSupervisor.observe
   <uvms_mission.mission_core.MissionSupervisor.observe>` of the hardware
   joints ``q_a(t_k)`` and :meth:`~uvms_mission.mission_core.MissionSupervisor.verify_state`:
   the operating-state machine on the guard signals and, if the model changed
   at this tick boundary, the chain changes (reconfiguration, §4.3), the task's
   new primaries (:meth:`Task.set_primary`) from their current position and
   velocity and the weights of Eq. 6.1;
2. a new model's active chain configures guidance
   (:meth:`GuidanceCore.configure <uvms_core.guidance_core.GuidanceCore.configure>`:
   repartition, weights, run-time chains);
3. ``guidance.execute`` -- :meth:`GuidanceCore.step
   <uvms_core.guidance_core.GuidanceCore.step>`: one CLIK step t_k → t_k + Δt
   (Eqs. 7.2–7.3; Euler with the secant q̇_d, or RK4), the primaries at the
   task reference the mission tabulates; the step's positions are the plant's
   ``q_a(t_{k+1})``.

Switching, beyond the thesis's §3.3 limitation:

* ``abrupt`` -- the thesis: new generators start at the current position
  with their own velocity and the new weights apply at once, so joint
  velocities jump (thesis Figs. 45–51, 65–69);
* ``smooth`` -- an event's ramped variable is stopped and then ramped
  (:func:`~uvms_mission.handover.stop_then_ramp`), the state entered early
  enough that the stop ends by the entry threshold; a variable that becomes
  primary with a hold stops within 0.1 s
  (:func:`~uvms_mission.handover.stop_and_hold`); other new generators are
  entered through a quintic handoff from the current position and velocity;
  the pseudo-inverse weights of the variables that change role are blended
  geometrically (a variable that was primary starts as if infinitely stiff,
  weight :data:`~uvms_mission.mission_core.STIFF_WEIGHT`).

Every tick also checks the values the scenario protects
(:mod:`uvms_core.protected`) on the state at ``t_k`` and on the positions
planned for ``t_{k+1}``, as the mission and guidance nodes do; a crossing is
in :attr:`TickResult.crossings`.

The stepper is deterministic (no clocks, no randomness) and is the per-tick
reference the DDS runs are compared against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from uvms_core.guidance_core import ChainConfig, GuidanceCore, GuidanceInputError
from uvms_core.kinematics import ClikIntegrator, DaviesSolver, Scene
from uvms_core.kinematics.solver import SolveResult
from uvms_core.scenario import Scenario
from uvms_core.scene_builder import build_scene
from uvms_mission.mission_core import (
    DEFAULT_TRANSITION_TIME,
    DEFAULT_WEIGHT_BLEND_TIME,
    MissionError,
    MissionSupervisor,
)
from uvms_mission.operating_states import ModelUpdate
from uvms_mission.task import SwitchingMode


@dataclass(frozen=True)
class TickResult:
    """One tick: the model in force, the solve at the tick start and the task error then.

    ``task_error_m`` / ``task_error_rad``: max |e_d| over the translational /
    rotational primary task variables (virtual chains of the scenario's
    ``primary``); ``residual``: ‖N q̇‖ of the Davies solve (closure law 3.26);
    ``crossings``: one line per protected value reached this tick, by a new
    ramp, by the state at ``t`` or by the positions planned for ``t + Δt``
    (:mod:`uvms_core.protected`).
    """

    t: float
    update: ModelUpdate
    solve: SolveResult
    task_error_m: float
    task_error_rad: float
    residual: float
    crossings: tuple[str, ...] = ()


class MissionStepper:
    """A :class:`MissionSupervisor` and a :class:`~uvms_core.guidance_core.GuidanceCore`, advanced tick by tick.

    :meth:`tick` is one guidance period; :meth:`positions` and
    :meth:`velocities` are the state to publish. A plant-reported joint lock
    goes to ``stepper.machine.report_fault`` and a chain change to
    ``stepper.machine.add_chain`` / ``remove_chain`` before the next tick;
    both take effect at that tick's boundary.

    Args:
        scenario: a validated scenario.
        switching: ``smooth`` (handoffs and weight blends) or ``abrupt`` (the thesis).
        step: Δt (s); default the scenario's ``time.step``.
        integrator: ``euler`` or ``rk4``; default the scenario's.
        transition_time: handoff duration (s) of the task's new generators (smooth).
        weight_blend_time: duration (s) of the weight blend after a switch (smooth).
    """

    def __init__(self, scenario: Scenario, switching: SwitchingMode = "smooth", step: float | None = None,
                 integrator: str | None = None, transition_time: float = DEFAULT_TRANSITION_TIME,
                 weight_blend_time: float = DEFAULT_WEIGHT_BLEND_TIME) -> None:
        spec = scenario.spec
        self.scenario = scenario
        self.dt = spec.time.step if step is None else float(step)
        if not (math.isfinite(self.dt) and self.dt > 0.0):
            raise MissionError(f"step must be a positive number of seconds, got {step!r}")
        self.supervisor = MissionSupervisor(scenario, switching, transition_time, weight_blend_time, step=self.dt)
        self.switching = switching
        self.machine = self.supervisor.machine
        self.task = self.supervisor.task
        self.guidance = GuidanceCore.from_built(build_scene(scenario), method=integrator)
        self.scene: Scene = self.guidance.scene
        self._hardware = scenario.hardware_variables()
        virtual = {v for c in scenario.chains if c.virtual for v in c.spec.variables}
        self._task_variables = [v for v in spec.primary if v in virtual]
        self._qdot = np.zeros(self.scene.dof)
        self._configure(0.0)

    # ------------------------------------------------------------------ state

    @property
    def variables(self) -> list[str]:
        """Scenario names of the scene's variables in column order (grows/shrinks with chain changes)."""
        return self.guidance.variables

    @property
    def integrator(self) -> ClikIntegrator:
        """Guidance's CLIK integrator of the partition in force."""
        assert self.guidance.integrator is not None  # configured in __init__
        return self.guidance.integrator

    @property
    def solver(self) -> DaviesSolver:
        """Guidance's Davies solver of the partition in force."""
        return self.integrator.solver

    def positions(self) -> np.ndarray:
        """Positions of :attr:`variables` (m, rad) now."""
        return self.scene.positions.copy()

    def velocities(self) -> np.ndarray:
        """Velocities of :attr:`variables` (m/s, rad/s) of the last tick's solve."""
        return self._qdot.copy()

    def signals(self) -> dict[str, float]:
        """Guard signals now (:meth:`MissionSupervisor.signals`)."""
        return self.supervisor.signals()

    def _configure(self, t: float) -> None:
        """Guidance adopts the supervisor's active chain; index the task-error rows of its partition."""
        try:
            self.guidance.configure(ChainConfig.from_message(self.supervisor.active_chain()))
        except GuidanceInputError as error:  # the new model is not solvable (or a chain does not fit)
            raise MissionError(f"t = {t:.3f} s, revision {self.supervisor.revision}: {error}") from None
        assert self.guidance.config is not None
        position = {v: k for k, v in enumerate(self.guidance.config.primary)}
        column = {v: k for k, v in enumerate(self.variables)}
        revolute = {v: bool(self.scene.revolute_mask[column[v]]) for v in self._task_variables}
        self._error_m = np.array([position[v] for v in self._task_variables if not revolute[v]], dtype=int)
        self._error_rad = np.array([position[v] for v in self._task_variables if revolute[v]], dtype=int)

    # ------------------------------------------------------------------ the tick

    def _resize_rates(self, before: list[str]) -> None:
        """Carry the last velocities over a change of the variable set (new chains start at rest)."""
        index = {v: k for k, v in enumerate(before)}
        self._qdot = np.array([self._qdot[index[v]] if v in index else 0.0 for v in self.variables])

    def tick(self, t: float) -> TickResult:
        """verifyState, apply any change at this boundary, and integrate from ``t`` to ``t + dt`` (s)."""
        before = list(self.variables)
        positions = dict(zip(before, self.scene.positions.tolist()))
        measured = [positions[v] for v in self._hardware]
        self.supervisor.observe(self._hardware, measured, t)
        self.supervisor.servo_tick(t)
        update = self.supervisor.verify_state(t, dict(zip(before, self._qdot.tolist())))
        if update.changed:
            self._configure(t)
            self._resize_rates(before)
        outcome = self.guidance.step(t, self.dt, self._hardware, measured, self.supervisor.table.at)
        if outcome.step is None:
            raise MissionError(f"t = {t:.3f} s, revision {self.supervisor.revision}: guidance held: "
                               f"{outcome.message}")
        solve = outcome.step.solve
        self._qdot = solve.qdot.copy()
        error = np.abs(outcome.step.error)
        crossings = [*(update.planned_crossings if update.changed else ()),
                     *(f"measured {value.describe(now)}" for value, now in self.supervisor.measured_crossings),
                     *(f"planned {guard}" for guard in outcome.crossed)]
        return TickResult(t, update, solve,
                          float(error[self._error_m].max(initial=0.0)),
                          float(error[self._error_rad].max(initial=0.0)),
                          solve.residual, tuple(crossings))


# --------------------------------------------------------------------------- whole runs


@dataclass(frozen=True)
class SwitchRecord:
    """A model change at tick ``t`` (s) and the largest joint-velocity jump across it (m/s or rad/s).

    ``velocity_jump`` = max over vehicle and arm variables of
    |q̇(t_k) − q̇(t_{k−1})|, the solves of the ticks after and before the boundary.
    """

    t: float
    revision: int
    states: Mapping[str, str]
    reasons: Mapping[str, str]
    became_primary: tuple[str, ...]
    became_secondary: tuple[str, ...]
    velocity_jump: float


@dataclass(frozen=True)
class Episode:
    """A system in ``state`` from ``start`` to ``end`` (s); ``end`` is None if it lasts to the end of the run."""

    system: str
    state: str
    start: float
    end: float | None


@dataclass
class MissionHistory:
    """Time history of a library run (scenario variables only; run-time chains are not recorded).

    ``t`` (n+1,) s; ``q`` (n+1, m) positions; ``qdot`` (n, m) the velocity of
    each tick's solve; ``joints`` (m,) marks vehicle and arm variables (not
    virtual chains); ``states[system]`` the state during each tick.
    """

    variables: list[str]
    joints: np.ndarray
    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    states: dict[str, list[str]]
    switches: list[SwitchRecord]
    max_task_error_m: float
    max_task_error_rad: float
    max_residual: float
    switching: str
    revision: int
    initial_states: dict[str, str] = field(default_factory=dict)
    crossings: list[tuple[float, str]] = field(default_factory=list)  # (tick time s, what reached which value)

    def episodes(self, state: str | None = None) -> list[Episode]:
        """Intervals spent outside the initial state (or in ``state``), per system, in time order."""
        out = []
        for system, trace in self.states.items():
            start = None
            for k, name in enumerate([*trace, None]):
                inside = name is not None and (name == state if state else name != self.initial_states[system])
                if inside and start is None:
                    start = k
                elif not inside and start is not None:
                    end = None if name is None else float(self.t[k])
                    out.append(Episode(system, trace[start], float(self.t[start]), end))
                    start = None
        return sorted(out, key=lambda e: (e.start, e.system))

    @property
    def max_velocity_jump(self) -> float:
        """Largest joint-velocity jump across any switch (m/s or rad/s; 0 without switches)."""
        return max((s.velocity_jump for s in self.switches), default=0.0)

    def column(self, variable: str) -> np.ndarray:
        """Positions of one variable over time."""
        return self.q[:, self.variables.index(variable)]


def run_mission(scenario: Scenario, switching: SwitchingMode = "smooth", step: float | None = None,
                integrator: str | None = None, transition_time: float = DEFAULT_TRANSITION_TIME,
                weight_blend_time: float = DEFAULT_WEIGHT_BLEND_TIME) -> MissionHistory:
    """Run ``scenario`` from 0 to its duration (Algorithm 5 without DDS) and return its history.

    Options as :class:`MissionStepper`.
    """
    stepper = MissionStepper(scenario, switching, step, integrator, transition_time, weight_blend_time)
    names = list(stepper.variables)
    steps = int(round(scenario.spec.time.duration / stepper.dt))
    hardware = set(scenario.hardware_variables())
    real = np.array([v in hardware for v in scenario.variables()])
    q = np.empty((steps + 1, len(names)))
    qdot = np.empty((steps, len(names)))
    states: dict[str, list[str]] = {s: [] for s in scenario.spec.systems}
    q[0] = stepper.positions()
    switches: list[SwitchRecord] = []
    crossings: list[tuple[float, str]] = []
    err_m = err_rad = residual = 0.0
    for k in range(steps):
        t = k * stepper.dt
        tick = stepper.tick(t)
        now = dict(zip(stepper.variables, stepper.positions()))
        rates = dict(zip(stepper.variables, stepper.velocities()))
        q[k + 1] = [now[v] for v in names]
        qdot[k] = [rates[v] for v in names]
        for system, state in tick.update.states.items():
            states[system].append(state.state)
        if tick.update.changed:
            jump = float(np.max(np.abs(qdot[k] - qdot[k - 1])[real])) if k > 0 else 0.0
            switches.append(SwitchRecord(t, tick.update.revision,
                                         {s: v.state for s, v in tick.update.states.items()},
                                         {s: v.reason for s, v in tick.update.states.items()},
                                         tick.update.became_primary, tick.update.became_secondary, jump))
        crossings += [(t, line) for line in tick.crossings]
        err_m = max(err_m, tick.task_error_m)
        err_rad = max(err_rad, tick.task_error_rad)
        residual = max(residual, tick.residual)
    return MissionHistory(names, real, np.arange(steps + 1) * stepper.dt, q, qdot, states, switches, err_m, err_rad,
                          residual, switching, stepper.machine.revision, scenario.initial_states(), crossings)
