"""Guidance node: turns the task reference into a reference for every chain variable.

Parameter ``scenario``: the scene is built from the same file the mission
loads (the sub-chain geometry); the latched ``/uvms/active_chain`` says which
partition and revision apply. A chain whose variable names differ from the
scenario's is refused: diagnostic on ``/diagnostics`` and hold. A message
whose arrays hold more entries than the scene has variables is refused
before any work (a WARN; a refused task-reference sample holds its step). The first
chain is adopted as it arrives (there is nothing to switch from, and its
configuration, numpy's first lazy imports among it, is then not paid inside
the first tick); a new revision is adopted at the tick boundary whose samples
name it (lockstep), or at the next tick (realtime).

The node is an adapter: each message goes to
:class:`~uvms_core.guidance_scheduler.GuidanceScheduler`, which decides when a
step runs on :class:`~uvms_core.guidance_core.GuidanceCore`, and what it
returns is published or reported. Per tick (:mod:`uvms_core.lockstep`)
it takes ``q_a(t_k)`` from ``/uvms/joint_states`` and the q_d samples of step
k from ``/uvms/task_reference`` (uvms_msgs/TaskReference, each naming its
chain revision), integrates the step and publishes
``q_r(t_{k+1})`` on ``/uvms/reference_joint_states`` (every chain variable,
stamped ``t_k``) and ``/uvms/guidance_status``. A tick runs as soon as its
inputs are complete: in ``lockstep`` mode every step, in ``realtime`` mode
the newest one (the clock of a realtime run is whoever sends ``q_a``, the
bridge: a second free-running timer of the same rate would beat against it,
answering two ticks in one period and none in the next). In realtime,
joint states older than ``stale_timeout`` s, or task-reference samples still
missing ``stale_timeout`` s after the last solved tick, make guidance hold
the last safe reference (FLAG_HOLD | FLAG_STALE_INPUT) with a diagnostic: a
wall-time timer at ``rate`` Hz looks at every tick, and a staleness watchdog
(a timer of period ``stale_timeout`` restarted by every q_a, so it fires only
once the joint states are stale) sends the first hold ``stale_timeout`` s
after the last q_a. In lockstep, ``q_a(t_k)`` of a tick
already answered (the sim sends a tick again when its reference did not
come) gets the same ``q_r`` again. Each input is taken from its owner alone
(parameters ``active_chain_owner``, ``task_reference_owner``,
``joint_states_owner``; :mod:`uvms_ros.authority`): while a second publisher
is on one, nothing on it is taken. A planned reference that reaches a value
the scenario protects (``events[].protect``) goes out flagged
FLAG_GUARD_CROSSING, with an ERROR on ``/diagnostics`` once per such episode.
In lockstep, a tick waits for the first
active chain (latched, so it comes as soon as the mission is up); the sim's
timeout ends a run whose mission never publishes one. Parameter ``recorders``
(lockstep): how many recording subscriptions, besides the sim, the streams
and diagnostics wait for before their first message
(:class:`~uvms_ros.node_support.StartGate`).
"""

from __future__ import annotations

import time

from rclpy.clock import Clock, ClockType
from rclpy.timer import Timer
from sensor_msgs.msg import JointState
from uvms_msgs.msg import ActiveChain, GuidanceStatus, TaskReference

from uvms_core import guidance_core
from uvms_core.guidance_core import GuidanceCore, GuidanceInputError, TickOutcome
from uvms_core.guidance_scheduler import Action, GuidanceScheduler, ScheduledTick
from uvms_core.lockstep import NANOSECONDS_PER_SECOND, LockstepError, step_nanoseconds, tick_count
from uvms_core.messages import JOINT_STATE_ARRAYS, TASK_REFERENCE_ARRAYS, oversized, oversized_active_chain
from uvms_core.scenario import DEFAULT_SCENARIO, ScenarioError
from uvms_core.scenario.limits import variable_bound
from uvms_core.scene_builder import load_and_build
from uvms_ros import topics
from uvms_ros.authority import OwnedSubscription
from uvms_ros.definitions import DefinitionWatch
from uvms_ros.node_support import CountingNode, DiagnosticsReporter, StartGate, run_node
from uvms_ros.parameters import FINITE, NON_NEGATIVE, POSITIVE, SCENARIO, Bounds, NodeConfigurationError, declare


def _stamp_ns(msg: JointState) -> int:
    return msg.header.stamp.sec * NANOSECONDS_PER_SECOND + msg.header.stamp.nanosec


class GuidanceNode(CountingNode):
    """Per-tick screw-theory guidance over DDS; holds safely on bad, stale or missing input."""

    def __init__(self, cli_args: list[str] | None = None) -> None:
        """``cli_args``: this node's own ROS arguments (:class:`~uvms_ros.node_support.CountingNode`)."""
        super().__init__("uvms_guidance", "solver", cli_args=cli_args)
        built = load_and_build(declare(self, "scenario", DEFAULT_SCENARIO, SCENARIO))
        spec = built.scenario.spec
        self._variable_bound = variable_bound(spec)  # the longest array a suite message of this scene holds
        self._mode = declare(self, "mode", "lockstep", "lockstep: a tick as soon as q_a(t_k) and the task reference "
                             "of step k are in | realtime: a tick per wall-time timer period (rate)")
        if self._mode not in ("lockstep", "realtime"):
            raise NodeConfigurationError(f"mode must be 'lockstep' or 'realtime', got {self._mode!r}")
        self._stale_timeout = float(declare(self, "stale_timeout", 0.1, "s of wall time after which realtime inputs "
                                            "are stale: guidance holds with a diagnostic (realtime)", POSITIVE))
        rate = float(declare(self, "rate", 100.0, "Hz of the realtime watchdog timer: it holds a step whose "
                             "inputs are late (each step runs as soon as its inputs are in)",
                             Bounds("positive (Hz)", above_low=True)))
        max_rate = float(declare(self, "max_joint_rate", guidance_core.DEFAULT_MAX_RATE, "m/s or rad/s: a measured "
                                 "joint moving faster is a measurement fault (hold)",
                                 Bounds("a positive number (m/s or rad/s)", above_low=True, high=FINITE)))
        try:
            self._core = GuidanceCore.from_built(built, max_rate)
        except GuidanceInputError as error:
            raise NodeConfigurationError(str(error)) from None
        self._schedule = GuidanceScheduler(self._core, spec.time.step, tick_count(spec.time.duration, spec.time.step),
                                           self._stale_timeout, time.monotonic(),
                                           f"no active chain received on {topics.ACTIVE_CHAIN}")
        self._step_ns = step_nanoseconds(spec.time.step)
        self._last_message = ""
        self._answered: JointState | None = None  # the last q_r published (lockstep: sent again with its tick)
        self._crossed: tuple[str, ...] = ()  # guards whose protected value the last plan reached
        self._watchdog: Timer | None = None  # realtime: fires stale_timeout s after the last q_a
        self._reference_pub = self.create_publisher(JointState, topics.REFERENCE_JOINT_STATES, topics.stream_qos())
        self._status_pub = self.create_publisher(GuidanceStatus, topics.GUIDANCE_STATUS, topics.stream_qos())
        recorders = int(declare(self, "recorders", 0, "recording subscriptions, besides the sim, the streams and "
                                "diagnostics wait for before their first message (lockstep)", NON_NEGATIVE))
        # In lockstep, streams wait for the sim and the recorders to be matched; in realtime they never wait.
        self._gate = StartGate(self, [] if self._mode == "realtime" else
                               [(self._reference_pub, 1 + recorders), (self._status_pub, recorders),
                                (self.diagnostics.publisher, recorders)])
        self.diagnostics.gate = self._gate
        # Each input only from its owner: never a stranger's chain, samples or joints (uvms_ros.authority).
        for kind, topic, callback, qos in ((ActiveChain, topics.ACTIVE_CHAIN, self._on_chain, topics.latched_qos()),
                                           (TaskReference, topics.TASK_REFERENCE, self._on_task_reference,
                                            topics.live_stream_qos()),
                                           (JointState, topics.JOINT_STATES, self._on_joint_states,
                                            topics.live_stream_qos())):
            OwnedSubscription(self, self.diagnostics, kind, topic, callback, qos)
        DefinitionWatch(self, topics.ACTIVE_CHAIN, "added_chain_mounts as geometry_msgs/Pose[] (one per added chain)",
                        lambda text: self.diagnostics.report(DiagnosticsReporter.WARN, text))
        if self._mode == "realtime":
            # Wall-time timers: a realtime run may have no /clock. The watchdog is restarted by every q_a,
            # so it costs no callback while joint states keep coming and the first hold goes out
            # stale_timeout s after the last one, not up to a tick later.
            wall = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(1.0 / rate, self._realtime_tick, clock=wall)
            self._watchdog = self.create_timer(self._stale_timeout, self._staleness_watchdog, clock=wall)

    # ------------------------------------------------------------------ inputs
    def _on_chain(self, msg: ActiveChain) -> None:
        problem = oversized_active_chain(msg, self._variable_bound)
        if problem:
            self._report(f"{topics.ACTIVE_CHAIN} revision {msg.revision} refused: {problem}")
            return
        self._act(self._schedule.offer_chain(msg))
        self._input_tick()

    def _on_task_reference(self, msg: TaskReference) -> None:
        problem = oversized(msg, TASK_REFERENCE_ARRAYS, self._variable_bound)
        refused = (self._schedule.refuse_sample(_stamp_ns(msg), problem) if problem else
                   self._schedule.offer_sample(_stamp_ns(msg), msg.chain_revision, msg.name, msg.position,
                                               msg.velocity))
        if refused:
            self._report(refused)
        self._input_tick()

    def _on_joint_states(self, msg: JointState) -> None:
        problem = oversized(msg, JOINT_STATE_ARRAYS, self._variable_bound)
        if problem:
            self._report(f"{topics.JOINT_STATES} refused: {problem}")
            return
        if self._mode == "lockstep" and self._answered is not None and _stamp_ns(msg) == _stamp_ns(self._answered):
            # The sim sent the tick again: the reference did not reach it (lost, or not taken while a foreign
            # publisher was on the topic). The same q_r goes out again; the step is not integrated twice.
            self._gate.publish(self._reference_pub, self._answered)
            return
        self._schedule.offer_joint_states(_stamp_ns(msg), msg.name, msg.position, time.monotonic())
        if self._watchdog is not None:
            self._watchdog.reset()
        self._input_tick()

    # ------------------------------------------------------------------ ticks
    def _input_tick(self) -> None:
        """On every input, step k as soon as its inputs are complete: in lockstep every step
        (:meth:`GuidanceScheduler.lockstep_tick`), in realtime the newest one
        (:meth:`GuidanceScheduler.realtime_tick`), so that a realtime tick follows the clock of the run
        (the q_a it is sent) instead of beating against a second timer of the same rate."""
        if self._mode == "lockstep":
            self._act(self._schedule.lockstep_tick(time.monotonic()))
        else:
            self._realtime_tick()

    def _realtime_tick(self) -> None:
        """Input or timer tick: solve the newest step, or hold when its inputs are stale or missing."""
        self._act(self._schedule.realtime_tick(time.monotonic()))

    def _staleness_watchdog(self) -> None:
        """Between timer ticks: the first hold as soon as the joint states turn stale."""
        self._act(self._schedule.staleness_check(time.monotonic()))

    def _act(self, actions: list[Action]) -> None:
        """Log or report each chain verdict and publish each scheduled tick, in order."""
        for action in actions:
            if isinstance(action, ScheduledTick):
                self._publish(action.k, action.outcome, action.episode)
            elif action.problem:
                self._report(action.problem)
            else:
                self.get_logger().info(f"active chain revision {action.revision} of {action.scenario_name!r} "
                                       "adopted")

    def _publish(self, k: int, outcome: TickOutcome, episode: str = "") -> None:
        """Publish tick k's ``q_r`` and status; a hold also reports ``episode`` (default: its message).

        A hold whose message changes every tick (the age of stale joint states,
        the time of a missing sample) names its episode in a text that does
        not, so that the WARN goes out once per episode: a stale spell once
        logged and published a WARN every tick, 200 a second at 200 Hz (a
        run whose output nobody read then filled the pipe and blocked
        guidance in a log line).
        """
        stamp_sec, stamp_nanosec = divmod(k * self._step_ns, NANOSECONDS_PER_SECOND)
        reference = JointState(name=outcome.names, position=outcome.positions, velocity=outcome.velocities)
        reference.header.stamp.sec, reference.header.stamp.nanosec = stamp_sec, stamp_nanosec
        self._gate.publish(self._reference_pub, reference)
        self._answered = reference
        status = GuidanceStatus(
            chain_revision=self._core.config.revision if self._core.config else 0,
            solve_time=outcome.solve_time, condition_number=outcome.condition_number, rank=outcome.rank,
            closure_residual=outcome.closure_residual, velocity_residual=outcome.velocity_residual,
            task_error=outcome.task_error, damping=outcome.damping, flags=outcome.flags, message=outcome.message)
        status.header.stamp = reference.header.stamp
        self._gate.publish(self._status_pub, status)
        if outcome.held:
            self._report(episode or outcome.message)
        else:
            self._last_message = ""
        if outcome.crossed != self._crossed:  # an ERROR once per crossing episode, not per tick
            self._crossed = outcome.crossed
            if outcome.crossed:
                self.diagnostics.report(DiagnosticsReporter.ERROR, f"tick {k}: {outcome.message}")

    def _report(self, message: str) -> None:
        """A WARN diagnostic when the reason to hold or refuse changes (not once per tick)."""
        if message != self._last_message:
            self._last_message = message
            self.diagnostics.report(DiagnosticsReporter.WARN, message)


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_guidance guidance_node``."""
    run_node(GuidanceNode, "uvms_guidance", (ScenarioError, LockstepError, NodeConfigurationError), args)
