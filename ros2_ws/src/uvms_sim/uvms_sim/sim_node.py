"""Simulated-vehicle node: stands in for thruster and arm hardware.

Publishes ``/clock`` and the actual joint states ``/uvms/joint_states`` once
per step, and moves the kinematic plant to every reference received on
``/uvms/reference_joint_states``. Rejected references leave the plant where it
is and are reported on ``/diagnostics``.
"""

from __future__ import annotations

from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from uvms_guidance import topics
from uvms_guidance.node_support import DiagnosticsReporter, run_node
from uvms_sim.plant import KinematicPlant, PlantInputError

NANOSECONDS_PER_SECOND = 1_000_000_000


class SimNode(Node):
    """ROS 2 wrapper of :class:`KinematicPlant` with its own simulated clock."""

    def __init__(self) -> None:
        super().__init__("uvms_sim")
        names = self.declare_parameter("joint_names", ["q_v1", "q_v2", "q_v3"]).value
        positions = self.declare_parameter("initial_positions", [0.0, 0.0, 0.0]).value
        self._step = float(self.declare_parameter("step", 0.01).value)
        self._plant = KinematicPlant(names, positions)
        self._sim_time_ns = 0
        self._clock_pub = self.create_publisher(Clock, topics.CLOCK, topics.stream_qos())
        self._state_pub = self.create_publisher(JointState, topics.JOINT_STATES, topics.stream_qos())
        self._diagnostics = DiagnosticsReporter(self, "plant")
        self.create_subscription(
            JointState, topics.REFERENCE_JOINT_STATES, self._on_reference, topics.stream_qos()
        )
        self.create_timer(self._step, self._tick)

    def _tick(self) -> None:
        self._sim_time_ns += round(self._step * NANOSECONDS_PER_SECOND)
        stamp = Clock()
        stamp.clock.sec, stamp.clock.nanosec = divmod(self._sim_time_ns, NANOSECONDS_PER_SECOND)
        self._clock_pub.publish(stamp)
        state = JointState()
        state.header.stamp = stamp.clock
        state.name = self._plant.names
        state.position = self._plant.positions
        state.velocity = self._plant.velocities
        self._state_pub.publish(state)

    def _on_reference(self, msg: JointState) -> None:
        try:
            report = self._plant.apply_reference(msg.name, msg.position, self._step)
        except PlantInputError as error:
            self._diagnostics.report(DiagnosticsReporter.ERROR, f"reference rejected: {error}")
            return
        if report.unknown:
            self._diagnostics.report(DiagnosticsReporter.WARN, f"reference names unknown to the plant: {report.unknown}")


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_sim sim_node``."""
    run_node(SimNode, "uvms_sim", (PlantInputError,), args)
