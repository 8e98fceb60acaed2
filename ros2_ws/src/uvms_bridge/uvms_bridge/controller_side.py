"""The bridge's controller side: the QoS of its commands and feedback, and the state of each feedback stream.

Commands are reliable, volatile, keep last ``qos.command_depth`` (the
defaults of ros2_control and MAVROS); feedback subscriptions keep the last 10,
best effort by default (``qos.feedback_reliability``), which also matches
reliable publishers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def command_qos(depth: int) -> QoSProfile:
    """QoS of the controller commands: reliable, volatile, keep last ``depth`` (ros2_control, MAVROS defaults)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def feedback_qos(reliability: str) -> QoSProfile:
    """QoS of the feedback subscriptions: keep last 10, volatile, best effort (matches any publisher) or reliable."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.BEST_EFFORT if reliability == "best_effort"
                      else ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


@dataclass
class FeedbackStream:
    """Latest converted feedback of one chain (suite units) and when it arrived (monotonic s)."""

    topic: str
    timeout: float
    positions: list[float]
    velocities: list[float]
    arrival: float | None = None
    problem: str = ""
    count: int = field(default=0)

    def age(self, now: float) -> float:
        """Seconds since the last good message (infinite before the first)."""
        return float("inf") if self.arrival is None else now - self.arrival
