"""Guidance node: turns the task reference into a reference for every chain variable.

Inputs: the latched active chain and operating state from the mission node,
the task reference ``q_d`` and the actual joint states ``q_a``. Outputs: the
reference joint states ``q_r`` for the plant and a guidance status per tick.

Until an active chain has arrived, or while the mission holds every system,
guidance is in safe hold: it publishes the last actual positions as the
reference (the plant keeps still) and flags the status with FLAG_HOLD and the
reason.
"""

from __future__ import annotations

from rclpy.node import Node
from sensor_msgs.msg import JointState
from uvms_msgs.msg import ActiveChain, GuidanceStatus, OperatingState, SystemOperatingState

from uvms_guidance import topics
from uvms_guidance.node_support import run_node


class GuidanceNode(Node):
    """Per-tick guidance over DDS; holds safely while it has no model to solve."""

    def __init__(self) -> None:
        super().__init__("uvms_guidance")
        self._period = float(self.declare_parameter("period", 0.01).value)
        self._active_chain: ActiveChain | None = None
        self._operating_state: OperatingState | None = None
        self._actual: JointState | None = None
        self._reference_pub = self.create_publisher(
            JointState, topics.REFERENCE_JOINT_STATES, topics.stream_qos()
        )
        self._status_pub = self.create_publisher(GuidanceStatus, topics.GUIDANCE_STATUS, topics.stream_qos())
        self.create_subscription(ActiveChain, topics.ACTIVE_CHAIN, self._on_chain, topics.latched_qos())
        self.create_subscription(
            OperatingState, topics.OPERATING_STATE, self._on_operating_state, topics.latched_qos()
        )
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint_states, topics.stream_qos())
        self.create_timer(self._period, self._tick)

    def _on_chain(self, msg: ActiveChain) -> None:
        self._active_chain = msg

    def _on_operating_state(self, msg: OperatingState) -> None:
        self._operating_state = msg

    def _on_joint_states(self, msg: JointState) -> None:
        self._actual = msg

    def _hold_reason(self) -> str:
        """Why guidance must hold this tick; empty when it may solve."""
        if self._operating_state is not None and self._operating_state.systems and all(
            system.state == SystemOperatingState.HOLD for system in self._operating_state.systems
        ):
            reasons = "; ".join(f"{s.system}: {s.reason}" for s in self._operating_state.systems)
            return f"mission holds every system ({reasons})"
        if self._active_chain is None:
            return f"no active chain received on {topics.ACTIVE_CHAIN}"
        return "screw-based solver not configured for this chain"

    def _tick(self) -> None:
        status = GuidanceStatus()
        status.header.stamp = self.get_clock().now().to_msg()
        if self._active_chain is not None:
            status.chain_revision = self._active_chain.revision
        if self._actual is None:
            status.flags = GuidanceStatus.FLAG_HOLD | GuidanceStatus.FLAG_STALE_INPUT
            status.message = f"waiting for {topics.JOINT_STATES}"
            self._status_pub.publish(status)
            return
        status.flags = GuidanceStatus.FLAG_HOLD
        status.message = self._hold_reason()
        reference = JointState()
        reference.header.stamp = self._actual.header.stamp
        reference.name = list(self._actual.name)
        reference.position = list(self._actual.position)
        reference.velocity = [0.0] * len(self._actual.name)
        self._reference_pub.publish(reference)
        self._status_pub.publish(status)


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_guidance guidance_node``."""
    run_node(GuidanceNode, "uvms_guidance", (), args)
