"""Task goals sent at run time: their form, the checks that reject them, their generators and their progress.

A goal drives some of the task's primary variables (scenario names, e.g.
``q_t1 … q_t3``, the end-effector pose of a task chain) through waypoints
``(t_j, q_j)``, ``t_j`` in s after the goal's start. Its generator is one of
the scenario file's (:data:`GOAL_GENERATORS`), built through the current
reference ``q_d(t_0)`` at rest at ``t_0`` and the goal's waypoints, and it is
entered from the reference's position and velocity at ``t_0`` through a
quintic :class:`~uvms_mission.trajectories.Handoff` (:meth:`Task.set_goal
<uvms_mission.task.Task.set_goal>`), so a goal that preempts another has no
velocity jump.

:func:`check_goal` rejects a goal, before anything changes, for one reason of
:data:`REJECTIONS`, raised as :class:`GoalRejected`. Its reach check closes
every circuit of the scene at each of the goal's waypoints by Gauss–Newton
(:func:`~uvms_core.scene_builder.close_circuits`) from the current
configuration, over the variables the model in force leaves secondary and
the hardware variables an operating state of their system can free (a
vehicle that may become mobile), and refuses the goal when the circuits do
not close or a variable would leave its limits.

:class:`GoalTracker` follows a goal while it runs: progress, the task errors
``e = q_d − q_a`` of its variables measured from the joint states (a task
chain's actual pose from its closure coordinates, thesis Eq. 7.3), their
maximum, and its end (later by the time an operator hold stopped it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Mapping, Protocol, Sequence

import numpy as np

from uvms_core.errors import UvmsError
from uvms_core.kinematics.screws import inverse_transform, wrap_angle
from uvms_core.lockstep import tick_count
from uvms_core.robot_description import frame_pose
from uvms_core.scene_builder import CLOSURE_TOLERANCE, close_circuits
from uvms_core.scene_geometry import task_chain
from uvms_mission.trajectories import (
    LinearPoly,
    SequenceGenerator,
    Spline,
    TrajectoryError,
    TrajectoryGenerator,
    TrajectorySample,
)

if TYPE_CHECKING:
    from uvms_core.kinematics.scene import Scene
    from uvms_core.scenario import Scenario
    from uvms_core.scene_builder import BuiltScene


class GoalScene(Protocol):
    """What the goal checks read of the mission (:class:`~uvms_mission.mission_core.MissionSupervisor`):
    its scene as observed at the last tick and the model in force."""

    scenario: Scenario
    built: BuiltScene
    scene: Scene
    step: float

    @property
    def variables(self) -> list[str]:
        """Scenario names of the scene's variables in column order."""

    @property
    def primary(self) -> tuple[str, ...]:
        """Primary variables of the model in force."""

    def movable_variables(self) -> list[str]:
        """Variables a reach check may solve."""

GOAL_GENERATORS = ("linear_poly", "spline", "sequence")
"""Generators a goal may name: quintic rest-to-rest per segment, clamped cubic spline, quintic
segments passing the inner waypoints (as in a scenario file)."""

REJECTIONS = ("malformed", "unknown_variable", "unknown_frame", "not_imposed", "not_finite", "out_of_reach",
              "in_the_past", "after_the_run")
"""Why a goal is rejected: its form (sizes, times, generator), a variable the scenario does not have,
a frame the robot description does not have, a variable the task does not impose now, a non-finite
number, a waypoint the UVMS cannot reach, a start before the mission's last tick, an end after the
run's."""


class GoalRejected(UvmsError, ValueError):
    """A goal refused before anything changed; ``rejection`` is one of :data:`REJECTIONS`."""

    def __init__(self, rejection: str, reason: str) -> None:
        super().__init__(f"{rejection}: {reason}")
        self.rejection = rejection
        self.reason = reason


@dataclass(frozen=True)
class TaskGoal:
    """Waypoints of some primary variables.

    Attributes:
        variables: scenario names of the variables the goal drives.
        times: waypoint times, s after the goal's start, strictly increasing and positive.
        positions: one row per time, one value per variable (m or rad).
        generator: one of :data:`GOAL_GENERATORS`.
        start: task time (s) the goal starts at; None: the mission's next tick.
    """

    variables: tuple[str, ...]
    times: tuple[float, ...]
    positions: tuple[tuple[float, ...], ...]
    generator: str = "linear_poly"
    start: float | None = None

    @classmethod
    def from_flat(cls, variables: Sequence[str], times: Sequence[float], positions: Sequence[float],
                  generator: str = "", start: float | None = None) -> "TaskGoal":
        """A goal from the action's flat fields (``positions`` row-major, one row per time; an empty
        ``generator`` is ``linear_poly``); :class:`GoalRejected` (``malformed``) when the sizes disagree."""
        variables, times, flat = tuple(variables), tuple(float(t) for t in times), [float(p) for p in positions]
        if not variables or not times:
            raise GoalRejected("malformed", f"a goal needs variables and times (got {len(variables)} variables, "
                                            f"{len(times)} times)")
        if len(flat) != len(variables) * len(times):
            raise GoalRejected("malformed", f"positions holds {len(flat)} values; {len(times)} times × "
                                            f"{len(variables)} variables need {len(variables) * len(times)}")
        rows = tuple(tuple(flat[k * len(variables):(k + 1) * len(variables)]) for k in range(len(times)))
        return cls(variables, times, rows, generator or "linear_poly", start)

    def final(self) -> dict[str, float]:
        """Each variable's last waypoint (m or rad)."""
        return dict(zip(self.variables, self.positions[-1]))

    @property
    def duration(self) -> float:
        """Time (s) from the goal's start to its last waypoint."""
        return self.times[-1]


def pose_goal(mission: GoalScene, frame: str, times: Sequence[float], poses: Sequence[np.ndarray],
              generator: str = "", start: float | None = None) -> TaskGoal:
    """The goal that takes the task chain's end frame through ``poses`` (4×4, in ``frame`` where it is now)
    at ``times``: each pose in the world, ``T_w = T_frame T``, mapped to the task chain's coordinates by
    its inverse map (thesis §A.3.2, as for the closure coordinates of Eq. 7.3), angles on the branch
    nearest the current ones. The goal drives the task chain's primary variables; coordinates the task
    leaves free (an orientation) are not imposed. :class:`GoalRejected` for an unknown frame, a scene
    without a task chain, or a non-finite pose."""
    if len(poses) != len(times):
        raise GoalRejected("malformed", f"{len(poses)} poses for {len(times)} times")
    if not all(np.all(np.isfinite(pose)) for pose in poses):
        raise GoalRejected("not_finite", "poses must hold finite numbers")
    chain = task_chain(mission.built)
    if chain is None:
        raise GoalRejected("malformed", "the scene has no task chain to take poses")
    placed = frame_pose(mission.built, frame)
    if placed is None:
        raise GoalRejected("unknown_frame", f"frame_id {frame!r} is not world or a link of the robot description "
                                            "(<chain>_base, <chain>_link_<k>)")
    scene = mission.scene
    inverse = scene.chain(chain).inverse
    if inverse is None:
        raise GoalRejected("malformed", f"task chain {chain!r} has no inverse map to take poses")
    names = next(c.spec.variables for c in mission.scenario.chains if c.name == chain)
    part = scene.chain_slice(chain)
    current, revolute = scene.positions[part], scene.revolute_mask[part]
    base = inverse_transform(scene.base_pose(chain))
    rows = []
    for pose in poses:
        q = inverse(base @ placed @ pose)
        rows.append(np.where(revolute, current + wrap_angle(q - current), q))
    keep = [k for k, name in enumerate(names) if name in mission.primary]
    return TaskGoal(tuple(names[k] for k in keep), tuple(float(t) for t in times),
                    tuple(tuple(float(row[k]) for k in keep) for row in rows), generator or "linear_poly", start)


def check_goal(goal: TaskGoal, mission: GoalScene, last_tick: float | None) -> float:
    """The task time (s) ``goal`` starts at, or :class:`GoalRejected` with the first reason that refuses it.

    ``last_tick``: task time (s) of the last tick the mission ran (None before the first); a goal
    without a start begins at the next tick.
    """
    _check_form(goal)
    unknown = [v for v in goal.variables if v not in mission.variables]
    if unknown:
        raise GoalRejected("unknown_variable", f"{unknown} are not variables of scenario "
                                               f"{mission.scenario.spec.name!r}")
    not_primary = [v for v in goal.variables if v not in mission.primary]
    if not_primary:
        raise GoalRejected("not_imposed", f"{not_primary} are not imposed by the task now (primary: "
                                          f"{list(mission.primary)})")
    values = [goal.start] if goal.start is not None else []
    values += list(goal.times) + [p for row in goal.positions for p in row]
    if not all(math.isfinite(v) for v in values):
        raise GoalRejected("not_finite", "start, times and positions must be finite numbers")
    step = mission.step
    next_tick = 0.0 if last_tick is None else last_tick + step
    start = next_tick if goal.start is None else goal.start
    if start < next_tick - 1e-9:
        raise GoalRejected("in_the_past", f"start {start:.9g} s is before the mission's next tick "
                                          f"(t = {next_tick:.9g} s)")
    _check_times(goal)
    time = mission.scenario.spec.time
    end, last = start + goal.duration, (tick_count(time.duration, time.step) - 1) * time.step
    if end > last + 1e-9:
        raise GoalRejected("after_the_run", f"the goal ends at t = {end:.9g} s, after the mission's last tick "
                                            f"(t = {last:.9g} s)")
    for number, row in enumerate(goal.positions, start=1):
        problem = reach_problem(mission, dict(zip(goal.variables, row)))
        if problem:
            raise GoalRejected("out_of_reach", f"waypoint {number} of {len(goal.positions)}: {problem}")
    return start


def _check_form(goal: TaskGoal) -> None:
    """Names and generator (``malformed``)."""
    if len(set(goal.variables)) != len(goal.variables):
        raise GoalRejected("malformed", f"variables {list(goal.variables)} name a variable twice")
    if goal.generator not in GOAL_GENERATORS:
        raise GoalRejected("malformed", f"generator {goal.generator!r} is not one of {list(GOAL_GENERATORS)}")


def _check_times(goal: TaskGoal) -> None:
    """Waypoint times positive and strictly increasing (``malformed``)."""
    previous = 0.0
    for time in goal.times:
        if time <= previous:
            raise GoalRejected("malformed", f"times {list(goal.times)} must be positive and strictly increasing")
        previous = time


def reach_problem(mission: GoalScene, final: Mapping[str, float]) -> str:
    """Why the scene cannot hold the waypoint ``final`` (scenario names, m or rad), '' when it can.

    Sets ``final`` on the mission's scene, closes every circuit over the free variables (those the
    model in force leaves secondary, and the hardware variables an operating state can free), checks
    the limits of the goal's and the solved variables, and puts the scene back as it was.
    """
    scene, columns = mission.scene, {v: k for k, v in enumerate(mission.variables)}
    infos = scene.variable_info
    for name, value in final.items():
        info = infos[columns[name]]
        if not info.lower <= value <= info.upper:
            return f"{name} = {value:.9g} is beyond its limits [{info.lower:.9g}, {info.upper:.9g}]"
    free = sorted(columns[v] for v in mission.movable_variables() if v not in final)
    saved = scene.positions
    try:
        scene.set_position_values(np.array([columns[v] for v in final], dtype=int),
                                  np.array(list(final.values()), dtype=float))
        residual = close_circuits(scene, np.array(free, dtype=int))
        solved = scene.positions
    finally:
        scene.set_positions(saved)
    if residual > CLOSURE_TOLERANCE:
        return (f"the circuits do not close at {dict(final)} (max closure error {residual:.3g} m or rad, solved "
                f"from the current configuration over {len(free)} free variables)")
    for column in free:
        info = infos[column]
        if not info.lower <= solved[column] <= info.upper:
            return (f"{mission.variables[column]} would be {solved[column]:.9g} there, beyond its limits "
                    f"[{info.lower:.9g}, {info.upper:.9g}]")
    return ""


def goal_generators(goal: TaskGoal, start: float,
                    reference: Mapping[str, TrajectorySample]) -> dict[str, TrajectoryGenerator]:
    """Each goal variable's generator: through ``reference`` (q_d at ``start``, s) at rest, then the goal's
    waypoints at ``start + t_j``."""
    times = [start] + [start + t for t in goal.times]
    out: dict[str, TrajectoryGenerator] = {}
    for column, variable in enumerate(goal.variables):
        positions = [reference[variable].position] + [row[column] for row in goal.positions]
        try:
            if goal.generator == "spline":
                out[variable] = Spline(times, positions)
            elif goal.generator == "sequence":
                out[variable] = SequenceGenerator.through_waypoints(times, positions)
            else:
                out[variable] = LinearPoly(times, positions)
        except TrajectoryError as error:
            raise GoalRejected("malformed", f"{variable}: {error}") from None
    return out


@dataclass
class GoalTracker:
    """A goal while it runs: its start and end (task time, s), the largest error seen and the last one."""

    goal: TaskGoal
    start: float
    end: float
    max_error: float = 0.0
    last_error: float = 0.0
    errors: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def delay(self, held: float) -> None:
        """The task was held ``held`` s while the goal ran: it ends that much later."""
        self.end += held

    def progress(self, t: float) -> float:
        """Share (0 … 1) of the goal's duration elapsed at ``t`` (s)."""
        return min(1.0, max(0.0, (t - self.start) / (self.end - self.start)))

    def observe(self, errors: np.ndarray) -> None:
        """The goal's task errors at a tick (m or rad, one per variable)."""
        self.errors = errors
        self.last_error = float(np.max(np.abs(errors))) if errors.size else 0.0
        self.max_error = max(self.max_error, self.last_error)

    def reached(self, t: float) -> bool:
        """True once the tick ``t`` (s) is at or after the goal's end."""
        return t >= self.end - 1e-9
