"""Mission node: tracks the operating state, publishes the active chain and, every tick, the task reference q_d.

Parameters: ``scenario`` (path of a scenario file), ``switching`` (``smooth``,
the default, or ``abrupt`` as in the thesis), ``recorders``. At start it loads
and builds the scenario (:class:`~uvms_mission.mission_core.MissionSupervisor`)
and publishes, latched, ``/uvms/active_chain`` (revision 1: the partition of
the systems' initial states) and ``/uvms/operating_state``.

On the actual joint states ``q_a(t_k)`` it runs ``verifyState`` (thesis
Algorithm 5) on the measured joints: the guards of the scenario (joint
values, manipulability and limit measures, obstacle distances, scheduled
faults) with their hysteresis. A change of model at ``t_k`` is published
first: the new active chain (revision + 1, with the weight blend of smooth
switching) and the operating state with the reason of every system's state.
Then it publishes the q_d samples step k needs on ``/uvms/task_reference``
(uvms_msgs/TaskReference over the primary variables, stamped at the sample
time, tagged with the chain revision; see :mod:`uvms_core.lockstep`).
Obstacle positions on ``/uvms/environment`` (uvms_msgs/Environment, latched)
replace the scenario's from the next tick boundary on (a malformed message
is refused whole with a WARN diagnostic, one with more obstacles than the
scenario's, or joint states with more entries than its variables, before
any work); in lockstep a message that arrives
during the run applies at the first tick after its arrival.
Joint states of the tick just answered (the sim sends a tick again when no
reference came) get every stage sample of that step again, for a guidance
restarted since. A mission whose first joint states are of a tick k > 0
joins a run in progress (it was restarted, or started late): it cannot read
its predecessor's model, so it starts from the scenario's initial states
under revision k + 3 (above any of its predecessor's, published at once
after the revision 1 of its start) with a WARN diagnostic.
Joint states are taken from their owner alone (``joint_states_owner``,
the sim or the bridge; :mod:`uvms_ros.authority`).
``recorders``: how many recording subscriptions, besides guidance, the
mission's first messages (model, samples, diagnostics) wait for
(:class:`~uvms_ros.node_support.StartGate`).

Operator services (``std_srvs/Trigger``): ``uvms/hold`` stops every primary
variable smoothly from its reference and holds it; ``uvms/resume`` goes on
with the task where the hold stopped it (:meth:`MissionSupervisor.hold
<uvms_mission.mission_core.MissionSupervisor.hold>`). A request is answered
at once and applies at the next tick boundary, with an OK diagnostic at that
tick; a hold while held, a resume while not held, or either on a stopped
mission is refused with the reason. The operating-state machine goes on
deciding the partition while held. A restarted mission starts unheld.

Task action ``uvms/execute_task`` (``uvms_msgs/action/ExecuteTask``): goals
sent at run time drive some of the task's variables through waypoints,
checked at once and rejected with the reason on ``/diagnostics``, started at
a tick boundary, preempted by a newer goal, held by a cancel
(:mod:`uvms_mission.goal_server`); feedback every ``feedback_period`` s of
task time (default 0.1).

Operating-state request ``uvms/set_operating_state``
(``uvms_msgs/SetOperatingState``): keep a system in one of its scenario's
states, or release it (empty state); the weakest condition of the system
(:meth:`OperatingStateMachine.request_state
<uvms_mission.operating_states.machine.OperatingStateMachine.request_state>`),
refused with the reason while a guard holds on the system for another state,
applied at the next tick with an OK diagnostic.

Servo: ``/uvms/servo_twist`` (``geometry_msgs/TwistStamped``, in the axes of
``frame_id``: world or a robot-description link; the velocity of the task
chain's end frame at its origin: the end effector, or the object of a
closed chain) drives the task's variables
through the task chain's screws (:mod:`uvms_mission.servo`): rates shaped at
``servo_max_acceleration``, a command above ``servo_max_velocity``, stamped
more than ``servo_timeout`` s off the node's clock, non-finite, in an unknown
frame, while held or while a goal runs, refused with a WARN; without a
command for ``servo_timeout`` s the servo decelerates to a hold. A stamp's age
is read on the node's clock (sim time in lockstep); a zero stamp counts as
now.

The mission's scene holds the measured joints and, for the virtual primary
variables, the task reference (:meth:`MissionSupervisor.observe
<uvms_mission.mission_core.MissionSupervisor.observe>`). Virtual variables
that become primary at a switch start there at rest (the mission measures
positions, not their rates); hardware variables start from the measured
position and velocity.
"""

from __future__ import annotations

from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from uvms_msgs.msg import ActiveChain, Environment, OperatingState, SystemOperatingState, TaskReference
from uvms_msgs.srv import SetOperatingState

from uvms_core.lockstep import (
    NANOSECONDS_PER_SECOND,
    LockstepError,
    MissionSchedule,
    stamp_of,
    step_nanoseconds,
    tick_count,
)
from uvms_core.messages import JOINT_STATE_ARRAYS, environment_problem, oversized
from uvms_core.scenario import DEFAULT_SCENARIO, ScenarioError
from uvms_core.scenario.limits import variable_bound
from uvms_core.scene_builder import load_and_build
from uvms_mission.goal_server import TaskGoalServer
from uvms_mission.mission_core import MissionError, MissionSupervisor, state_code, tick_sample_stamps
from uvms_mission.operating_states import OperatingStateError
from uvms_mission.servo import ServoError, ServoLimits
from uvms_mission.trajectories import TrajectorySample
from uvms_ros import topics
from uvms_ros.authority import OwnedSubscription
from uvms_ros.conversions import pose_message, stamp_nanoseconds, time_message
from uvms_ros.definitions import DefinitionWatch
from uvms_ros.node_support import CountingNode, DiagnosticsReporter, StartGate, run_node
from uvms_ros.parameters import NON_NEGATIVE, POSITIVE, SCENARIO, NodeConfigurationError, declare

ENVIRONMENT_FORM = "obstacle_positions as geometry_msgs/Point[] (one point per name, m)"


class MissionNode(CountingNode):
    """Operating state, latched model topics and the per-tick task reference of one scenario."""

    def __init__(self, cli_args: list[str] | None = None) -> None:
        """``cli_args``: this node's own ROS arguments (:class:`~uvms_ros.node_support.CountingNode`)."""
        super().__init__("uvms_mission", "task", cli_args=cli_args)
        built = load_and_build(declare(self, "scenario", DEFAULT_SCENARIO, SCENARIO))
        switching = declare(self, "switching", "smooth", "smooth: handoffs and weight blends at switches | abrupt: "
                            "the thesis's switching")
        recorders = int(declare(self, "recorders", 0, "recording subscriptions, besides guidance, the mission's first "
                                "messages (model, samples, diagnostics) wait for", NON_NEGATIVE))
        try:
            limits = ServoLimits(
                declare(self, "servo_timeout", 0.2, "s without a twist command before the servo decelerates to a "
                        "hold", POSITIVE),
                declare(self, "servo_max_velocity", 0.5, "m/s or rad/s: the largest rate a twist may ask of a task "
                        "variable (faster commands are refused)", POSITIVE),
                declare(self, "servo_max_acceleration", 2.0, "m/s² or rad/s² of the servo's shaped rates", POSITIVE))
            self._mission = MissionSupervisor(built.scenario, switching, built=built, servo_limits=limits)
        except (MissionError, ServoError) as error:
            raise NodeConfigurationError(str(error)) from None
        spec = built.scenario.spec
        self._variable_bound = variable_bound(spec)  # the longest array a suite message of this scene holds
        self._step_ns = step_nanoseconds(spec.time.step)
        self._method = spec.time.integrator
        self._chain_pub = self.create_publisher(ActiveChain, topics.ACTIVE_CHAIN, topics.latched_qos())
        self._state_pub = self.create_publisher(OperatingState, topics.OPERATING_STATE, topics.latched_qos())
        self._reference_pub = self.create_publisher(TaskReference, topics.TASK_REFERENCE, topics.stream_qos())
        # Everything goes out once guidance and the recorders are matched: none of step 0 is lost to
        # discovery, and a restarted mission's first model and diagnostics reach the recorder (a latched
        # topic keeps only the last sample for a late subscriber).
        self._gate = StartGate(self, [(self._reference_pub, 1 + recorders), (self._chain_pub, 1 + recorders),
                                      (self._state_pub, recorders), (self.diagnostics.publisher, recorders)])
        self.diagnostics.gate = self._gate
        self._schedule = MissionSchedule(self._step_ns, tick_count(spec.time.duration, spec.time.step))
        self._behind_reported = False  # a WARN went out for joint states older than the last tick
        self._measured_crossed: tuple[str, ...] = ()  # guards whose protected value the measured joints crossed
        self._stopped = ""
        self._moved_obstacles: dict[str, list[float]] = {}  # from /uvms/environment, applied at the next tick
        self._operator_commands: list[str] = []  # "hold" / "resume" requests, applied at the next tick
        self._state_requests: list[tuple[str, str]] = []  # (system, state or ''), applied at the next tick
        self.create_service(Trigger, topics.HOLD_SERVICE, lambda _, response: self._on_operator("hold", response))
        self.create_service(Trigger, topics.RESUME_SERVICE,
                            lambda _, response: self._on_operator("resume", response))
        feedback_period = declare(self, "feedback_period", 0.1, "task time (s) between two feedback messages of "
                                  "the running task goal", POSITIVE)
        self._goals = TaskGoalServer(self, self._mission, self.diagnostics, self._system_states, feedback_period)
        self.create_service(SetOperatingState, topics.SET_OPERATING_STATE_SERVICE, self._on_state_request)
        self.create_subscription(TwistStamped, topics.SERVO_TWIST, self._on_twist, topics.live_stream_qos())
        OwnedSubscription(self, self.diagnostics, JointState, topics.JOINT_STATES, self._on_joint_states,
                          topics.live_stream_qos())
        self.create_subscription(Environment, topics.ENVIRONMENT, self._on_environment, topics.latched_qos())
        DefinitionWatch(self, topics.ENVIRONMENT, ENVIRONMENT_FORM,
                        lambda text: self.diagnostics.report(DiagnosticsReporter.WARN, text))
        self._publish_model(0)
        self.get_logger().info(f"scenario {spec.name!r}: primary {list(self._mission.primary)}, switching {switching}")

    def _publish_model(self, stamp_ns: int) -> None:
        """Publish the active chain and the operating state of the model in force (latched), stamped ``stamp_ns``."""
        data = self._mission.active_chain()
        fields = {name: getattr(data, name) for name in data.__dataclass_fields__}
        fields["added_chain_mounts"] = [pose_message(pose) for pose in data.added_chain_mounts]
        chain = ActiveChain(**fields)
        chain.header.stamp = time_message(stamp_ns)
        self._gate.publish(self._chain_pub, chain)
        state = OperatingState(chain_revision=data.revision, systems=self._system_states(stamp_ns))
        state.header.stamp = chain.header.stamp
        self._gate.publish(self._state_pub, state)

    def _system_states(self, stamp_ns: int | None = None) -> list[SystemOperatingState]:
        """Every system's operating state in force, its locked joints those of the faults due by
        ``stamp_ns`` (ns; default the mission's last tick)."""
        if stamp_ns is None:
            stamp_ns = max(self._schedule.last_tick, 0) * self._step_ns
        file = self._mission.scenario.file
        faults = self._mission.scenario.spec.faults
        return [
            SystemOperatingState(
                system=system, state=state_code(file, system, current.state), state_name=current.state,
                conditions=[state_code(file, system, current.state)],
                reason=current.reason + (f" (conditions: {', '.join(current.conditions)})"
                                         if current.conditions else ""),
                locked_joints=[f.lock for f in faults
                               if f.system == system and f.at <= stamp_ns / NANOSECONDS_PER_SECOND],
                since=time_message(stamp_of(current.since)))
            for system, current in self._mission.update.states.items()
        ]

    def _on_environment(self, msg: Environment) -> None:
        """Obstacle positions to apply at the next tick; a malformed message is refused whole (WARN),
        one with more obstacles than the scenario's before anything is built from it."""
        problem, positions = environment_problem(msg, self._mission.machine.obstacle_positions)
        if problem:
            self.diagnostics.report(DiagnosticsReporter.WARN, f"{topics.ENVIRONMENT} refused: {problem}")
            return
        self._moved_obstacles.update(positions)

    def _on_operator(self, command: str, response: Trigger.Response) -> Trigger.Response:
        """Queue an operator ``hold`` or ``resume`` for the next tick, or refuse it with the reason."""
        held = self._mission.task.held_since is not None
        if self._operator_commands:
            held = self._operator_commands[-1] == "hold"
        if self._stopped:
            response.success, response.message = False, f"{command} refused: {self._stopped}"
        elif (command == "hold") == held:
            response.success = False
            response.message = f"{command} refused: the task is {'held already' if held else 'not held'}"
        else:
            self._operator_commands.append(command)
            response.success, response.message = True, f"{command} from the next tick"
        return response

    def _on_state_request(self, request: SetOperatingState.Request,
                          response: SetOperatingState.Response) -> SetOperatingState.Response:
        """Queue an operator's operating-state request for the next tick, or refuse it with the reason."""
        system, state = request.system, request.state
        problem = self._stopped or self._mission.machine.state_request_problem(system, state)
        if problem:
            response.success, response.message = False, f"request refused: {problem}"
        else:
            self._state_requests.append((system, state))
            response.success = True
            response.message = (f"{system} kept {state} from the next tick while no guard holds" if state else
                                f"{system} released to its guards from the next tick")
        return response

    def _on_twist(self, msg: TwistStamped) -> None:
        """A twist for the servo (world frame, at the task frame's origin); refused with a WARN."""
        if self._schedule.last_tick < 0:
            problem = "before the mission's first tick"
        elif self._stopped or self._goals.running:
            problem = self._stopped or "a task goal is running (cancel it first)"
        else:
            stamp_ns = stamp_nanoseconds(msg.header.stamp)
            now = self._schedule.last_tick * self._step_ns / NANOSECONDS_PER_SECOND   # task time (s)
            # The stamp is of the sender's ROS clock: its age on this node's clock, as task time.
            age = (self.get_clock().now().nanoseconds - stamp_ns) / NANOSECONDS_PER_SECOND if stamp_ns else 0.0
            linear, angular = msg.twist.linear, msg.twist.angular
            try:
                self._mission.servo_command(now, now - age, msg.header.frame_id, (linear.x, linear.y, linear.z),
                                            (angular.x, angular.y, angular.z))
                return
            except ServoError as error:
                problem = str(error)
        self.diagnostics.report(DiagnosticsReporter.WARN, f"{topics.SERVO_TWIST} refused: {problem}")

    def _apply_state_requests(self, t: float) -> None:
        """Hand the queued operating-state requests to the state machine at tick ``t`` (s)."""
        for system, state in self._state_requests:
            self._mission.machine.request_state(t, system, state)
            self.diagnostics.report(DiagnosticsReporter.OK, f"t = {t:.9g} s: operator "
                                    + (f"keeps {system} {state}" if state else f"releases {system} to its guards"),
                                    {"operator": "state", "system": system, "state": state})
        self._state_requests.clear()

    def _on_joint_states(self, msg: JointState) -> None:
        problem = oversized(msg, JOINT_STATE_ARRAYS, self._variable_bound)
        if problem:
            self.diagnostics.report(DiagnosticsReporter.WARN, f"{topics.JOINT_STATES} refused: {problem}")
            return
        stamp_ns = stamp_nanoseconds(msg.header.stamp)
        tick = self._schedule.on_joint_states(stamp_ns, bool(self._stopped))
        k = tick.k
        if tick.action == "between":
            self.diagnostics.report(DiagnosticsReporter.WARN, f"joint states stamped {stamp_ns} ns fall between "
                                     f"ticks of {self._step_ns} ns: ignored")
            return
        if tick.action == "behind":
            if not self._behind_reported:  # once until the source catches up, not per message
                self._behind_reported = True
                on = self._schedule.last_tick * self._step_ns / NANOSECONDS_PER_SECOND
                self.diagnostics.report(
                    DiagnosticsReporter.WARN, f"joint states of t = {stamp_ns / NANOSECONDS_PER_SECOND:.9g} s are "
                    f"older than the tick the mission is on (t = {on:.9g} s): ignored (did their source restart "
                    "without resuming task time?)")
            return  # its samples are out already
        self._behind_reported = False
        if tick.action == "ignored":
            return  # the end of the run, or a stopped mission
        if tick.action == "resend":  # sent again: a guidance restarted since may lack step k's samples
            self._publish_samples(tick_sample_stamps(k, self._step_ns, self._method, True))
            return
        joining, skipped = tick.joining, tick.skipped
        try:
            if joining:
                self._join(k, msg)
            t_k = stamp_ns / NANOSECONDS_PER_SECOND
            for name, position in self._moved_obstacles.items():
                self._mission.machine.move_obstacle(name, position)
            self._moved_obstacles.clear()
            self._mission.observe(msg.name, msg.position, t_k)
            commanded = self._apply_operator_commands(t_k)
            commanded = self._goals.before_tick(t_k) or commanded
            self._apply_state_requests(t_k)
            commanded = self._mission.servo_tick(t_k) or commanded
            update = self._mission.verify_state(t_k, dict(zip(msg.name, msg.velocity)))
            self._goals.after_tick(t_k)
        except (MissionError, OperatingStateError, KeyError, ValueError) as error:
            # No more references: guidance holds and the sim's timeout ends the run with this diagnostic out.
            self._stopped = f"mission stopped at t = {stamp_ns / NANOSECONDS_PER_SECOND:.9g} s: {error}"
            self.diagnostics.report(DiagnosticsReporter.ERROR, self._stopped)
            self._goals.abort_all(self._stopped)
            return
        if k == self._schedule.ticks - 1:
            self._goals.abort_all(f"the run ended at t = {t_k:.9g} s, the mission's last tick")
        self._report_crossings(t_k, list(update.planned_crossings) if update.changed else [])
        if update.changed:
            self._publish_model(stamp_ns)
        self._publish_samples(tick_sample_stamps(k, self._step_ns, self._method,
                                                 update.changed or skipped or commanded))

    def _apply_operator_commands(self, t: float) -> bool:
        """Apply the queued operator requests at tick ``t`` (s); True when the task changed."""
        changed = False
        for command in self._operator_commands:
            held_since = self._mission.task.held_since
            applied = self._mission.hold(t) if command == "hold" else self._mission.resume(t)
            if applied and command == "resume" and held_since is not None:
                self._goals.on_resume(t - held_since)
            changed = changed or applied
            self.diagnostics.report(DiagnosticsReporter.OK, f"t = {t:.9g} s: operator {command}",
                                    {"operator": command})
        self._operator_commands.clear()
        return changed

    def _report_crossings(self, t: float, planned: list[str]) -> None:
        """ERROR diagnostics at tick ``t`` (s): a new ramp that reaches a protected value (``planned``, at
        the switch), and the protected values the measured joints cross, once per episode (not per tick)."""
        for line in planned:
            self.diagnostics.report(DiagnosticsReporter.ERROR, f"t = {t:.9g} s: {line}")
        measured = self._mission.measured_crossings
        guards = tuple(value.guard for value, _ in measured)
        if guards != self._measured_crossed:
            self._measured_crossed = guards
            for value, now in measured:
                self.diagnostics.report(DiagnosticsReporter.ERROR, f"t = {t:.9g} s: measured {value.describe(now)}")

    def _publish_samples(self, stamps: list[int]) -> None:
        """The task reference at ``stamps`` (ns), tagged with the revision in force."""
        for sample in self._mission.samples(stamps):
            reference = TaskReference(chain_revision=sample.revision, name=sample.names, position=sample.positions,
                                      velocity=sample.velocities)
            reference.header.stamp = time_message(sample.stamp_ns)
            self._gate.publish(self._reference_pub, reference)

    def _join(self, k: int, msg: JointState) -> None:
        """The first joint states, ``msg``, are of tick k > 0: this mission joins a run in progress (restarted).

        It starts from the scenario's initial states under a revision above any
        of its predecessor's, its task entered again from the measured joints
        (:meth:`MissionSupervisor.join_at`; a joint without a velocity counts as
        at rest, a non-finite value stops the mission as at any tick), published
        now; the guards then run on the measured joints as at every tick.
        """
        velocities = dict(zip(msg.name, msg.velocity))
        self._mission.join_at(k, {name: TrajectorySample(position, velocities.get(name, 0.0))
                                  for name, position in zip(msg.name, msg.position)})
        self._publish_model(k * self._step_ns)
        self.diagnostics.report(
            DiagnosticsReporter.WARN, f"joined the run at t = {k * self._step_ns / NANOSECONDS_PER_SECOND:.9g} s "
            f"(first joint states of tick {k}): operating states start from the scenario's initial ones, "
            f"active chain revision {self._mission.revision}", {"joined_tick": str(k)})


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_mission mission_node``."""
    run_node(MissionNode, "uvms_mission", (ScenarioError, LockstepError, NodeConfigurationError), args)
