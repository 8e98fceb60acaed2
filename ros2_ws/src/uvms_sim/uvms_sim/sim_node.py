"""Simulated-vehicle node: stands in for thruster and arm hardware, and owns ``/clock``.

The plant holds the hardware joints of the scenario (every variable of its
non-virtual chains, scenario names) at their initial positions; faults of the
scenario lock joints at their time. Parameter ``plant`` (default: the
scenario's ``plant.model``) picks it:

- ``kinematic``: :class:`~uvms_sim.kinematic_plant.KinematicPlant`, the joints follow
  their references, optionally with first-order lags (``lag_joints``,
  ``lag_time_constants``) and rate limits (``rate_limit_joints``, ``rate_limits``);
- ``dynamic``: :class:`~uvms_sim.dynamics.plant.DynamicPlant`, vehicle and arm
  dynamics with hydrodynamics, thrusters and low-level controllers, with the
  scenario's ``plant`` parameters. Thruster saturation, joint torque limits and
  thruster failures are reported on ``/diagnostics`` when they start and end.

Modes (parameter ``mode``):

- ``lockstep`` (default): once its peers are matched (``expected_subscribers``
  subscriptions on ``/uvms/joint_states`` and on ``/clock``, and a publisher of
  ``/uvms/reference_joint_states``), the sim publishes ``/clock = t_k`` and
  ``q_a(t_k)`` and waits for the reference stamped ``t_k``
  (:class:`~uvms_core.lockstep.LockstepGate`); then it applies it, steps
  and publishes ``t_{k+1}``. No reference within ``reference_timeout`` s of
  wall time ends the run with an ERROR diagnostic and exit code 3. A tick
  after the first still waiting after ``resend_period`` s (default 0.5; 0:
  never) is sent again (a WARN diagnostic once per tick), so that a lost
  ``q_a(t_k)`` is made good and a mission or guidance restarted mid-run gets
  it and the run resumes.
- ``realtime``: one step per Δt of wall time, applying the latest reference.

A reference whose arrays hold more entries than the scene has variables is
refused before any work, with a WARN diagnostic.
References are taken from guidance alone (``reference_joint_states_owner``;
:mod:`uvms_ros.authority`): while a second publisher is on the topic the sim
takes none and does not step.

Diagnostics are stamped on the run's time base: in lockstep with the current
tick time ``t_k`` (the peers, on ``use_sim_time``, stamp theirs with the
``/clock`` the sim sends), in realtime with the node clock.

After the last step the sim publishes ``q_a(t_N)``, an OK diagnostic
``run complete`` with ticks, wall time and real-time factor, and exits 0:
that is how the main job knows the run has ended.
"""

from __future__ import annotations

import math
import time

from builtin_interfaces.msg import Time
from rclpy.clock import ROSClock
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.time_source import TimeSource
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from uvms_core.lockstep import (
    NANOSECONDS_PER_SECOND,
    LockstepError,
    LockstepGate,
    seconds,
    step_nanoseconds,
    tick_count,
)
from uvms_core.messages import JOINT_STATE_ARRAYS, oversized
from uvms_core.scenario import DEFAULT_SCENARIO, ScenarioError
from uvms_core.scenario.limits import variable_bound
from uvms_core.scene_builder import load_and_build
from uvms_ros import topics
from uvms_ros.authority import OwnedSubscription
from uvms_ros.node_support import CountingNode, DiagnosticsReporter, run_node
from uvms_ros.parameters import FINITE, NON_NEGATIVE, POSITIVE, SCENARIO, Bounds, NodeConfigurationError, declare
from uvms_sim.dynamics.parameters import scenario_plant_parameters
from uvms_sim.dynamics.plant import DynamicPlant
from uvms_sim.kinematic_plant import FaultSchedule, KinematicPlant, PlantInputError

EXIT_REFERENCE_TIMEOUT = 3
EXIT_START_TIMEOUT = 4
WATCHDOG_PERIOD = 0.05  # s of wall time between timeout checks
PLANT_MODELS = ("kinematic", "dynamic")


def _pairs(node: Node, names_parameter: str, names_description: str, values_parameter: str,
           values_description: str) -> dict[str, float]:
    """A per-joint mapping from two parallel list parameters (ROS parameters hold no mappings)."""
    names = declare(node, names_parameter, Parameter.Type.STRING_ARRAY, names_description) or []
    values = declare(node, values_parameter, Parameter.Type.DOUBLE_ARRAY, values_description) or []
    if len(names) != len(values):
        raise NodeConfigurationError(f"{names_parameter} has {len(names)} entries, {values_parameter} {len(values)}")
    return dict(zip(names, (float(v) for v in values)))


class SimNode(CountingNode):
    """ROS 2 wrapper of :class:`KinematicPlant` with its own simulated clock."""

    def __init__(self, cli_args: list[str] | None = None) -> None:
        """``cli_args``: this node's own ROS arguments (:class:`~uvms_ros.node_support.CountingNode`)."""
        super().__init__("uvms_sim", "plant", cli_args=cli_args)
        built = load_and_build(declare(self, "scenario", DEFAULT_SCENARIO, SCENARIO))
        scenario = built.scenario
        spec = scenario.spec
        self._variable_bound = variable_bound(spec)  # the longest array a suite message of this scene holds
        self._mode = declare(self, "mode", "lockstep", "lockstep: a step once the reference of the tick arrived | "
                             "realtime: a step per scenario step of wall time, with the latest reference")
        if self._mode not in ("lockstep", "realtime"):
            raise NodeConfigurationError(f"mode must be 'lockstep' or 'realtime', got {self._mode!r}")
        self._expected_subscribers = int(declare(
            self, "expected_subscribers", 2, "lockstep starts once /uvms/joint_states and /clock have this many "
            "subscriptions each (mission, guidance) and /uvms/reference_joint_states a publisher", NON_NEGATIVE))
        clock_subscribers = int(declare(
            self, "expected_clock_subscribers", -1, "lockstep starts once /clock has this many subscriptions; -1: "
            "expected_subscribers (another number when a relay stands between the sim and the clock's readers)",
            Bounds("-1 (as expected_subscribers) or more", low=-1)))
        self._expected_clock_subscribers = self._expected_subscribers if clock_subscribers < 0 else clock_subscribers
        self._start_delay = float(declare(self, "start_delay", 1.0, "s of wall time between the peers matched and "
                                          "the first tick (lockstep)", NON_NEGATIVE))
        self._start_timeout = float(declare(self, "start_timeout", 30.0, "s of wall time to wait for the peers "
                                            "before giving up with exit code 4 (lockstep)", POSITIVE))
        resend_period = float(declare(self, "resend_period", 0.5, "s of wall time after which a tick still waiting "
                                      "for its reference is sent again; 0: never (lockstep)",
                                      Bounds("0 (never) or a positive time in s", high=FINITE)))
        reference_timeout = float(declare(self, "reference_timeout", 5.0, "s of wall time a tick may wait for its "
                                          "reference before the run ends with exit code 3 (lockstep)", POSITIVE))
        self._gate = LockstepGate(reference_timeout, resend_period or math.inf)
        model = declare(self, "plant", "", "the plant model: kinematic | dynamic | empty: the scenario's "
                        "plant.model") or spec.plant.model
        if model not in PLANT_MODELS:
            raise NodeConfigurationError(f"plant must be one of {list(PLANT_MODELS)} (or empty: the scenario's), "
                                         f"got {model!r}")
        lags = _pairs(self, "lag_joints", "joints of the kinematic plant with a first-order actuator lag (unset: "
                      "none)", "lag_time_constants", "time constant tau (s) of tau q' + q = q_r per joint of "
                      "lag_joints, in its order")
        rates = _pairs(self, "rate_limit_joints", "joints of the kinematic plant with a rate limit (unset: none)",
                       "rate_limits", "largest |q'| (m/s or rad/s) per joint of rate_limit_joints, in its order")
        hardware = scenario.hardware_variables()
        self._plant: KinematicPlant | DynamicPlant
        if model == "dynamic":
            if lags or rates:
                raise NodeConfigurationError("lag_joints and rate_limit_joints shape the kinematic plant; the dynamic "
                                             "plant has thrusters and joint controllers instead")
            self._plant = DynamicPlant(built, scenario_plant_parameters(scenario))
        else:
            initial = built.positions()
            virtual = [v for chain in scenario.chains if chain.virtual for v in chain.spec.variables]
            self._plant = KinematicPlant(hardware, [initial[v] for v in hardware], lags, rates, ignored=virtual)
        self._faults = FaultSchedule([(f.at, f.lock) for f in spec.faults], hardware)
        self._step = spec.time.step
        self._step_ns = step_nanoseconds(self._step)
        self._ticks = tick_count(spec.time.duration, self._step)
        self._k = 0
        self._biting: dict[str, list[str]] = {}  # limit → what it bites on now (rate limits, saturation, ...)
        self._saturated_time: dict[str, float] = {}
        self._latest_reference: JointState | None = None
        self._sent: tuple[JointState, Clock] | None = None  # q_a(t_k) and /clock of the tick last published
        self._resent_stamp: int | None = None
        self._clock_pub = self.create_publisher(Clock, topics.CLOCK, topics.stream_qos())
        self._followers = TimeSource()  # no node, so no /clock subscription: fed by _publish_tick
        self._followers.ros_time_is_active = True
        self._follower_count = 0
        self._state_pub = self.create_publisher(JointState, topics.JOINT_STATES, topics.stream_qos())
        self._reference_sub = OwnedSubscription(self, self.diagnostics, JointState, topics.REFERENCE_JOINT_STATES,
                                                self._on_reference, topics.live_stream_qos()).subscription
        self._created = time.monotonic()
        self._ready_since: float | None = None
        self._started: float | None = None
        if self._mode == "lockstep":
            self.diagnostics.stamp = self._tick_time  # the peers' clocks follow /clock = t_k
            self._watchdog = self.create_timer(WATCHDOG_PERIOD, self._lockstep_watchdog)
        else:
            self._watchdog = self.create_timer(self._step, self._realtime_tick)
        self.get_logger().info(f"scenario {spec.name!r}: {self._ticks} steps of {self._step} s, mode {self._mode}, "
                               f"{model} plant, joints {hardware}")

    def follow_clock(self, clock: ROSClock) -> None:
        """Make ``clock``, a node's of this process, run on the sim's time directly.

        The sim sets it to ``t_k`` as it publishes ``/clock = t_k``, so a node
        hosted beside the sim (:mod:`uvms_bringup.suite_container`) needs no
        ``/clock`` subscription: it skips a delivery and a deserialisation per
        tick, and its clock reads ``t_k`` from the moment ``q_a(t_k)`` is out.
        Each followed clock counts as one ``/clock`` subscriber for the
        lockstep start (``expected_subscribers``).
        """
        self._followers.attach_clock(clock)
        self._follower_count += 1

    # ------------------------------------------------------------------ ticks
    def _tick_time(self) -> Time:
        """``t_k``, the sim time of the current tick (the stamp of ``q_a(t_k)`` and ``/clock``)."""
        sec, nanosec = divmod(self._k * self._step_ns, NANOSECONDS_PER_SECOND)
        return Time(sec=sec, nanosec=nanosec)

    def _publish_tick(self) -> None:
        """Apply due faults, then publish ``q_a`` stamped ``t_k`` and ``/clock = t_k``.

        ``q_a`` goes first: it is what the next tick waits for, and the peers
        take ``t_k`` from its stamp, not from their clocks.
        """
        stamp_ns = self._k * self._step_ns
        for joint in self._faults.due(seconds(stamp_ns)):
            self._plant.lock(joint)
            self.diagnostics.report(DiagnosticsReporter.WARN,
                                    f"fault: joint {joint} locked at t = {seconds(stamp_ns):g} s",
                                    {"locked_joints": ",".join(self._plant.locked), "t": f"{seconds(stamp_ns):.9g}"})
        clock = Clock(clock=self._tick_time())
        state = JointState()
        state.header.stamp = clock.clock
        state.name = self._plant.names
        state.position = self._plant.positions
        state.velocity = self._plant.velocities
        self._sent = (state, clock)
        self._state_pub.publish(state)
        self._clock_pub.publish(clock)
        if self._follower_count:
            self._followers.clock_callback(clock)
        if self._k >= self._ticks:
            self._finish()
        elif self._mode == "lockstep":
            self._gate.expect(stamp_ns, time.monotonic())

    def _apply(self, msg: JointState) -> None:
        """Move the plant by one step towards ``msg``; report rejections, locks and rate limits that bite."""
        try:
            report = self._plant.apply_reference(msg.name, msg.position, self._step)
        except PlantInputError as error:
            self.diagnostics.report(DiagnosticsReporter.ERROR, f"reference rejected: {error}")
            return
        if report.unknown:
            self.diagnostics.report(DiagnosticsReporter.WARN, f"reference names unknown to the plant: {report.unknown}")
        if isinstance(self._plant, KinematicPlant):
            self._report_biting("rate limit", report.rate_limited)
            return
        saturation = self._plant.saturation_times()
        self._report_biting("thrust saturation", sorted(k for k, t in saturation.items()
                                                         if t > self._saturated_time.get(k, 0.0)))
        self._saturated_time = saturation
        self._report_biting("joint torque limit", self._plant.torque_limited)
        self._report_biting("thruster failure", self._plant.failed_thrusters)

    def _report_biting(self, limit: str, items: list[str]) -> None:
        """WARN when what ``limit`` bites on (joints, thrusters) changes, OK when it stops biting."""
        if items == self._biting.get(limit, []):
            return
        self._biting[limit] = items
        text = f"{limit} bites on {items}" if items else f"{limit} no longer bites"
        self.diagnostics.report(DiagnosticsReporter.WARN if items else DiagnosticsReporter.OK, text,
                                 {limit.replace(" ", "_"): ",".join(items)})

    def _on_reference(self, msg: JointState) -> None:
        problem = oversized(msg, JOINT_STATE_ARRAYS, self._variable_bound)
        if problem:  # refused before any work; in lockstep the tick waits on
            self.diagnostics.report(DiagnosticsReporter.WARN, f"{topics.REFERENCE_JOINT_STATES} refused: {problem}")
            return
        if self._mode == "realtime":
            self._latest_reference = msg
            return
        stamp_ns = msg.header.stamp.sec * NANOSECONDS_PER_SECOND + msg.header.stamp.nanosec
        if not self._gate.offer(stamp_ns):
            return
        self._apply(msg)
        self._k += 1
        self._publish_tick()

    def _lockstep_watchdog(self) -> None:
        """Start once the peers are matched; end the run when a reference or the start times out."""
        now = time.monotonic()
        if self._started is None:
            ready = (self._state_pub.get_subscription_count() >= self._expected_subscribers
                     and self._clock_pub.get_subscription_count() + self._follower_count
                     >= self._expected_clock_subscribers
                     and self._reference_sub.get_publisher_count() >= 1)
            if ready and self._ready_since is None:
                self._ready_since = now
            if ready and now - self._ready_since >= self._start_delay:
                self._started = now
                self._publish_tick()
            elif now - self._created > self._start_timeout:
                self._end(EXIT_START_TIMEOUT,
                          f"lockstep could not start within {self._start_timeout} s: "
                          f"{self._state_pub.get_subscription_count()}/{self._expected_subscribers} subscribers on "
                          f"{topics.JOINT_STATES}, {self._reference_sub.get_publisher_count()} publisher(s) on "
                          f"{topics.REFERENCE_JOINT_STATES} (is uvms_guidance running with an active chain?)")
        elif self._k > 0 and self._gate.resend_due(now) and not self._gate.timed_out(now):
            # Not tick 0: its wait is the peers' discovery of each other (seconds on a loaded machine), not a loss.
            state, clock = self._sent
            self._state_pub.publish(state)
            self._clock_pub.publish(clock)
            if self._resent_stamp != self._gate.expected_stamp:  # once per tick, not per resend
                self._resent_stamp = self._gate.expected_stamp
                self.diagnostics.report(DiagnosticsReporter.WARN,
                                        f"tick t = {seconds(self._gate.expected_stamp):.9g} s "
                                        f"sent again: no reference within {self._gate.resend_period:g} s")
        elif self._gate.timed_out(now):
            self._end(EXIT_REFERENCE_TIMEOUT,
                      f"no reference stamped t = {seconds(self._gate.expected_stamp):.9g} s on "
                      f"{topics.REFERENCE_JOINT_STATES} within {self._gate.timeout} s: run ended at step "
                      f"{self._k}/{self._ticks} (did uvms_guidance or uvms_mission stop?)")

    def _realtime_tick(self) -> None:
        if self._started is None:
            self._started = time.monotonic()
        elif self._latest_reference is not None:
            self._apply(self._latest_reference)
            self._k += 1
        if self._k <= self._ticks:
            self._publish_tick()

    # ------------------------------------------------------------------ end of run
    def _finish(self) -> None:
        wall = time.monotonic() - (self._started or time.monotonic())
        sim_time = self._ticks * self._step
        factor = sim_time / wall if wall > 0 else float("inf")
        values = {"ticks": str(self._ticks), "sim_time": f"{sim_time:.9g}", "wall_time": f"{wall:.6f}",
                  "real_time_factor": f"{factor:.6g}", "locked_joints": ",".join(self._plant.locked)}
        if isinstance(self._plant, DynamicPlant):  # seconds each thruster was saturated over the run
            values["thrust_saturation_times"] = ",".join(f"{k}={t:.3f}" for k, t in self._saturated_time.items())
        self.diagnostics.report(
            DiagnosticsReporter.OK, f"run complete: {self._ticks} steps, {sim_time:g} s simulated in {wall:.3f} s "
            f"(real-time factor {factor:.1f})", values)
        self._end(0, "")

    def _end(self, code: int, message: str) -> None:
        """Publish the reason (if any) and end the run (``exit_code``: :func:`run_nodes` stops spinning)."""
        if message:
            self.diagnostics.report(DiagnosticsReporter.ERROR, message)
        self.exit_code = code
        self._watchdog.cancel()


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_sim sim_node``."""
    run_node(SimNode, "uvms_sim", (PlantInputError, ScenarioError, LockstepError, NodeConfigurationError), args)
