"""The mission's task action ``uvms/execute_task`` (``uvms_msgs/action/ExecuteTask``): goals sent at run time.

A goal request is checked at once (:func:`~uvms_mission.task_goal.check_goal`
on the model in force and the mission's last tick) and rejected with its
reason as a WARN on ``/diagnostics`` (values ``rejection``, ``variables``), or
accepted. An accepted goal starts at the first tick at or after its start
(the next tick when it has none), checked again there; the newest goal due at
a tick starts and every other one running or due is finished as
``preempted`` (status ABORTED). A cancel applies at the next tick: the task
holds smoothly (:meth:`MissionSupervisor.cancel_goal
<uvms_mission.mission_core.MissionSupervisor.cancel_goal>`) and the goal ends
``canceled``. The running goal gets feedback every ``feedback_period`` s of
task time and at its end: progress, ``q_d − q_a`` of its variables measured
from the joint states, and every system's operating state. It ends at the
first tick at or after its last waypoint (later by any operator hold):
``succeeded`` when its final error is within the scenario's ``bounds.task``,
else ``aborted``. Goals still open when the mission stops or the run ends,
and any accepted after, are ``aborted`` with the reason. Each start and end
is one status on ``/diagnostics`` (values ``goal``: started or the outcome,
``goal_id``), so the bag holds every goal's history.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.node import Node
from rclpy.task import Future
from uvms_msgs.action import ExecuteTask
from uvms_msgs.msg import SystemOperatingState

from uvms_core.poses import PoseError, matrix_from_pose
from uvms_mission.mission_core import MissionSupervisor
from uvms_mission.task_goal import GoalRejected, GoalTracker, TaskGoal, check_goal, pose_goal
from uvms_ros import topics
from uvms_ros.conversions import stamp_nanoseconds, time_message
from uvms_ros.node_support import DiagnosticsReporter

NANOSECONDS_PER_SECOND = 1_000_000_000


@dataclass
class _Goal:
    """An accepted goal: its handle, its form, the future its execute callback waits on, and its
    tracker once it runs."""

    handle: ServerGoalHandle
    goal: TaskGoal
    done: Future = field(default_factory=Future)
    tracker: GoalTracker | None = None
    next_feedback: float = 0.0


def goal_from_request(request: ExecuteTask.Goal, mission: MissionSupervisor) -> TaskGoal:
    """The library form of an action goal: variables and positions, or poses in ``frame_id``
    (:func:`~uvms_mission.task_goal.pose_goal`, on ``mission``'s scene now); a zero ``start`` stamp is
    the next tick. :class:`GoalRejected` for a malformed goal."""
    start_ns = stamp_nanoseconds(request.start)
    start = start_ns / NANOSECONDS_PER_SECOND if start_ns else None
    if not request.poses:
        return TaskGoal.from_flat(list(request.variables), list(request.times), list(request.positions),
                                  request.generator, start)
    if request.variables or request.positions:
        raise GoalRejected("malformed", "a goal gives variables and positions, or poses, not both")
    numbers = [value for pose in request.poses for value in (
        pose.position.x, pose.position.y, pose.position.z,
        pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w)]
    if not all(math.isfinite(value) for value in numbers):
        raise GoalRejected("not_finite", "poses must hold finite numbers")
    try:
        poses = [matrix_from_pose(pose) for pose in request.poses]
    except PoseError as error:
        raise GoalRejected("malformed", str(error)) from None
    return pose_goal(mission, request.frame_id, list(request.times), poses, request.generator, start)


def _goal_id(entry: _Goal) -> str:
    """The goal's UUID in hex, as ``ros2 action`` prints it."""
    return bytes(entry.handle.goal_id.uuid).hex()


class TaskGoalServer:
    """The action server of one mission node; the node calls :meth:`before_tick` and :meth:`after_tick`
    at every tick, :meth:`on_resume` when an operator resume ends a hold, :meth:`abort_all` when it stops.

    Args:
        node: the mission node.
        mission: its supervisor.
        diagnostics: where rejections are reported.
        system_states: every system's operating state now, for the feedback.
        feedback_period: task time (s) between two feedback messages of the running goal.
    """

    def __init__(self, node: Node, mission: MissionSupervisor, diagnostics: DiagnosticsReporter,
                 system_states: Callable[[], list[SystemOperatingState]], feedback_period: float) -> None:
        self._mission = mission
        self._diagnostics = diagnostics
        self._system_states = system_states
        self._feedback_period = feedback_period
        self._last_tick: float | None = None
        self._due: list[_Goal] = []          # accepted, not started yet (oldest first)
        self._running: _Goal | None = None
        self._closed = ""                    # why no goal can run any more (the mission stopped, the run ended)
        self._server = ActionServer(node, ExecuteTask, topics.EXECUTE_TASK_ACTION, self._execute,
                                    goal_callback=self._on_request,
                                    cancel_callback=lambda _: CancelResponse.ACCEPT)

    def _on_request(self, request: ExecuteTask.Goal) -> GoalResponse:
        """Accept a goal that passes :func:`check_goal` now, else reject it with the reason on /diagnostics."""
        try:
            check_goal(goal_from_request(request, self._mission), self._mission, self._last_tick)
        except GoalRejected as rejected:
            self._diagnostics.report(DiagnosticsReporter.WARN, f"task goal rejected ({rejected})",
                                     {"rejection": rejected.rejection, "variables": " ".join(request.variables)})
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    async def _execute(self, handle: ServerGoalHandle) -> ExecuteTask.Result:
        """Queue an accepted goal for its tick; the result is set when it ends."""
        entry = _Goal(handle, goal_from_request(handle.request, self._mission))
        if self._closed:
            self._finish(entry, "aborted", self._closed)
        else:
            self._due.append(entry)
        result: ExecuteTask.Result = await entry.done
        return result

    @property
    def running(self) -> bool:
        """True while a goal runs."""
        return self._running is not None

    def before_tick(self, t: float) -> bool:
        """Cancels and starts due at tick ``t`` (s), before the guards run; True when the task changed."""
        changed = False
        running = self._running
        if running is not None and running.handle.is_cancel_requested:
            self._mission.cancel_goal(running.goal, t)
            self._finish(running, "canceled", f"canceled at t = {t:.9g} s: the task holds where it stopped")
            changed = True
        for entry in [e for e in self._due if e.handle.is_cancel_requested]:
            self._due.remove(entry)
            self._finish(entry, "canceled", f"canceled at t = {t:.9g} s before it started")
        due = [e for e in self._due if e.goal.start is None or e.goal.start <= t + 1e-9]
        if due:
            newest = due[-1]
            for entry in due:
                self._due.remove(entry)
            for entry in due[:-1]:
                self._finish(entry, "preempted", f"preempted at t = {t:.9g} s by a newer goal, before it started")
            try:
                tracker = self._mission.start_goal(newest.goal, t)
            except GoalRejected as rejected:
                self._finish(newest, "aborted", f"refused at its start t = {t:.9g} s ({rejected})")
                return changed
            if self._running is not None:
                self._finish(self._running, "preempted", f"preempted at t = {t:.9g} s by a newer goal")
            newest.tracker, newest.next_feedback = tracker, t
            self._running = newest
            self._diagnostics.report(DiagnosticsReporter.OK, f"t = {t:.9g} s: task goal {_goal_id(newest)} started "
                                     f"({' '.join(newest.goal.variables)}, {newest.goal.duration:.9g} s)",
                                     {"goal": "started", "goal_id": _goal_id(newest)})
            changed = True
        return changed

    def after_tick(self, t: float) -> None:
        """Feedback and end of the running goal at tick ``t`` (s), on the scene of the measured joints."""
        self._last_tick = t
        running = self._running
        if running is None or running.tracker is None:
            return
        lost = [v for v in running.goal.variables if v not in self._mission.primary]
        if lost:
            self._finish(running, "aborted", f"at t = {t:.9g} s {lost} are no longer imposed by the task (the "
                                             "operating states changed the partition)")
            return
        tracker = running.tracker
        tracker.observe(self._mission.task_errors(list(running.goal.variables), t))
        reached = tracker.reached(t)
        if reached or t >= running.next_feedback - 1e-9:
            running.next_feedback = t + self._feedback_period
            running.handle.publish_feedback(ExecuteTask.Feedback(
                stamp=time_message(round(t * NANOSECONDS_PER_SECOND)), progress=tracker.progress(t),
                variables=list(running.goal.variables), error=tracker.errors.tolist(),
                systems=self._system_states()))
        if reached:
            bound = self._mission.scenario.spec.bounds.task
            if tracker.last_error <= bound:
                self._finish(running, "succeeded", f"reached at t = {t:.9g} s")
            else:
                self._finish(running, "aborted", f"ended at t = {t:.9g} s with a task error of "
                                                 f"{tracker.last_error:.3g}, above the scenario's bound {bound:g}")

    def on_resume(self, held: float) -> None:
        """An operator hold of ``held`` s ended: the running goal ends that much later."""
        if self._running is not None and self._running.tracker is not None:
            self._running.tracker.delay(held)

    def abort_all(self, reason: str) -> None:
        """End every open goal, and abort any accepted later, as ``aborted`` with ``reason`` (the mission
        stopped, the run ended)."""
        self._closed = reason
        for entry in [*self._due, *([self._running] if self._running is not None else [])]:
            self._finish(entry, "aborted", reason)
        self._due.clear()

    def _finish(self, entry: _Goal, outcome: str, message: str) -> None:
        """End ``entry`` with ``outcome`` (the action status follows it) and its result."""
        tracker = entry.tracker
        result = ExecuteTask.Result(outcome=outcome, message=message,
                                    final_error=tracker.last_error if tracker else 0.0,
                                    max_error=tracker.max_error if tracker else 0.0)
        level = DiagnosticsReporter.WARN if outcome == "aborted" else DiagnosticsReporter.OK
        self._diagnostics.report(level, f"task goal {_goal_id(entry)} {outcome}: {message} (final error "
                                 f"{result.final_error:.3g}, max {result.max_error:.3g})",
                                 {"goal": outcome, "goal_id": _goal_id(entry)})
        if outcome == "succeeded":
            entry.handle.succeed()
        elif outcome == "canceled":
            entry.handle.canceled()
        else:
            entry.handle.abort()
        entry.done.set_result(result)
        if entry is self._running:
            self._running = None
