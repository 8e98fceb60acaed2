"""Mission node: publishes the scenario's model and, every tick, the task reference q_d.

Parameter ``scenario`` (path of a scenario file). At start it loads and builds
the scenario (:class:`~uvms_mission.mission_core.MissionPlan`) and publishes,
latched, ``/uvms/active_chain`` (revision 1: the partition of the systems'
initial states) and ``/uvms/operating_state``. On the actual joint states
``q_a(t_k)`` it publishes the q_d samples of step k on ``/uvms/task_reference``
(sensor_msgs/JointState over the primary variables, stamped at the sample
time; see :mod:`uvms_guidance.lockstep`). Parameter ``recorders``: how many
recording subscriptions, besides guidance, the task reference waits for
before its first sample (:class:`~uvms_guidance.node_support.StartGate`).
"""

from __future__ import annotations

from rclpy.node import Node
from sensor_msgs.msg import JointState
from uvms_msgs.msg import ActiveChain, OperatingState, SystemOperatingState

from uvms_guidance import topics
from uvms_guidance.lockstep import NANOSECONDS_PER_SECOND, LockstepError
from uvms_guidance.node_support import DiagnosticsReporter, NodeConfigurationError, StartGate, run_node
from uvms_mission.mission_core import MissionPlan, state_code
from uvms_mission.scenario import DEFAULT_SCENARIO, ScenarioError
from uvms_mission.scene_builder import load_and_build


class MissionNode(Node):
    """Latched model topics and the per-tick task reference of one scenario."""

    def __init__(self) -> None:
        super().__init__("uvms_mission")
        self._plan = MissionPlan(load_and_build(self.declare_parameter("scenario", DEFAULT_SCENARIO).value))
        self._chain_pub = self.create_publisher(ActiveChain, topics.ACTIVE_CHAIN, topics.latched_qos())
        self._state_pub = self.create_publisher(OperatingState, topics.OPERATING_STATE, topics.latched_qos())
        self._reference_pub = self.create_publisher(JointState, topics.TASK_REFERENCE, topics.stream_qos())
        self._diagnostics = DiagnosticsReporter(self, "task")
        recorders = int(self.declare_parameter("recorders", 0).value)
        if recorders < 0:
            raise NodeConfigurationError(f"recorders must be 0 or more, got {recorders}")
        # q_d goes out once guidance and the recorders are matched (none of step 0 is lost to discovery).
        self._gate = StartGate(self, [(self._reference_pub, 1 + recorders)])
        self._last_tick = -1
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint_states, topics.stream_qos())
        self._publish_model()
        self.get_logger().info(f"scenario {self._plan.scenario.spec.name!r}: primary {self._plan.primary}")

    def _publish_model(self) -> None:
        """Publish the active chain and the operating state of the current partition (latched)."""
        data = self._plan.active_chain()
        chain = ActiveChain(**{name: getattr(data, name) for name in data.__dataclass_fields__})
        chain.header.stamp = self.get_clock().now().to_msg()
        self._chain_pub.publish(chain)
        state = OperatingState(chain_revision=data.revision)
        state.header.stamp = chain.header.stamp
        file = self._plan.scenario.file
        state.systems = [
            SystemOperatingState(system=system, state=state_code(file, system, name), state_name=name,
                                 conditions=[state_code(file, system, name)], reason="initial state of the scenario",
                                 since=chain.header.stamp)
            for system, name in self._plan.states.items()
        ]
        self._state_pub.publish(state)

    def _on_joint_states(self, msg: JointState) -> None:
        stamp_ns = msg.header.stamp.sec * NANOSECONDS_PER_SECOND + msg.header.stamp.nanosec
        k, remainder = divmod(stamp_ns, self._plan.step_ns)
        if remainder:
            self._diagnostics.report(DiagnosticsReporter.WARN, f"joint states stamped {stamp_ns} ns fall between "
                                     f"ticks of {self._plan.step_ns} ns: ignored")
            return
        if k <= self._last_tick:
            return  # a repeated tick: its samples are out already
        self._last_tick = k
        for sample in self._plan.samples_for_tick(k):
            reference = JointState(name=sample.names, position=sample.positions, velocity=sample.velocities)
            reference.header.stamp.sec, reference.header.stamp.nanosec = divmod(sample.stamp_ns, NANOSECONDS_PER_SECOND)
            self._gate.publish(self._reference_pub, reference)


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_mission mission_node``."""
    run_node(MissionNode, "uvms_mission", (ScenarioError, LockstepError, NodeConfigurationError), args)
