"""Bridge node: the suite's references to a real vehicle and arm controller, their feedback back.

Parameters: ``scenario`` (as every node of the suite), the mapping of
:mod:`uvms_bridge.config` (frames, units, joint names, topics), validated at
start: a wrong frame convention, a missing joint or an unknown parameter ends
the node with one fatal line naming the file, line, parameter and reason
(exit code 2, :func:`~uvms_ros.node_support.run_node`).

Suite side (topics and QoS of :mod:`uvms_ros.topics`):

- subscribes ``/uvms/reference_joint_states`` (guidance's ``q_r``, scenario
  names) and publishes, per reference, the setpoints of every mapped chain
  (:class:`~uvms_bridge.mapping.BridgeMapping`). A reference is forwarded
  only from the owner (``reference_joint_states_owner``, default guidance;
  :mod:`uvms_ros.authority`), once the clock has started (on fresh
  feedback), and when it is stamped within the clock window:
  at most ``reference_window`` s of task time behind the newest ``q_a``
  published, not ahead of it (else a WARN, once per reason);
- ``command_rate`` (Hz, 0 = every reference): at most that many command rounds
  per second, each from the newest reference (guidance at 500 Hz, MAVROS
  setpoints at 50-100 Hz);
- publishes ``/uvms/joint_states`` (``q_a``, the scenario's hardware
  variables, m and rad) every scenario step Δt of wall time, stamped
  ``t_k = k Δt`` with k counting published ticks (so the mission gets every
  tick, as from the sim). It is the clock of a realtime run: it starts once
  ``expected_subscribers`` subscriptions (mission, guidance) match and every
  feedback stream is fresh, and it *pauses* (publishes nothing, task time
  stops) while any stream is older than its ``feedback_timeout``: guidance
  then holds after its ``stale_timeout`` (FLAG_HOLD | FLAG_STALE_INPUT). After
  the scenario's last step it keeps publishing ``q_a(t_N)``;
- a bridge restarted mid-run *resumes* task time instead of starting again at
  t = 0, which the live mission would ignore (it is past that tick): it reads
  ``/uvms/task_reference`` transient_local, so on matching the mission it
  gets the samples the mission's writer keeps, and when the newest is
  ``t_{m+1}`` (the mission's answer to ``q_a(t_m)``) its clock goes on at
  tick m + 1, with a WARN. A sample later than the next tick, arriving after
  the clock started, moves the clock forward the same way (the kept samples
  came after the start);
- with ``guidance_topic`` set (e.g. ``/uvms/joint_states_sequenced``, and
  guidance started with ``-r /uvms/joint_states:=/uvms/joint_states_sequenced``)
  it also publishes each ``q_a(t_k)`` there, but only once the mission's
  task-reference sample of ``t_{k+1}`` has arrived on ``/uvms/task_reference``;
  while the mission has not answered, the clock waits (the next tick is not
  published; ``q_a(t_k)`` is sent again every :data:`MISSION_SILENCE` s), so a
  slow mission slows task time instead of starving guidance.
  Without it, guidance's realtime timer often sees ``q_a(t_k)`` before the
  mission's answer to it and publishes a hold (FLAG_HOLD | FLAG_STALE_INPUT,
  "no task reference at t = ...") for that tick before solving it at its next
  timer tick.

Controller side (reliable, volatile, keep last ``qos.command_depth`` for
commands; ``qos.feedback_reliability`` (best effort by default, which also
matches reliable publishers), keep last 10 for feedback):

- vehicles: ``setpoint: raw`` one ``mavros_msgs/PositionTarget`` on
  ``setpoint_topic`` (position, velocity, yaw, yaw rate: ArduSub's
  position-with-velocity submode, :mod:`uvms_bridge.ardusub`), or
  ``setpoint: separate`` ``geometry_msgs/PoseStamped`` on ``pose_topic`` and
  ``geometry_msgs/TwistStamped`` on ``twist_topic`` (stamped with the node's
  clock); feedback ``nav_msgs/Odometry`` on ``odometry_topic``. A raw vehicle
  whose scenario plans pitch or roll gets one WARN (start-up log and
  ``/diagnostics``), :mod:`uvms_bridge.attitude`;
- arms: ``trajectory_msgs/JointTrajectory`` on ``trajectory_topic`` (one
  point, ``time_from_start`` later, header stamp 0 = start at once, as
  joint_trajectory_controller reads it), ``std_msgs/Float64MultiArray`` on
  ``forward_topic`` (positions in ``joint_names`` order, as
  forward_command_controller expects), feedback ``sensor_msgs/JointState`` on
  ``joint_states_topic`` (matched by joint name).

Feedback in wrong frames or without a mapped joint is refused (WARN on
``/diagnostics``) and does not refresh its stream, so a persistent mismatch
pauses the clock and guidance holds. A reference whose arrays hold more
entries than the scene has variables is refused before any work (WARN).
"""

from __future__ import annotations

import sys
import time
from typing import Callable, Sequence

from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState
from uvms_msgs.msg import TaskReference

from uvms_bridge.attitude import AttitudeWatch
from uvms_bridge.config import (
    BridgeConfigError,
    CommandLineSource,
    hardware_chains,
    parameter_sources,
    parse_bridge_config,
    read_params_file,
)
from uvms_bridge.controller_side import CommandPublishers, FeedbackStream, command_qos, feedback_qos
from uvms_bridge.mapping import ArmMapping, BridgeMapping, FeedbackError, ReferenceMappingError, VehicleMapping
from uvms_core.lockstep import NANOSECONDS_PER_SECOND, LockstepError, step_nanoseconds, tick_count
from uvms_core.messages import JOINT_STATE_ARRAYS, oversized
from uvms_core.scenario.limits import variable_bound
from uvms_ros import topics
from uvms_ros.authority import OwnedSubscription
from uvms_ros.node_support import DiagnosticsReporter, run_node
from uvms_ros.parameters import NON_NEGATIVE, SCENARIO, Bounds, NodeConfigurationError, declare

NODE = "uvms_bridge"
MISSION_SILENCE = 1.0  # s of wall time without the mission's answer before a WARN (sequenced mode)


def stamp_seconds(msg: JointState) -> float:
    """The header stamp of ``msg`` in s."""
    return msg.header.stamp.sec + msg.header.stamp.nanosec / NANOSECONDS_PER_SECOND


class BridgeNode(Node):
    """Thin ROS wrapper of :class:`~uvms_bridge.mapping.BridgeMapping` and the realtime tick source."""

    def __init__(self, argv: Sequence[str] | None = None, cli_args: list[str] | None = None) -> None:
        """``argv``: the command line whose ``--params-file`` files and ``-p`` overrides the parameters are
        read and checked from (default ``sys.argv``); ``cli_args``: this node's own ROS arguments, when it
        shares its process with other nodes (``uvms_bringup realtime_container``)."""
        super().__init__(NODE, cli_args=cli_args, automatically_declare_parameters_from_overrides=True)
        from uvms_core.scenario import DEFAULT_SCENARIO
        from uvms_core.scene_builder import load_and_build

        params = {name: p.value for name, p in self.get_parameters_by_prefix("").items()}
        files, cli = parameter_sources(sys.argv if argv is None else argv)
        source = CommandLineSource([read_params_file(f) for f in files], cli)
        # The node's own parameters: one that is set is declared already (as every override), declare() describes it.
        scenario = declare(self, "scenario", DEFAULT_SCENARIO, SCENARIO)
        self._expected_subscribers = int(declare(self, "expected_subscribers", 2, "the clock starts once "
                                                 "/uvms/joint_states has this many subscriptions (mission, guidance)",
                                                 NON_NEGATIVE))
        self._start_delay = float(declare(self, "start_delay", 0.5, "s between everything ready (subscribers, "
                                          "fresh feedback) and t = 0", NON_NEGATIVE))
        guidance_topic = str(declare(self, "guidance_topic", "", "topic where guidance gets q_a(t_k) once the "
                                     "mission answered the tick; empty: guidance reads /uvms/joint_states"))
        command_rate = float(declare(self, "command_rate", 0.0, "Hz: command rounds per second at most; 0: one per "
                                     "reference", Bounds("0 (every reference) or a rate in Hz")))
        self._command_period = 1.0 / command_rate if command_rate > 0 else 0.0
        window = float(declare(self, "reference_window", 0.5, "s of task time a reference's stamp may lag the newest "
                               "q_a this bridge published; an older one, or one of a tick not published yet, is not "
                               "forwarded", Bounds("a positive time in s", above_low=True)))
        self._window_ns = round(window * NANOSECONDS_PER_SECOND)
        self._newest_tick_ns = -1  # stamp of the newest q_a published (-1: none yet)
        self._last_command = -float("inf")
        built = load_and_build(scenario)
        spec = built.scenario.spec
        self._variable_bound = variable_bound(spec)  # the longest array a suite message of this scene holds
        self._config = parse_bridge_config(params, hardware_chains(built.scenario, built.positions()), source)
        self._mapping = BridgeMapping(self._config)
        self._step_ns = step_nanoseconds(spec.time.step)
        self._ticks = tick_count(spec.time.duration, spec.time.step)
        self._k = 0
        self._started = False
        self._ready_since: float | None = None
        self._paused = False
        self._ended = False
        self._last_problem = ""
        self._diagnostics = DiagnosticsReporter(self, "mapping")
        self._state_pub = self.create_publisher(JointState, topics.JOINT_STATES, topics.stream_qos())
        # Optional sequencing (see the module docstring): q_a(t_k) reaches guidance only once the
        # mission has published the task reference of step k.
        self._guidance_pub = self.create_publisher(JointState, guidance_topic, topics.stream_qos()) \
            if guidance_topic else None
        self._pending: JointState | None = None
        self._pending_since = 0.0
        self._mission_silent = False
        self._pending_needs_ns = 0
        self._newest_sample_ns = -1
        # Both only from their owners, the mission and the guidance this bridge runs with (uvms_ros.authority).
        # transient_local: a restarted bridge gets the mission's kept samples and resumes after the newest
        OwnedSubscription(self, self._diagnostics, TaskReference, topics.TASK_REFERENCE, self._on_task_reference,
                          topics.stream_qos())
        OwnedSubscription(self, self._diagnostics, JointState, topics.REFERENCE_JOINT_STATES, self._on_reference,
                          topics.live_stream_qos())
        qos_out, qos_in = command_qos(self._config.command_depth), feedback_qos(self._config.feedback_reliability)
        self._commands = CommandPublishers(self, self._mapping, qos_out)
        self._streams: list[FeedbackStream] = []
        for vehicle in self._mapping.vehicles:
            c = vehicle.config
            stream = FeedbackStream(c.odometry_topic, c.feedback_timeout, list(c.initial), [0.0] * len(c.initial))
            self._streams.append(stream)
            self.create_subscription(Odometry, c.odometry_topic,
                                     self._odometry_callback(vehicle, stream), qos_in)
        for arm in self._mapping.arms:
            c = arm.config
            stream = FeedbackStream(c.joint_states_topic, c.feedback_timeout, list(c.initial), [0.0] * len(c.initial))
            self._streams.append(stream)
            self.create_subscription(JointState, c.joint_states_topic,
                                     self._joint_state_callback(arm, stream), qos_in)
        self._names = self._mapping.variables
        self._timer = self.create_timer(spec.time.step, self._tick)
        self.get_logger().info(
            f"scenario {spec.name!r}: ticks of {spec.time.step} s; vehicles "
            f"{[v.config.chain for v in self._mapping.vehicles]}, arms {[a.config.chain for a in self._mapping.arms]}; "
            f"waiting for feedback on {[s.topic for s in self._streams]}, {self._expected_subscribers} "
            f"subscription(s) on {topics.JOINT_STATES}"
            + (f" and guidance on {guidance_topic} (run it with -r {topics.JOINT_STATES}:={guidance_topic})"
               if guidance_topic else ""))
        self._attitude = AttitudeWatch(self._config.vehicles)
        for warning in self._attitude.at_start(spec.task):
            self._diagnostics.report(DiagnosticsReporter.WARN, warning)

    # ------------------------------------------------------------------ feedback
    def _odometry_callback(self, vehicle: VehicleMapping, stream: FeedbackStream) -> Callable[[Odometry], None]:
        def on_odometry(msg: Odometry) -> None:
            p, o = msg.pose.pose.position, msg.pose.pose.orientation
            v, w = msg.twist.twist.linear, msg.twist.twist.angular
            try:
                stream.positions, stream.velocities = vehicle.from_odometry(
                    msg.header.frame_id, msg.child_frame_id, (p.x, p.y, p.z), (o.x, o.y, o.z, o.w),
                    (v.x, v.y, v.z), (w.x, w.y, w.z), stream.positions)
            except FeedbackError as error:
                self._refuse(stream, str(error))
                return
            self._accept(stream)
        return on_odometry

    def _joint_state_callback(self, arm: ArmMapping, stream: FeedbackStream) -> Callable[[JointState], None]:
        def on_joint_states(msg: JointState) -> None:
            try:
                stream.positions, stream.velocities = arm.from_joint_state(msg.name, msg.position, msg.velocity)
            except FeedbackError as error:
                self._refuse(stream, str(error))
                return
            self._accept(stream)
        return on_joint_states

    def _accept(self, stream: FeedbackStream) -> None:
        stream.arrival = time.monotonic()
        stream.count += 1
        if stream.problem:
            stream.problem = ""
            self._diagnostics.report(DiagnosticsReporter.OK, f"feedback on {stream.topic} accepted again")

    def _refuse(self, stream: FeedbackStream, reason: str) -> None:
        if reason != stream.problem:
            stream.problem = reason
            self._diagnostics.report(DiagnosticsReporter.WARN, f"feedback refused: {reason}")

    # ------------------------------------------------------------------ clock: q_a(t_k)
    def _tick(self) -> None:
        now = time.monotonic()
        stale = [s for s in self._streams if s.age(now) > s.timeout]
        if not self._started:
            ready = (not stale and self._state_pub.get_subscription_count() >= self._expected_subscribers
                     and (self._guidance_pub is None or self._guidance_pub.get_subscription_count() >= 1))
            self._ready_since = (self._ready_since or now) if ready else None
            if ready and now - self._ready_since >= self._start_delay:
                self._started = True
                if not self._resume_after_mission():
                    self.get_logger().info("feedback fresh and suite subscribed: clock started at t = 0")
            else:
                return
        if stale:
            if not self._paused:
                self._paused = True
                ages = ", ".join(f"{s.topic} {s.age(now):.3f} s old (timeout {s.timeout} s)" for s in stale)
                self._diagnostics.report(DiagnosticsReporter.WARN, f"feedback stale: {ages}; {topics.JOINT_STATES} "
                                         f"paused at t = {self._k * self._step_ns / NANOSECONDS_PER_SECOND:.9g} s",
                                         {"stale_topics": ",".join(s.topic for s in stale)})
            return
        if self._paused:
            self._paused = False
            self._diagnostics.report(DiagnosticsReporter.OK, f"feedback fresh again: {topics.JOINT_STATES} resumed "
                                     f"at t = {self._k * self._step_ns / NANOSECONDS_PER_SECOND:.9g} s")
        state = JointState(name=self._names, position=[v for s in self._streams for v in s.positions],
                           velocity=[v for s in self._streams for v in s.velocities])
        if self._pending is not None:
            # Sequenced: the mission has not answered q_a(t_k) yet. Task time waits for it; guidance gets the
            # newest measurement when it does (or holds on stale input if the mission stays silent).
            state.header.stamp = self._pending.header.stamp
            self._pending = state
            if now - self._pending_since > MISSION_SILENCE:
                # Sent again every MISSION_SILENCE s: a mission that did not take it (restarted, or holding
                # while a second publisher was on the topic) answers it then.
                self._pending_since = now
                self._state_pub.publish(state)
                if not self._mission_silent:
                    self._mission_silent = True
                    self._diagnostics.report(DiagnosticsReporter.WARN, f"no task reference on "
                                             f"{topics.TASK_REFERENCE} answers q_a(t = {stamp_seconds(state):.9g} s)"
                                             f" for {MISSION_SILENCE} s: the clock waits, q_a sent again every "
                                             f"{MISSION_SILENCE} s (is uvms_mission running?)")
            return
        if self._mission_silent:
            self._mission_silent = False
            self._diagnostics.report(DiagnosticsReporter.OK, "the mission answers again")
        self._pending_since = now
        state.header.stamp.sec, state.header.stamp.nanosec = divmod(self._k * self._step_ns, NANOSECONDS_PER_SECOND)
        self._state_pub.publish(state)
        self._newest_tick_ns = self._k * self._step_ns
        if self._guidance_pub is not None:
            self._pending, self._pending_needs_ns = state, (self._k + 1) * self._step_ns
            if self._k >= self._ticks or self._newest_sample_ns >= self._pending_needs_ns:
                self._release()
        if self._k < self._ticks:
            self._k += 1
        elif not self._ended:
            self._ended = True
            self._diagnostics.report(DiagnosticsReporter.OK, f"scenario time ended after {self._ticks} ticks: "
                                     f"publishing q_a(t_N), controllers keep the last setpoints")

    def _on_task_reference(self, msg: TaskReference) -> None:
        """The mission answered a tick: release the pending q_a to guidance once step k's samples are out."""
        self._newest_sample_ns = max(self._newest_sample_ns,
                                     msg.header.stamp.sec * NANOSECONDS_PER_SECOND + msg.header.stamp.nanosec)
        if self._started and self._resume_after_mission():
            return
        if self._pending is not None and self._newest_sample_ns >= self._pending_needs_ns:
            self._release()

    def _resume_after_mission(self) -> bool:
        """Move the clock to the tick after the mission's newest answer when that is ahead of it; True if moved.

        The mission answers ``q_a(t_m)`` with the samples up to ``t_{m+1}``, so
        while this bridge keeps the run's time the newest sample is at most the
        next tick's, ``t_k``. A later one was written for a bridge before this
        one (this bridge restarted): task time goes on at tick
        ``newest // Δt``, and a ``q_a`` still waiting for an answer (an earlier
        tick, which the mission ignores) is dropped.
        """
        if self._newest_sample_ns <= self._k * self._step_ns:
            return False
        previous, self._k = self._k, min(self._newest_sample_ns // self._step_ns, self._ticks)
        self._pending = None
        self._diagnostics.report(
            DiagnosticsReporter.WARN, f"the mission has answered up to t = "
            f"{self._newest_sample_ns / NANOSECONDS_PER_SECOND:.9g} s: task time resumes at tick {self._k} "
            f"(t = {self._k * self._step_ns / NANOSECONDS_PER_SECOND:.9g} s), not at tick {previous} "
            f"(was the bridge restarted?)", {"resumed_tick": str(self._k)})
        return True

    def _release(self) -> None:
        self._guidance_pub.publish(self._pending)
        self._pending = None

    # ------------------------------------------------------------------ references → commands
    def _refusal(self, msg: JointState) -> str:
        """Why ``msg`` must not reach the controllers, or ``""``: the clock has not started (it starts on fresh
        feedback), or the stamp is outside the clock window (the last ``reference_window`` s up to the newest
        q_a). While the clock pauses on stale feedback, guidance's hold of the newest tick is forwarded."""
        if not self._started:
            return "reference refused: the bridge's clock has not started (waiting for fresh feedback)"
        stamp_ns = msg.header.stamp.sec * NANOSECONDS_PER_SECOND + msg.header.stamp.nanosec
        if not self._newest_tick_ns - self._window_ns <= stamp_ns <= self._newest_tick_ns:
            return (f"reference refused: stamped outside the bridge's clock window (the last "
                    f"{self._window_ns / NANOSECONDS_PER_SECOND:g} s of task time up to its newest q_a)")
        return ""

    def _on_reference(self, msg: JointState) -> None:
        problem = oversized(msg, JOINT_STATE_ARRAYS, self._variable_bound)
        if problem:  # refused before any work
            self._report(f"reference refused: {problem}")
            return
        now = time.monotonic()
        refusal = self._refusal(msg)
        if refusal:
            self._report(refusal)
            return
        if now - self._last_command < self._command_period:
            return  # command_rate: controllers get the newest reference at most that often
        self._last_command = now
        try:
            commands = self._mapping.commands(msg.name, msg.position, msg.velocity)
        except ReferenceMappingError as error:
            self._report(f"reference refused: {error}")
            return
        for warning in self._attitude.check(msg.name, msg.position):
            self._diagnostics.report(DiagnosticsReporter.WARN, warning)
        self._commands.publish(commands, self.get_clock().now().to_msg())
        self._last_problem = ""

    def _report(self, message: str) -> None:
        if message != self._last_problem:
            self._last_problem = message
            self._diagnostics.report(DiagnosticsReporter.WARN, message)


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_bridge bridge_node``."""
    from uvms_core.scenario import ScenarioError

    argv = sys.argv if args is None else args
    run_node(lambda: BridgeNode(argv), NODE, (BridgeConfigError, ScenarioError, LockstepError, NodeConfigurationError),
             args)
