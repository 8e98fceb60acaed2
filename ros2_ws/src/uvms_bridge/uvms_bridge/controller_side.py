"""The bridge's controller side: its command publishers, the QoS of commands and feedback, and the state of
each feedback stream.

Commands are reliable, volatile, keep last ``qos.command_depth`` (the
defaults of ros2_control and MAVROS); feedback subscriptions keep the last 10,
best effort by default (``qos.feedback_reliability``), which also matches
reliable publishers. :class:`CommandPublishers` turns one round of
:class:`~uvms_bridge.mapping.Commands` into the controllers' messages:
``mavros_msgs/PositionTarget`` (``setpoint: raw``) or ``PoseStamped`` +
``TwistStamped`` (``setpoint: separate``) per vehicle, ``JointTrajectory``
and/or ``Float64MultiArray`` per arm.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from builtin_interfaces.msg import Duration as DurationMsg
from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import PoseStamped, TwistStamped
from mavros_msgs.msg import PositionTarget
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from uvms_bridge.mapping import BridgeMapping, Commands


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


class CommandPublishers:
    """The publishers of every mapped controller topic of a bridge, and the messages of one command round."""

    def __init__(self, node: Node, mapping: BridgeMapping, qos: QoSProfile) -> None:
        self._raw: dict[str, Any] = {}
        self._pose: dict[str, Any] = {}
        self._twist: dict[str, Any] = {}
        self._trajectory: dict[str, Any] = {}
        self._forward: dict[str, Any] = {}
        for vehicle in mapping.vehicles:
            c = vehicle.config
            if c.setpoint == "raw":
                self._raw[c.chain] = node.create_publisher(PositionTarget, c.setpoint_topic, qos)
            if c.pose_topic:
                self._pose[c.chain] = node.create_publisher(PoseStamped, c.pose_topic, qos)
            if c.twist_topic:
                self._twist[c.chain] = node.create_publisher(TwistStamped, c.twist_topic, qos)
        for arm in mapping.arms:
            c = arm.config
            if c.trajectory_topic:
                self._trajectory[c.chain] = node.create_publisher(JointTrajectory, c.trajectory_topic, qos)
            if c.forward_topic:
                self._forward[c.chain] = node.create_publisher(Float64MultiArray, c.forward_topic, qos)

    def publish(self, commands: Commands, stamp: TimeMsg) -> None:
        """Publish one round: each vehicle's setpoints stamped ``stamp``, each arm's commands."""
        for vehicle, raw in commands.raws:
            target = PositionTarget(coordinate_frame=raw.coordinate_frame, type_mask=raw.type_mask,
                                    yaw=raw.yaw, yaw_rate=raw.yaw_rate)
            target.header.stamp, target.header.frame_id = stamp, raw.frame_id
            target.position.x, target.position.y, target.position.z = raw.position
            target.velocity.x, target.velocity.y, target.velocity.z = raw.velocity
            self._raw[vehicle.config.chain].publish(target)
        for vehicle, pose in commands.poses:
            out = PoseStamped()
            out.header.stamp, out.header.frame_id = stamp, pose.frame_id
            out.pose.position.x, out.pose.position.y, out.pose.position.z = pose.position
            o = out.pose.orientation
            o.x, o.y, o.z, o.w = pose.orientation
            self._pose[vehicle.config.chain].publish(out)
        for vehicle, twist in commands.twists:
            moving = TwistStamped()
            moving.header.stamp, moving.header.frame_id = stamp, twist.frame_id
            moving.twist.linear.x, moving.twist.linear.y, moving.twist.linear.z = twist.linear
            moving.twist.angular.x, moving.twist.angular.y, moving.twist.angular.z = twist.angular
            self._twist[vehicle.config.chain].publish(moving)
        for arm, command in commands.arms:
            chain = arm.config.chain
            if chain in self._trajectory:
                seconds = arm.config.time_from_start
                point = JointTrajectoryPoint(positions=command.positions,
                                             velocities=command.velocities if arm.config.trajectory_velocities else [],
                                             time_from_start=DurationMsg(sec=int(seconds),
                                                                         nanosec=round((seconds % 1.0) * 1e9)))
                self._trajectory[chain].publish(JointTrajectory(joint_names=command.joint_names, points=[point]))
            if chain in self._forward:
                self._forward[chain].publish(Float64MultiArray(data=command.positions))
