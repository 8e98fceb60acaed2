"""Guidance node: turns the task reference into a reference for every chain variable.

Parameter ``scenario``: the scene is built from the same file the mission
loads (the sub-chain geometry); the latched ``/uvms/active_chain`` says which
partition and revision apply. A chain whose variable names differ from the
scenario's is refused: diagnostic on ``/diagnostics`` and hold. The first
chain is adopted as it arrives (there is nothing to switch from, and its
configuration, numpy's first lazy imports among it, is then not paid inside
the first tick); a new revision is adopted at the tick boundary whose samples
name it (lockstep), or at the next tick (realtime).

Per tick (:mod:`uvms_core.lockstep`, :class:`~uvms_core.guidance_core.GuidanceCore`)
it takes ``q_a(t_k)`` from ``/uvms/joint_states`` and the q_d samples of step
k from ``/uvms/task_reference`` (uvms_msgs/TaskReference, each naming its
chain revision), integrates the step and publishes
``q_r(t_{k+1})`` on ``/uvms/reference_joint_states`` (every chain variable,
stamped ``t_k``) and ``/uvms/guidance_status``. In ``lockstep`` mode a tick
runs as soon as its inputs are complete; in ``realtime`` mode a timer at
``rate`` Hz (wall time) runs it, and joint states older than
``stale_timeout`` s (checked :data:`STALENESS_CHECKS_PER_TICK` times per
tick), or task-reference samples still missing ``stale_timeout`` s after the
last solved tick, make guidance hold the last safe reference (FLAG_HOLD |
FLAG_STALE_INPUT) with a diagnostic. A planned reference that reaches a value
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
from sensor_msgs.msg import JointState
from uvms_msgs.msg import ActiveChain, GuidanceStatus, TaskReference

from uvms_core import guidance_core
from uvms_core.guidance_core import ChainConfig, GuidanceCore, GuidanceInputError, TickOutcome
from uvms_core.lockstep import (
    NANOSECONDS_PER_SECOND,
    LockstepError,
    ReferenceBuffer,
    seconds,
    stage_stamps,
    step_nanoseconds,
    tick_count,
)
from uvms_core.scenario import DEFAULT_SCENARIO, ScenarioError
from uvms_core.scene_builder import load_and_build
from uvms_ros import topics
from uvms_ros.node_support import CountingNode, DiagnosticsReporter, StartGate, run_node
from uvms_ros.parameters import FINITE, NON_NEGATIVE, POSITIVE, SCENARIO, Bounds, NodeConfigurationError, declare

STALENESS_CHECKS_PER_TICK = 4  # realtime: staleness looks per guidance tick


def _stamp_ns(msg: JointState) -> int:
    return msg.header.stamp.sec * NANOSECONDS_PER_SECOND + msg.header.stamp.nanosec


class GuidanceNode(CountingNode):
    """Per-tick screw-theory guidance over DDS; holds safely on bad, stale or missing input."""

    def __init__(self, cli_args: list[str] | None = None) -> None:
        """``cli_args``: this node's own ROS arguments (:class:`~uvms_ros.node_support.CountingNode`)."""
        super().__init__("uvms_guidance", "solver", cli_args=cli_args)
        built = load_and_build(declare(self, "scenario", DEFAULT_SCENARIO, SCENARIO))
        spec = built.scenario.spec
        self._mode = declare(self, "mode", "lockstep", "lockstep: a tick as soon as q_a(t_k) and the task reference "
                             "of step k are in | realtime: a tick per wall-time timer period (rate)")
        if self._mode not in ("lockstep", "realtime"):
            raise NodeConfigurationError(f"mode must be 'lockstep' or 'realtime', got {self._mode!r}")
        self._stale_timeout = float(declare(self, "stale_timeout", 0.1, "s of wall time after which realtime inputs "
                                            "are stale: guidance holds with a diagnostic (realtime)", POSITIVE))
        rate = float(declare(self, "rate", 100.0, "Hz of the realtime tick timer (realtime)",
                             Bounds("positive (Hz)", above_low=True)))
        max_rate = float(declare(self, "max_joint_rate", guidance_core.DEFAULT_MAX_RATE, "m/s or rad/s: a measured "
                                 "joint moving faster is a measurement fault (hold)",
                                 Bounds("a positive number (m/s or rad/s)", above_low=True, high=FINITE)))
        try:
            self._core = GuidanceCore.from_built(built, max_rate)
        except GuidanceInputError as error:
            raise NodeConfigurationError(str(error)) from None
        self._step = spec.time.step
        self._step_ns = step_nanoseconds(self._step)
        self._ticks = tick_count(spec.time.duration, self._step)
        self._samples = ReferenceBuffer()
        self._refused: set[int] = set()  # stamps (ns) of task-reference samples refused: their steps hold
        self._pending_chain: ActiveChain | None = None
        self._adopted_revision = 0  # revision of the last chain adopted or refused (0: none yet)
        self._chain_problem = f"no active chain received on {topics.ACTIVE_CHAIN}"
        self._actual: JointState | None = None
        self._actual_arrival = 0.0
        self._last_solved = time.monotonic()  # wall time of the last solved tick (realtime: how long samples lag)
        self._stale_reported = False  # realtime: a hold went out since the joint states turned stale
        self._answered = -1
        self._last_message = ""
        self._crossed: tuple[str, ...] = ()  # guards whose protected value the last plan reached
        self._chain_received = False
        self._reference_pub = self.create_publisher(JointState, topics.REFERENCE_JOINT_STATES, topics.stream_qos())
        self._status_pub = self.create_publisher(GuidanceStatus, topics.GUIDANCE_STATUS, topics.stream_qos())
        recorders = int(declare(self, "recorders", 0, "recording subscriptions, besides the sim, the streams and "
                                "diagnostics wait for before their first message (lockstep)", NON_NEGATIVE))
        # In lockstep, streams wait for the sim and the recorders to be matched; in realtime they never wait.
        self._gate = StartGate(self, [] if self._mode == "realtime" else
                               [(self._reference_pub, 1 + recorders), (self._status_pub, recorders),
                                (self.diagnostics.publisher, recorders)])
        self.diagnostics.gate = self._gate
        self.create_subscription(ActiveChain, topics.ACTIVE_CHAIN, self._on_chain, topics.latched_qos())
        self.create_subscription(TaskReference, topics.TASK_REFERENCE, self._on_task_reference,
                                 topics.live_stream_qos())
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint_states, topics.live_stream_qos())
        if self._mode == "realtime":
            # Wall-time timers: a realtime run may have no /clock. The staleness watchdog looks
            # STALENESS_CHECKS_PER_TICK times per tick, so a hold goes out at most that fraction of a
            # tick after the joint states turn stale, not up to a whole tick later.
            wall = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(1.0 / rate, self._realtime_tick, clock=wall)
            self.create_timer(1.0 / (rate * STALENESS_CHECKS_PER_TICK), self._staleness_watchdog, clock=wall)

    # ------------------------------------------------------------------ inputs
    def _on_chain(self, msg: ActiveChain) -> None:
        self._pending_chain, self._chain_received = msg, True
        if self._adopted_revision == 0:
            self._adopt_chain()
        if self._mode == "lockstep":
            self._lockstep_tick()

    def _on_task_reference(self, msg: TaskReference) -> None:
        try:
            self._samples.add(_stamp_ns(msg), msg.chain_revision, msg.name, msg.position, msg.velocity)
        except LockstepError as error:
            self._report(f"task reference stamped {seconds(_stamp_ns(msg)):.9g} s refused: {error}")
            self._refused.add(_stamp_ns(msg))
        if self._mode == "lockstep":
            self._lockstep_tick()

    def _on_joint_states(self, msg: JointState) -> None:
        self._actual, self._actual_arrival, self._stale_reported = msg, time.monotonic(), False
        if self._mode == "lockstep":
            self._lockstep_tick()

    def _adopt_chain(self) -> None:
        """At a tick boundary: switch to the latest active chain, or hold with the reason it is refused."""
        msg, self._pending_chain = self._pending_chain, None
        self._adopted_revision = msg.revision
        try:
            self._core.configure(ChainConfig.from_message(msg))
            self._chain_problem = ""
            self.get_logger().info(f"active chain revision {msg.revision} of {msg.scenario_name!r} adopted")
        except (GuidanceInputError, LockstepError) as error:
            self._core.config = None
            self._chain_problem = f"active chain revision {msg.revision} refused: {error}"
            self._report(self._chain_problem)

    # ------------------------------------------------------------------ ticks
    def _tick_inputs_missing(self, k: int) -> list[int]:
        config = self._core.config
        stamps = stage_stamps(k, self._step_ns, self._core.method)
        return self._samples.missing(stamps, config.primary, config.revision) if config else []

    def _lockstep_tick(self) -> None:
        """Run tick k once ``q_a(t_k)``, step k's samples and the chain of their revision are in (once per tick).

        The revision of step k is that of its last stage sample, which the mission
        sends on ``q_a(t_k)``: a change of model at ``t_k`` comes with a new chain
        and all of step k's samples again.
        """
        if self._actual is None or not self._chain_received:
            return
        k = _stamp_ns(self._actual) // self._step_ns
        if k <= self._answered or k >= self._ticks:
            return
        stamps = stage_stamps(k, self._step_ns, self._core.method)
        if self._refused.intersection(stamps):
            self._run_tick(k)  # a sample of this step was refused: hold now, no valid one is coming
            return
        revision = self._samples.revision_at(stamps[-1])
        if revision is None:
            return  # the mission's samples are still on their way
        if revision != self._adopted_revision:
            if self._pending_chain is None or self._pending_chain.revision != revision:
                return  # the chain of this revision is still on its way
            self._adopt_chain()
        if self._tick_inputs_missing(k):
            return
        self._run_tick(k)

    def _realtime_tick(self) -> None:
        """Timer tick: solve the newest step, or hold when its inputs are stale or missing."""
        if self._actual is None:
            return
        if self._pending_chain is not None:
            self._adopt_chain()
        k = _stamp_ns(self._actual) // self._step_ns
        if self._hold_if_stale() or k <= self._answered or k >= self._ticks:
            return
        missing = self._tick_inputs_missing(k)
        if not missing:
            self._run_tick(k)
        elif time.monotonic() - self._last_solved > self._stale_timeout:
            # The mission answers q_a(t_k) after guidance sees it: wait for its samples, up to stale_timeout.
            self._publish(k, self._core.hold(f"no task reference at t = {seconds(missing[0]):.9g} s",
                                             guidance_core.FLAG_STALE_INPUT),
                          f"no task reference within stale_timeout ({self._stale_timeout} s): holding")

    def _hold_if_stale(self) -> bool:
        """Publish a hold when the joint states are older than ``stale_timeout``; True if they are."""
        age = time.monotonic() - self._actual_arrival
        if age <= self._stale_timeout:
            return False
        self._stale_reported = True
        self._publish(_stamp_ns(self._actual) // self._step_ns,
                      self._core.hold(f"joint states are {age:.3f} s old (> {self._stale_timeout} s)",
                                      guidance_core.FLAG_STALE_INPUT),
                      f"joint states older than stale_timeout ({self._stale_timeout} s): holding")
        return True

    def _staleness_watchdog(self) -> None:
        """Between timer ticks: the first hold as soon as the joint states turn stale."""
        if self._actual is not None and not self._stale_reported:
            self._hold_if_stale()

    def _run_tick(self, k: int) -> None:
        t_k = k * self._step_ns
        refused = sorted(self._refused.intersection(stage_stamps(k, self._step_ns, self._core.method)))
        if self._core.config is None:
            outcome = self._core.hold(self._chain_problem)
        elif refused:
            outcome = self._core.hold(f"the task reference stamped {seconds(refused[0]):.9g} s was refused",
                                      guidance_core.FLAG_INVALID_INPUT)
        else:
            outcome = self._core.step(seconds(t_k), self._step, self._actual.name, self._actual.position,
                                      self._samples.reference())
        self._samples.discard_before(t_k + self._step_ns)
        self._refused = {stamp for stamp in self._refused if stamp >= t_k + self._step_ns}
        self._answered = k
        self._last_solved = time.monotonic()
        self._publish(k, outcome)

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
