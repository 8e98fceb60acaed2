"""One guidance tick without ROS: Davies + partition + CLIK + integration, or a safe hold.

Per step k (thesis §A.4, Eqs. 3.33, 6.1, 7.2–7.3):

1. the variables the plant measures are set to the actual joints ``q_a(t_k)``
   (the others keep guidance's own integrated values);
2. :class:`~uvms_core.kinematics.ClikIntegrator` integrates the secondary
   positions from ``t_k`` to ``t_{k+1}`` with ``q̇_p = q̇_d + K_p (q_d − q_a)``
   and ``N_s q̇_s = −N_p q̇_p`` (Euler with the secant q̇_d of :func:`euler_secant`,
   or RK4) under the weights of the chain, blended in time after a smooth
   switch (:class:`~uvms_core.chain_config.WeightBlend`); primaries end at ``q_d(t_{k+1})``;
3. the reference ``q_r(t_{k+1})`` of every scenario variable is the scene's
   positions after the step; its velocity is the Davies ``q̇`` at ``t_k``.

A new active chain may add or remove run-time virtual chains
(reconfiguration, :mod:`uvms_core.reconfiguration`): guidance applies the
same change to its scene; their variables stay internal (closing chains with
no primary variable are re-closed after every step, as monitors).

Any bad input (names that do not match the scenario, NaN, a singular solve,
missing samples) gives a hold instead: the last safe reference with zero
velocity, never an exception to the node.

The invariant of the operating states: after every step the values the
scenario declares protected (:mod:`uvms_core.protected`, e.g. q_m2 > 0,
the §7.1 elbow singularity) are evaluated on the planned reference; a plan
that reaches one is published with FLAG_GUARD_CROSSING and the crossing in
the status message, for the node to report on ``/diagnostics``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from uvms_core.chain_config import ChainConfig, GuidanceInputError
from uvms_core.kinematics import ClikIntegrator, DaviesSolver, KinematicsError, Scene
from uvms_core.kinematics.integration import StepResult
from uvms_core.lockstep import LockstepError, Reference, require_finite_values
from uvms_core.messages import (  # noqa: F401 (the
    FLAG_DAMPED,
    FLAG_GUARD_CROSSING,
    FLAG_HOLD,
    FLAG_INVALID_INPUT,
    FLAG_NONFINITE_INPUT,  # flags guidance sets)
    FLAG_RANK_DEFICIENT,
    FLAG_STALE_INPUT,
)
from uvms_core.protected import ProtectedValue, SignalEvaluator, protected_values
from uvms_core.reconfiguration import (
    ReconfigurationError,
    RuntimeChain,
    add_runtime_chain,
    remove_runtime_chain,
    scenario_variables,
)
from uvms_core.scene_builder import BuiltScene

DEFAULT_MAX_RATE = 10.0
"""Fastest a measured joint may move between two measurements (m/s or rad/s) before guidance
holds: far above what a UVMS does, so it only stops measurement glitches."""

LIMIT_TOLERANCE = 0.1
"""How far (m or rad) past its joint limits a measured joint may be before guidance holds: a
measurement further out is a sensor or transport fault, not a pose to plan from."""


def euler_secant(reference: Reference, start: float, dt: float) -> Reference:
    """The reference of the Euler step from ``start`` (s): at ``start`` the secant
    ``(q_d(t + Δt) − q_d(t)) / Δt`` replaces q̇_d; at any other time (the step's end) it passes through.

    The primaries end the step at ``q_d(t + Δt)``, so the secondary increment
    ``Δt q̇_s`` is solved for the increment the primaries really make. With the
    generator's own ``q̇_d(t)`` the mismatch ``Δt² q̈_d / 2`` per step leaves a
    CLIK error ≈ ``Δt q̈_d / (2 K_p)`` (≈ 2e-3 rad on the §7.1.2 1-s ramp with
    K_p = 10 1/s). RK4 uses ``q̇_d`` at its stages and needs no secant.
    """
    def at(t: float) -> tuple[np.ndarray, np.ndarray]:
        q_d, qdot_d = reference(t)
        if t != start:
            return q_d, qdot_d
        return q_d, (reference(t + dt)[0] - q_d) / dt
    return at


@dataclass(frozen=True)
class MeasuredLayout:
    """Where the variables of one measured name list sit in the scene, and their joint limits.

    ``columns``: scene column of each name; ``lower``/``upper``: its position
    limits (m or rad), as the scene's variable info gives them;
    ``refused_below``/``refused_above``: the limits widened by
    :data:`LIMIT_TOLERANCE`, beyond which a measurement is refused (computed
    once per name list, not per tick).
    """

    names: tuple[str, ...]
    columns: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    refused_below: np.ndarray = field(init=False)
    refused_above: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "refused_below", self.lower - LIMIT_TOLERANCE)
        object.__setattr__(self, "refused_above", self.upper + LIMIT_TOLERANCE)


@dataclass
class TickOutcome:
    """What guidance publishes for one tick: ``q_r`` (scenario names) and the status fields."""

    names: list[str]
    positions: list[float]
    velocities: list[float]
    solve_time: float = 0.0         # s, wall time of the step
    condition_number: float = 0.0
    rank: int = 0
    closure_residual: float = 0.0   # max |closure error| from position kinematics after the step (m or rad)
    velocity_residual: float = 0.0  # ‖N q̇‖ of the solve
    task_error: float = 0.0         # ‖e_d‖ = ‖wrap(q_d − q_a)‖ over the primaries at t_k
    damping: float = 0.0
    flags: int = 0
    message: str = ""
    held: bool = field(default=False)
    crossed: tuple[str, ...] = ()   # guards whose protected value the planned reference reaches
    step: StepResult | None = None  # the integrator's step (solve at t_k, e_d over the primaries); None on a hold


class GuidanceCore:
    """Guidance of one scenario's scene; configured by the mission's active chain.

    ``max_rate`` (m/s or rad/s): a measured joint that moved faster than this since the
    previous measurement is a measurement fault; guidance holds instead of planning from it
    (:data:`DEFAULT_MAX_RATE`). A one-sample spike holds two ticks (into it and out of it).
    ``protected`` / ``signals``: the protected values checked on every planned reference
    and the evaluator of their signals on ``scene`` (none: no check).
    """

    def __init__(self, scene: Scene, variables: Sequence[str], scene_name: Mapping[str, str], method: str,
                 max_rate: float = DEFAULT_MAX_RATE, protected: Sequence[ProtectedValue] = (),
                 signals: SignalEvaluator | None = None) -> None:
        if not (math.isfinite(max_rate) and max_rate > 0.0):
            raise GuidanceInputError(f"max_rate must be a positive number (m/s or rad/s), got {max_rate!r}")
        if protected and signals is None:
            raise GuidanceInputError("protected values need a signal evaluator")
        self.max_rate = max_rate
        self._protected = tuple(protected)
        self._signals = signals
        self._previous: tuple[tuple[str, ...], float, np.ndarray] | None = None  # last measurement (names, t, q)
        self.scene = scene
        self._scene_name = dict(scene_name)
        self.scenario_variables = list(variables)  # what guidance publishes, whatever chains are added
        self._set_variables()
        self.method = method
        self.config: ChainConfig | None = None
        self._integrator: ClikIntegrator | None = None
        self._added: dict[str, RuntimeChain] = {}
        self._monitors: list[str] = []
        self._last_safe: np.ndarray = scene.positions[self._published].copy()

    @classmethod
    def from_built(cls, built: BuiltScene, max_rate: float = DEFAULT_MAX_RATE,
                   method: str | None = None) -> "GuidanceCore":
        """Guidance of a built scenario scene, checking the values its scenario protects; ``method``
        (``euler`` or ``rk4``) defaults to the scenario's integrator."""
        return cls(built.scene, built.variables, built.scene_name, method or built.scenario.spec.time.integrator,
                   max_rate, protected_values(built.scenario),
                   SignalEvaluator(built.scenario, built.scene, built.scene_name))

    @property
    def integrator(self) -> ClikIntegrator | None:
        """The CLIK integrator of the partition in force (None before the first active chain)."""
        return self._integrator

    def _set_variables(self) -> None:
        """Column bookkeeping after the scene's chains changed."""
        self.variables = scenario_variables(self.scene, self._scene_name)
        self._columns = {name: i for i, name in enumerate(self.variables)}
        self._published = np.array([self._columns[v] for v in self.scenario_variables], dtype=int)
        self._measured: MeasuredLayout | None = None  # of the last measured name list

    def _reconfigure(self, chains: Sequence[RuntimeChain]) -> None:
        """Make the scene's run-time chains those of ``chains`` (removing, then adding, in order)."""
        wanted = {c.name: c for c in chains}
        try:
            for name in [n for n, c in self._added.items() if wanted.get(n) != c]:
                remove_runtime_chain(self.scene, self._scene_name, name)
                del self._added[name]
            for chain in chains:
                if chain.name not in self._added:
                    add_runtime_chain(self.scene, self._scene_name, chain)
                    self._added[chain.name] = chain
        except (ReconfigurationError, KinematicsError) as error:
            raise GuidanceInputError(f"reconfiguration refused: {error}") from None
        finally:
            self._set_variables()
        self._last_safe = self.scene.positions[self._published].copy()

    def configure(self, config: ChainConfig) -> None:
        """Adopt a partition and its run-time chains (at a tick boundary); :class:`GuidanceInputError`
        if it is not this scenario's."""
        if [c.name for c in config.added_chains] != list(self._added) or \
                any(self._added[c.name] != c for c in config.added_chains):
            self._reconfigure(config.added_chains)
        if config.variable_names != self.variables:
            raise GuidanceInputError(f"active chain variables {config.variable_names} are not this scenario's "
                                     f"{self.variables}")
        try:
            solver = DaviesSolver(self.scene, self._to_scene(config.primary),
                                  weights=dict(zip(self._to_scene(config.weights), config.weights.values())) or None)
            integrator = ClikIntegrator(solver,
                                        dict(zip(self._to_scene(config.clik_gains), config.clik_gains.values())),
                                        self.method)
            integrator.gains  # validates the gains against the partition now
        except KinematicsError as error:
            raise GuidanceInputError(f"active chain revision {config.revision} is not solvable: {error}") from None
        primary = set(config.primary)
        self._monitors = [c.name for c in config.added_chains
                          if c.end is not None and not primary & set(c.variables)]
        self.config, self._integrator = config, integrator

    def _to_scene(self, names: Sequence[str] | Mapping[str, float]) -> list[str]:
        return [self._scene_name[n] for n in names]

    def step(self, t: float, dt: float, measured_names: Sequence[str], measured: Sequence[float],
             reference: Reference) -> TickOutcome:
        """Integrate step [t, t + dt] from the measured joints; a hold outcome on any bad input."""
        if self._integrator is None or self.config is None:  # both are set together by the active chain
            return self.hold("no active chain yet")
        try:
            q_a = require_finite_values("actual joint positions", measured_names, measured)
        except LockstepError as error:
            return self.hold(str(error), FLAG_NONFINITE_INPUT)
        if len(measured_names) != len(measured):
            return self.hold("actual joint states: names and positions differ in length")
        key = tuple(measured_names)
        if self._measured is None or self._measured.names != key:  # checked once per name list and model
            unknown = [n for n in key if n not in self._columns]
            if unknown:
                return self.hold(f"actual joint states name variables unknown to the scenario: {unknown}")
            columns = np.array([self._columns[n] for n in key], dtype=int)
            infos = self.scene.variable_info
            self._measured = MeasuredLayout(key, columns, np.array([infos[c].lower for c in columns]),
                                            np.array([infos[c].upper for c in columns]))
        layout = self._measured
        previous, self._previous = self._previous, (key, t, q_a)
        if previous is not None and previous[0] == key and t > previous[1]:
            speed = np.abs(q_a - previous[2]) / (t - previous[1])
            if speed.max() > self.max_rate:
                i = int(np.argmax(speed))
                return self.hold(f"actual {key[i]} moved {abs(q_a[i] - previous[2][i]):.6g} in {t - previous[1]:.6g} s "
                                 f"({speed[i]:.6g}/s, above max_rate {self.max_rate:g}/s): refused as a measurement "
                                 "fault", FLAG_INVALID_INPUT)
        outside = (q_a < layout.refused_below) | (q_a > layout.refused_above)
        if outside.any():
            i = int(np.flatnonzero(outside)[0])
            return self.hold(f"actual {key[i]} = {q_a[i]:.6g} is beyond its limits "
                             f"[{layout.lower[i]:.6g}, {layout.upper[i]:.6g}] by more than {LIMIT_TOLERANCE:g}: "
                             "refused as a measurement fault", FLAG_INVALID_INPUT)
        saved = self.scene.positions  # a copy
        start = time.perf_counter()
        if self.config.blend is not None:
            self._integrator.solver.set_weights({self._scene_name[n]: w for n, w in self.config.blend.at(t).items()})
        if self.method == "euler":
            reference = euler_secant(reference, t, dt)
        try:
            self.scene.set_position_values(layout.columns, q_a)
            step = self._integrator.step(t, dt, reference)
            if self._monitors:  # measured, not integrated: the values that close their circuits
                self.scene.close_virtual_chains(self._monitors)
            closure = self.scene.closure_errors()
        except (KinematicsError, KeyError, FloatingPointError, np.linalg.LinAlgError) as error:
            self.scene.set_positions(saved)
            reason = f"missing task reference sample at t = {error.args[0] / 1e9:.9g} s" \
                if isinstance(error, KeyError) else f"solve failed: {error}"
            return self.hold(reason)
        elapsed = time.perf_counter() - start
        solve = step.solve
        positions = self.scene.positions
        if not np.all(np.isfinite(positions)):
            self.scene.set_positions(saved)
            return self.hold("the step produced non-finite positions")
        self._last_safe = positions[self._published].copy()
        flags = (FLAG_DAMPED if solve.damping > 0 else 0) | (FLAG_RANK_DEFICIENT if solve.rank < solve.rows else 0)
        message = f"{solve.method} solve" if flags else ""
        crossings = self._signals.crossings(self._protected) if self._signals is not None else []
        if crossings:
            flags |= FLAG_GUARD_CROSSING
            message = "planned reference crosses a protected value: " + "; ".join(
                value.describe(now) for value, now in crossings)
        return TickOutcome(
            self.scenario_variables, self._last_safe.tolist(), solve.qdot[self._published].tolist(), elapsed,
            solve.condition, solve.rank,
            float(np.max(np.abs(closure))) if closure.size else 0.0, solve.residual,
            float(math.sqrt(step.error @ step.error)), solve.damping, flags, message,
            crossed=tuple(value.guard for value, _ in crossings), step=step,
        )

    def hold(self, reason: str, extra_flags: int = 0) -> TickOutcome:
        """The last safe reference, zero velocity, FLAG_HOLD and ``reason``."""
        return TickOutcome(self.scenario_variables, self._last_safe.tolist(), [0.0] * len(self.scenario_variables),
                           flags=FLAG_HOLD | extra_flags, message=reason, held=True)
