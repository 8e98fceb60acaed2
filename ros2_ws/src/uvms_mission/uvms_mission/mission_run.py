"""Library-only mission run: thesis Algorithm 5 (``Intervention.execute``, §6.3) without DDS.

Per tick ``t_k = k Δt`` (:class:`MissionStepper.tick`):

1. ``mission.verifyState()`` -- :meth:`OperatingStateMachine.update` with the
   positions of every variable and the obstacle distances (signals);
2. if the model changed, at this tick boundary: apply chain changes
   (reconfiguration, §4.3), repartition the Davies solver, set the weights of
   Eq. 6.1 and hand the new primaries to the task
   (:meth:`Task.set_primary`) with their current position and velocity;
3. ``guidance.execute`` -- one :class:`ClikIntegrator` step t_k → t_k + Δt
   (CLIK, Eqs. 7.2–7.3; Euler or RK4), the primaries at the task reference.

The plant is the kinematic model itself (Algorithm 3: ``a = system.execute(t, qr)``).

Switching (issue 6, beyond the thesis's §3.3 limitation):

* ``abrupt`` -- the thesis: new generators start at the current position
  with their own velocity and the new weights apply at once, so joint
  velocities jump (thesis Figs. 45–51, 65–69);
* ``smooth`` -- the task enters every new generator through a quintic
  handoff from the current position and velocity (zero acceleration), and the
  pseudo-inverse weights of the variables that change role are blended
  geometrically over the same transition time (a variable that was primary
  starts as if infinitely stiff, weight :data:`STIFF_WEIGHT`). The weighted
  solution therefore starts where the previous partition left the joints.

The stepper is deterministic (no clocks, no randomness) and is the per-tick
reference the DDS mission node is compared against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from uvms_guidance.kinematics.errors import KinematicsError
from uvms_guidance.kinematics.integration import ClikIntegrator
from uvms_guidance.kinematics.scene import ROOT
from uvms_guidance.kinematics.screws import inverse_transform, transform_screws
from uvms_guidance.kinematics.solver import DaviesSolver, SolveResult
from uvms_guidance.kinematics.subchains import ChainRole, SubChain, planar_cartesian, planar_polar, \
    spatial_cartesian_rpy, spatial_spherical
from uvms_mission.operating_states import (
    OBSTACLE_SIGNAL_PREFIX,
    ChainChange,
    ModelUpdate,
    OperatingStateMachine,
)
from uvms_mission.scenario import MEASURES, WORLD, Scenario
from uvms_mission.scene_builder import BuiltScene, build_scene
from uvms_mission.task import SwitchingMode, Task
from uvms_mission.trajectories import Sample

STIFF_WEIGHT = 1.0e4
"""Weight (Eq. 6.1) standing for "was primary" at the start of a smooth weight blend."""

DEFAULT_TRANSITION_TIME = 0.5
"""Duration (s) of the task's handoff into every new generator with smooth switching."""

DEFAULT_WEIGHT_BLEND_TIME = 0.2
"""Duration (s) of the smooth blend of pseudo-inverse weights after a switch."""

RUNTIME_CHAINS = {"obstacle": ChainRole.OBSTACLE, "task": ChainRole.TASK, "grasp": ChainRole.GRASP}
"""Virtual chain kinds :class:`ChainChange` may add at run time."""


class MissionRunError(RuntimeError):
    """The run cannot go on: bad option, or a model change the kinematics refuses."""


def _smoothstep(tau: float) -> float:
    """Quintic 0 → 1 on τ ∈ [0, 1] with zero first and second derivatives at both ends."""
    tau = min(max(tau, 0.0), 1.0)
    return tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)


@dataclass
class _WeightBlend:
    """Geometric blend of pseudo-inverse weights ``w(s) = w_0^{1−s} w_1^{s}``, s = smoothstep(τ)."""

    start: float
    duration: float
    initial: dict[str, float]
    final: dict[str, float]

    def at(self, t: float) -> dict[str, float]:
        """Weights at time ``t`` (s): ``initial`` before the start, ``final`` after the end."""
        s = _smoothstep((t - self.start) / self.duration)
        return {v: math.exp((1.0 - s) * math.log(self.initial[v]) + s * math.log(w)) for v, w in self.final.items()}

    def done(self, t: float) -> bool:
        """Whether the blend has reached its final weights at ``t`` (s)."""
        return t >= self.start + self.duration - 1e-12


@dataclass(frozen=True)
class TickResult:
    """One tick: the model in force, the solve at the tick start and the task error then.

    ``task_error_m`` / ``task_error_rad``: max |e_d| over the translational /
    rotational primary task variables (virtual chains of the scenario's
    ``primary``); ``residual``: ‖N q̇‖ of the Davies solve (closure law 3.26).
    """

    t: float
    update: ModelUpdate
    solve: SolveResult
    task_error_m: float
    task_error_rad: float
    residual: float


class MissionStepper:
    """Scene, task, solver, integrator and state machine of one scenario, advanced tick by tick.

    The mission node calls :meth:`tick` once per guidance period with the tick
    time; :meth:`positions` and :meth:`velocities` are the state to publish.
    A plant-reported joint lock goes to ``stepper.machine.report_fault`` and a
    chain change to ``stepper.machine.add_chain`` / ``remove_chain`` before the
    next tick; both take effect at that tick's boundary.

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
        if switching not in ("smooth", "abrupt"):
            raise MissionRunError(f"switching must be 'smooth' or 'abrupt', got {switching!r}")
        spec = scenario.spec
        self.scenario = scenario
        self.switching = switching
        self.dt = spec.time.step if step is None else float(step)
        if not (math.isfinite(self.dt) and self.dt > 0.0):
            raise MissionRunError(f"step must be a positive number of seconds, got {step!r}")
        method = spec.time.integrator if integrator is None else integrator
        if not (math.isfinite(weight_blend_time) and weight_blend_time > 0.0):
            raise MissionRunError(f"weight_blend_time must be a positive number of seconds, got {weight_blend_time!r}")
        self.transition_time = transition_time
        self.weight_blend_time = weight_blend_time
        self.built: BuiltScene = build_scene(scenario)
        self.scene = self.built.scene
        self.machine = OperatingStateMachine(scenario)
        model = self.machine.current
        initial = self.built.positions()
        self.task = Task(spec, initial, model.primary, switching=switching, transition_time=transition_time)
        self.solver = DaviesSolver(self.scene, self.built.scene_names(model.primary))
        self._weights = self._full_weights(model.weights)
        self.solver.set_weights(self._scene_keyed(self._weights))
        gains = {self.built.scene_name[v]: k for v, k in spec.clik_gains.items()}
        try:
            self.integrator = ClikIntegrator(self.solver, gains, method)
        except KinematicsError as error:
            raise MissionRunError(str(error)) from None
        self._blend: _WeightBlend | None = None
        virtual = {v for c in scenario.chains if c.virtual for v in c.spec.variables}
        self._task_variables = [v for v in spec.primary if v in virtual]
        self._qdot = np.zeros(self.scene.dof)
        self._monitors: list[str] = []  # run-time closing chains with no primary variable (e.g. chain o)
        self._measures = [n for n in self.machine.signals_needed()
                          if n.partition(":")[0] in MEASURES]
        self._layout(0.0)

    # ------------------------------------------------------------------ state

    @property
    def variables(self) -> list[str]:
        """Scenario names of the scene's variables in column order (grows/shrinks with chain changes)."""
        return self.built.variables

    def positions(self) -> np.ndarray:
        """Positions of :attr:`variables` (m, rad) now."""
        return self.scene.positions.copy()

    def velocities(self) -> np.ndarray:
        """Velocities of :attr:`variables` (m/s, rad/s) of the last tick's solve."""
        return self._qdot.copy()

    def _full_weights(self, weights: Mapping[str, float]) -> dict[str, float]:
        """Weights of every scenario variable (default 1; run-time chains keep the solver's default)."""
        return {v: float(weights.get(v, 1.0)) for v in self.scenario.variables()}

    def _scene_keyed(self, weights: Mapping[str, float]) -> dict[str, float]:
        return {self.built.scene_name[v]: w for v, w in weights.items()}

    def _layout(self, t: float) -> None:
        """Index arrays of the partition in force from ``t`` (s): primary names, task-error positions,
        the tabulated task."""
        names = self.variables
        part = self.solver.partition
        self._primary_names = [names[i] for i in part.primary]
        position = {v: k for k, v in enumerate(self._primary_names)}
        revolute = self.scene.revolute_mask
        rows = [(position[v], bool(revolute[self.scene.indices([self.built.scene_name[v]])[0]]))
                for v in self._task_variables]
        self._error_m = np.array([k for k, rev in rows if not rev], dtype=int)
        self._error_rad = np.array([k for k, rev in rows if rev], dtype=int)
        self._tabulate(t)

    def _tabulate(self, t: float) -> None:
        """Sample the task on the remaining tick grid ``k Δt`` from ``t`` to the end (one vectorised
        call per primary variable after each model change; :meth:`_samples` reads it)."""
        first = int(round(t / self.dt))
        last = int(round(self.scenario.spec.time.duration / self.dt)) + 1
        times = np.arange(first, last + 1) * self.dt
        columns = [self.task.generator(v).sample(times)[:2] for v in self._primary_names]
        self._grid_first = first
        self._grid_q = np.array([c[0] for c in columns]).T.reshape(times.size, -1)
        self._grid_v = np.array([c[1] for c in columns]).T.reshape(times.size, -1)

    def _samples(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Task positions and velocities of the primaries at ``t``: from the grid on tick times,
        else (RK4 stages, off-grid calls) from the generators."""
        k = int(round(t / self.dt)) - self._grid_first
        if 0 <= k < len(self._grid_q) and abs((k + self._grid_first) * self.dt - t) < 1e-9:
            return self._grid_q[k], self._grid_v[k]
        samples = self.task.reference(t)
        return (np.array([samples[v].position for v in self._primary_names]),
                np.array([samples[v].velocity for v in self._primary_names]))

    def _reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(q_d, q̇_d) of the primaries in partition order (``Reference`` of the integrator).

        With Euler the velocity is the secant ``(q_d(t + Δt) − q_d(t)) / Δt``: the
        primaries are set to ``q_d(t + Δt)`` after the step, so the secondary
        increment ``Δt q̇_s`` is solved for the increment the primaries really
        make. With the generator's own ``q̇_d(t)`` the mismatch ``Δt² q̈_d / 2``
        per step leaves a CLIK error ≈ ``Δt q̈_d / (2 K_p)`` (≈ 2e-3 rad on the
        §7.1.2 1-s ramp with K_p = 10 1/s). RK4 uses ``q̇_d(t)``.
        """
        q_d, qdot_d = self._samples(t)
        if self.integrator.method == "euler":
            return q_d, (self._samples(t + self.dt)[0] - q_d) / self.dt
        return q_d, qdot_d

    def signals(self) -> dict[str, float]:
        """Guard signals now: every variable position, ``distance:<obstacle>`` (m) and the
        guarded measures ``<measure>:<of>`` (:data:`uvms_mission.scenario.MEASURES`)."""
        values = dict(zip(self.variables, self.scene.positions.tolist()))
        for obstacle in self.scenario.spec.obstacles:
            link = self.scene.link_pose(obstacle.link if obstacle.link != WORLD else ROOT)
            point = np.zeros(3)
            point[: len(obstacle.position)] = obstacle.position
            values[OBSTACLE_SIGNAL_PREFIX + obstacle.name] = float(np.linalg.norm(link[:3, 3] - point))
        for signal in self._measures:
            kind, _, of = signal.partition(":")
            values[signal] = self._measure(kind, of, values)
        return values

    def _measure(self, kind: str, of: str, positions: Mapping[str, float]) -> float:
        """A guard measure now (see ``MEASURES``).

        ``limit_margin`` of a variable: ``min(q − lower, upper − q)`` (m or rad).
        ``manipulability`` / ``min_singular_value`` of an arm: the product / the smallest
        of the singular values of its screw matrix J (λ × n) expressed at the end
        effector, so that they do not depend on the world origin; for the planar 3R arm
        of §7.1 the product is l_1 l_2 |sin q_m2|, zero at the thesis's singularity.
        """
        chain = next(c for c in self.scenario.chains if c.name == of or of in c.spec.variables)
        if kind == "limit_margin":
            lower, upper = chain.limits.get(of, (-math.inf, math.inf))
            if not (math.isfinite(lower) and math.isfinite(upper)):
                raise MissionRunError(f"limit_margin of {of!r}: the variable has no limits in the scenario")
            return min(positions[of] - lower, upper - positions[of])
        columns = self.scene.indices(self.built.scene_names(chain.spec.variables))
        at_end = transform_screws(inverse_transform(self.scene.link_pose(of)), self.scene.screws()[columns])
        singular = np.linalg.svd(at_end[:, list(self.scene.system.rows)].T, compute_uv=False)
        return float(np.prod(singular)) if kind == "manipulability" else float(singular[-1])

    # ------------------------------------------------------------------ model changes

    def _apply_chain_change(self, change: ChainChange) -> None:
        """Add or remove a run-time virtual chain (reconfiguration: new D, B and N, §4.3)."""
        if change.action == "remove":
            self.scene.remove_chain(change.chain)
            self._monitors = [name for name in self._monitors if name != change.chain]
            for v in [v for v, s in self.built.scene_name.items() if s.startswith(f"{change.chain}.")]:
                del self.built.scene_name[v]
            return
        if change.kind not in RUNTIME_CHAINS:
            raise MissionRunError(f"cannot add a {change.kind!r} chain at run time (kinds: {sorted(RUNTIME_CHAINS)})")
        planar = self.scene.order == 3
        role = RUNTIME_CHAINS[change.kind]
        chain: SubChain
        if role is ChainRole.OBSTACLE:
            chain = planar_polar(role) if planar else spatial_spherical(role)
        else:
            chain = planar_cartesian(role) if planar else spatial_cartesian_rpy(role)
        if len(change.variables) != chain.dof:
            raise MissionRunError(f"chain {change.chain!r} has {chain.dof} joints, {len(change.variables)} names given")
        base = ROOT if change.base == WORLD else change.base
        end = None if change.end is None else (ROOT if change.end == WORLD else change.end)
        self.scene.add_chain(change.chain, chain, base=base, end=end, mount=change.mount)
        if end is not None:
            self.scene.close_virtual_chains([change.chain])
        self.built.scene_name.update(zip(change.variables, (f"{change.chain}.{j}" for j in chain.names)))
        if end is not None and not change.primary:
            self._monitors.append(change.chain)

    def _resize_rates(self, before: list[str]) -> None:
        """Carry the last velocities over a change of the variable set (new chains start at rest)."""
        index = {v: k for k, v in enumerate(before)}
        self._qdot = np.array([self._qdot[index[v]] if v in index else 0.0 for v in self.variables])

    def _apply(self, update: ModelUpdate, t: float) -> None:
        """Apply a model update at tick boundary ``t`` (s): chains, partition, weights, generators."""
        before = self.variables
        was_secondary = set(before) - set(self._primary_names)
        try:
            for change in update.chain_changes:
                self._apply_chain_change(change)
            self._resize_rates(before)
            self.solver.repartition(self.built.scene_names(update.primary))
        except KinematicsError as error:  # the new model is not solvable (or a chain does not fit)
            raise MissionRunError(f"t = {t:.3f} s, revision {update.revision}: {error}") from None
        names = self.variables
        current = {v: Sample(self.scene.positions[k], self._qdot[k]) for k, v in enumerate(names)}
        current.update(update.current)
        self.task.set_primary(update.primary, t, current, update.generators)
        target = self._full_weights(update.weights)
        if self.switching == "smooth":
            now = self._blend.at(t) if self._blend is not None else self._weights
            start = {v: (now[v] if v in was_secondary else STIFF_WEIGHT) for v in target}
            self._blend = _WeightBlend(t, self.weight_blend_time, start, target)
        else:
            self._weights = target
            self.solver.set_weights(self._scene_keyed(target))
        self._layout(t)

    # ------------------------------------------------------------------ the tick

    def tick(self, t: float) -> TickResult:
        """verifyState, apply any change at this boundary, and integrate from ``t`` to ``t + dt`` (s)."""
        update = self.machine.update(t, self.signals())
        if update.changed:
            self._apply(update, t)
        if self._blend is not None:
            self._weights = self._blend.at(t)
            self.solver.set_weights(self._scene_keyed(self._weights))
            if self._blend.done(t):
                self._blend = None
        result = self.integrator.step(t, self.dt, self._reference)
        if self._monitors:  # measured, not integrated: their values are those that close the circuit
            self.scene.close_virtual_chains(self._monitors)
        self._qdot = result.solve.qdot.copy()
        error = np.abs(result.error)
        return TickResult(t, update, result.solve,
                          float(error[self._error_m].max(initial=0.0)),
                          float(error[self._error_rad].max(initial=0.0)),
                          result.solve.residual)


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
    real = np.array([not c.virtual for c in scenario.chains for _ in c.spec.variables])
    q = np.empty((steps + 1, len(names)))
    qdot = np.empty((steps, len(names)))
    states: dict[str, list[str]] = {s: [] for s in scenario.spec.systems}
    q[0] = stepper.positions()
    switches: list[SwitchRecord] = []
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
        err_m = max(err_m, tick.task_error_m)
        err_rad = max(err_rad, tick.task_error_rad)
        residual = max(residual, tick.residual)
    return MissionHistory(names, real, np.arange(steps + 1) * stepper.dt, q, qdot, states, switches, err_m, err_rad,
                          residual, switching, stepper.machine.revision, scenario.initial_states())
