"""Mission node: tracks the operating state of every system and publishes the model.

Until a scenario is loaded the mission holds every system it was told about
(parameter ``systems``) and says so on the latched ``/uvms/operating_state``.
It listens to the actual joint states to know the plant is alive.
"""

from __future__ import annotations

from rclpy.node import Node
from sensor_msgs.msg import JointState
from uvms_msgs.msg import OperatingState, SystemOperatingState

from uvms_guidance import topics
from uvms_guidance.node_support import run_node


class MissionNode(Node):
    """Publishes the operating state (latched) and watches the plant's joint states."""

    def __init__(self) -> None:
        super().__init__("uvms_mission")
        systems = self.declare_parameter("systems", ["uvms1"]).value
        self._state_pub = self.create_publisher(OperatingState, topics.OPERATING_STATE, topics.latched_qos())
        self._plant_seen = False
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint_states, topics.stream_qos())
        now = self.get_clock().now().to_msg()
        state = OperatingState()
        state.header.stamp = now
        state.systems = [
            SystemOperatingState(
                system=name, state=SystemOperatingState.HOLD, conditions=[SystemOperatingState.HOLD],
                reason="no scenario loaded", since=now,
            )
            for name in systems
        ]
        self._state_pub.publish(state)

    def _on_joint_states(self, msg: JointState) -> None:
        if not self._plant_seen:
            self._plant_seen = True
            self.get_logger().info(f"plant is up: {len(msg.name)} joint states on {topics.JOINT_STATES}")


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_mission mission_node``."""
    run_node(MissionNode, "uvms_mission", (), args)
