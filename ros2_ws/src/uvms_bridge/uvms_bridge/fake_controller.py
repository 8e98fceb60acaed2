"""Fake vehicle and arm controller for tests and benchmarks: speaks exactly the bridge's controller topics.

It reads the bridge's parameter file (``bridge_params_file``) and the
scenario it names, so it uses the same topics, frame names, axis conventions,
joint names and units as the bridge, and starts at the scenario's initial
configuration. Like an ArduSub ROV behind MAVROS and an arm behind
ros2_control it:

- takes ``mavros_msgs/PositionTarget`` on ``setpoint_topic`` (``setpoint:
  raw``) and ``PoseStamped`` / ``TwistStamped`` on ``pose_topic`` /
  ``twist_topic`` (``setpoint: separate``), each as the target MAVROS makes of
  it, and enters the guided submode ArduSub picks from its type mask
  (:func:`~uvms_bridge.ardusub.guided_submode`: position + velocity →
  ``posvel``, position → ``position``, velocity → ``velocity``); in its own
  world frame it then moves with a first-order lag (``vehicle_time_constant``
  s) towards the target position (``posvel``, ``position``) plus the target
  velocity (``posvel``, ``velocity``; zero when older than
  ``feedforward_timeout`` s), turns towards the target heading (or keeps its
  own) plus the yaw rate, and holds roll and pitch level as ArduSub does
  (rotation by the matrix exponential of the attitude error);
- reports its submode, the switches between submodes and the targets per
  submode (:class:`~uvms_bridge.ardusub.SubmodeLog`) once a second on
  ``/diagnostics`` (status ``fake_controller: ardusub <chain>``, key-values)
  and in a log line when it stops (``ArduSub guided submodes of <chain>: ...``);
- moves each arm joint towards the latest ``JointTrajectory`` point (with its
  velocities as feed forward) or, for an arm without a trajectory topic, the
  ``Float64MultiArray`` command, with lag ``arm_time_constant`` s;
- publishes ``nav_msgs/Odometry`` at ``odometry_rate`` Hz and
  ``sensor_msgs/JointState`` at ``joint_state_rate`` Hz, each showing the state
  ``*_delay`` s ago (stamped with that measurement time) plus Gaussian noise
  (``position_noise`` m, ``angle_noise`` rad, ``joint_noise`` rad or m, seeded
  by ``seed``), reliable QoS as joint_state_broadcaster uses.

``fake_controller/stop`` (std_msgs/String ``odometry``, ``joint_states`` or
``all``) stops those streams for good: how tests cut the feedback.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, TwistStamped
from mavros_msgs.msg import PositionTarget
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectory

from uvms_bridge.ardusub import (
    POSE_TYPE_MASK,
    TWIST_TYPE_MASK,
    GuidedTarget,
    SubmodeLog,
    guided_target,
    heading,
    level_rotation,
)
from uvms_bridge.config import BridgeConfigError, hardware_chains, load_bridge_config, read_params_file
from uvms_bridge.frames import quaternion_from_rotation, rotation_from_quaternion
from uvms_bridge.mapping import ArmMapping, BridgeMapping, VehicleMapping
from uvms_ros import topics
from uvms_ros.node_support import run_node
from uvms_ros.parameters import NON_NEGATIVE, POSITIVE, NodeConfigurationError, declare

MAX_SUBSTEP = 0.004  # s: longest Euler step of the plant between events


def so3_exp(rotation_vector: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (rad), Rodrigues' formula."""
    angle = float(np.linalg.norm(rotation_vector))
    if angle < 1e-12:
        return np.eye(3)
    k = rotation_vector / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * kx @ kx


def so3_log(rotation: np.ndarray) -> np.ndarray:
    """Rotation vector (rad) of a rotation matrix (angles below π)."""
    cos_angle = max(-1.0, min(1.0, (np.trace(rotation) - 1.0) / 2.0))
    angle = math.acos(cos_angle)
    skew = np.array([rotation[2, 1] - rotation[1, 2], rotation[0, 2] - rotation[2, 0], rotation[1, 0] - rotation[0, 1]])
    if angle < 1e-9:
        return 0.5 * skew
    return angle / (2.0 * math.sin(angle)) * skew


@dataclass
class VehiclePlant:
    """One vehicle in the controller's world frame: position (m), body-to-world rotation, world velocities,
    and ArduSub's guided target (submode, position, heading, velocity and yaw rate with their arrival)."""

    mapping: VehicleMapping
    position: np.ndarray
    rotation: np.ndarray
    target: GuidedTarget
    target_time: float = -math.inf    # monotonic s of the target (its velocity and yaw rate expire)
    linear: np.ndarray = None          # type: ignore[assignment]  # m/s, world
    angular: np.ndarray = None         # type: ignore[assignment]  # rad/s, world
    submodes: SubmodeLog = None        # type: ignore[assignment]


@dataclass
class ArmPlant:
    """One arm in controller units: joint positions and velocities in ``joint_names`` order."""

    mapping: ArmMapping
    positions: np.ndarray
    target: np.ndarray
    feedforward: np.ndarray
    velocities: np.ndarray


class FakeController(Node):
    """A vehicle + arm controller stand-in with realistic rates, delays and noise."""

    def __init__(self) -> None:
        super().__init__("fake_controller")
        from uvms_core.scenario import resolve_scenario_file
        from uvms_core.scene_builder import load_and_build

        params_file = declare(self, "bridge_params_file", "", "the bridge's parameter file (a path or "
                              "package://<pkg>/<path>): its topics, frames, joints and units")
        if not params_file:
            raise NodeConfigurationError("bridge_params_file must name the bridge's parameter file")
        params_file = str(resolve_scenario_file(params_file))  # a path or package://<pkg>/<path>
        scenario = declare(self, "scenario", "", "scenario file (a path or package://<pkg>/<path>); empty: the "
                           "bridge_params_file's") or read_params_file(params_file).values.get("scenario", "")
        if not scenario:
            raise NodeConfigurationError(f"no scenario: set 'scenario' here or in {params_file}")
        self._tau_vehicle = float(declare(self, "vehicle_time_constant", 0.3, "s: first-order lag of a vehicle "
                                          "towards its pose setpoint", POSITIVE))
        self._tau_arm = float(declare(self, "arm_time_constant", 0.05, "s: first-order lag of an arm joint towards "
                                      "its command", POSITIVE))
        self._ff_timeout = float(declare(self, "feedforward_timeout", 0.2, "s: age after which a target's velocity and "
                                         "yaw rate no longer count (ArduSub: velocity timeout)", POSITIVE))
        odometry_rate = float(declare(self, "odometry_rate", 50.0, "Hz of the odometry", POSITIVE))
        joint_state_rate = float(declare(self, "joint_state_rate", 100.0, "Hz of the joint states", POSITIVE))
        self._odometry_delay = float(declare(self, "odometry_delay", 0.02, "s: age of the state an odometry "
                                             "message shows", NON_NEGATIVE))
        self._joint_state_delay = float(declare(self, "joint_state_delay", 0.005, "s: age of the state a joint "
                                                "state message shows", NON_NEGATIVE))
        self._position_noise = float(declare(self, "position_noise", 0.002, "m: standard deviation of the Gaussian "
                                             "noise on odometry positions", NON_NEGATIVE))
        self._angle_noise = float(declare(self, "angle_noise", 0.002, "rad: standard deviation of the Gaussian noise "
                                          "on odometry angles", NON_NEGATIVE))
        self._joint_noise = float(declare(self, "joint_noise", 0.001, "rad or m: standard deviation of the Gaussian "
                                          "noise on joint positions", NON_NEGATIVE))
        self._rng = np.random.default_rng(int(declare(self, "seed", 1, "seed of the noise", NON_NEGATIVE)))
        built = load_and_build(scenario)
        initial = built.positions()
        config = load_bridge_config([params_file], hardware_chains(built.scenario, initial),
                                    {"scenario": scenario})
        mapping = BridgeMapping(config)
        self._vehicles: list[VehiclePlant] = []
        for vehicle in mapping.vehicles:
            p, r = vehicle.controller_pose([initial[v] for v in vehicle.variables])
            hold = GuidedTarget("position", p.copy(), None, heading(r), None)  # guided mode starts holding
            self._vehicles.append(VehiclePlant(vehicle, p, r, hold, linear=np.zeros(3), angular=np.zeros(3),
                                               submodes=SubmodeLog()))
        self._arms: list[ArmPlant] = []
        for arm in mapping.arms:
            command = arm.command(initial, {v: 0.0 for v in arm.variables})
            c = np.array(command.positions)
            self._arms.append(ArmPlant(arm, c.copy(), c.copy(), np.zeros(len(c)), np.zeros(len(c))))
        self._last_advance = time.monotonic()
        self._history: deque = deque()  # (monotonic s, snapshot), oldest first
        self._record(self._last_advance)
        self._stopped: set[str] = set()
        for plant in self._vehicles:
            c = plant.mapping.config
            if c.setpoint == "raw":
                self.create_subscription(PositionTarget, c.setpoint_topic, self._raw_callback(plant), 10)
            if c.pose_topic:
                self.create_subscription(PoseStamped, c.pose_topic, self._pose_callback(plant), 10)
            if c.twist_topic:
                self.create_subscription(TwistStamped, c.twist_topic, self._twist_callback(plant), 10)
        for arm_plant in self._arms:
            c = arm_plant.mapping.config
            if c.trajectory_topic:
                self.create_subscription(JointTrajectory, c.trajectory_topic,
                                         self._trajectory_callback(arm_plant), 10)
            if c.forward_topic and not c.trajectory_topic:  # a trajectory controller, else a forward one
                self.create_subscription(Float64MultiArray, c.forward_topic,
                                         self._forward_callback(arm_plant), 10)
        self._odometry_pubs = [self.create_publisher(Odometry, p.mapping.config.odometry_topic, 10)
                               for p in self._vehicles]
        self._joint_pubs = [self.create_publisher(JointState, a.mapping.config.joint_states_topic, 10)
                            for a in self._arms]
        self.create_subscription(String, "fake_controller/stop", self._on_stop, 10)
        self._diagnostics = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, topics.stream_qos())
        if self._vehicles:
            self.create_timer(1.0, self._report_submodes)
            self.create_timer(1.0 / odometry_rate, self._publish_odometry)
        if self._arms:
            self.create_timer(1.0 / joint_state_rate, self._publish_joint_states)
        self.get_logger().info(f"fake controller for {params_file}: odometry {odometry_rate} Hz "
                               f"(+{self._odometry_delay} s), joint states {joint_state_rate} Hz "
                               f"(+{self._joint_state_delay} s)")

    # ------------------------------------------------------------------ plant
    def _advance(self) -> None:
        """Integrate the plant from the last event to now (Euler substeps of at most MAX_SUBSTEP)."""
        now = time.monotonic()
        elapsed = now - self._last_advance
        steps = max(1, math.ceil(elapsed / MAX_SUBSTEP))
        dt = elapsed / steps
        for plant in self._vehicles:
            target, c = plant.target, plant.mapping.config
            fresh = now - plant.target_time <= self._ff_timeout
            v_ff = target.velocity if fresh and target.velocity is not None else np.zeros(3)
            w_ff = np.array([0.0, 0.0, target.yaw_rate if fresh and target.yaw_rate is not None else 0.0])
            for _ in range(steps):
                # velocity submode: no position target (the vehicle goes where the velocity takes it)
                goal = plant.position if target.position is None else target.position
                yaw = heading(plant.rotation) if target.yaw is None else target.yaw
                attitude = level_rotation(yaw, c.world, c.body)  # roll and pitch held level
                plant.linear = v_ff + (goal - plant.position) / self._tau_vehicle
                plant.angular = w_ff + so3_log(attitude @ plant.rotation.T) / self._tau_vehicle
                plant.position = plant.position + dt * plant.linear
                plant.rotation = so3_exp(dt * plant.angular) @ plant.rotation
        for arm in self._arms:
            for _ in range(steps):
                arm.velocities = arm.feedforward + (arm.target - arm.positions) / self._tau_arm
                arm.positions = arm.positions + dt * arm.velocities
        self._last_advance = now
        self._record(now)

    def _record(self, now: float) -> None:
        snapshot = ([(p.position.copy(), p.rotation.copy(), np.copy(p.linear), np.copy(p.angular))
                     for p in self._vehicles], [(a.positions.copy(), a.velocities.copy()) for a in self._arms])
        self._history.append((now, snapshot))
        keep = max(self._odometry_delay, self._joint_state_delay) + 0.1  # s of history the delays need
        while len(self._history) > 2 and self._history[1][0] < now - keep:
            self._history.popleft()

    def _state_at(self, t: float) -> tuple:
        """The newest recorded state not after ``t`` (monotonic s), or the oldest one."""
        chosen = self._history[0][1]
        for stamp, snapshot in self._history:
            if stamp > t:
                break
            chosen = snapshot
        return chosen

    # ------------------------------------------------------------------ commands
    def _set_target(self, plant: VehiclePlant, type_mask: int, position: np.ndarray, velocity: np.ndarray,
                    yaw: float, yaw_rate: float) -> None:
        """Take one target as ArduSub does: its submode from ``type_mask`` (counted), or drop it."""
        self._advance()
        target = guided_target(type_mask, position, velocity, yaw, yaw_rate)
        plant.submodes.add(None if target is None else target.submode)
        if target is not None:
            plant.target, plant.target_time = target, time.monotonic()

    def _raw_callback(self, plant: VehiclePlant):
        def on_raw(msg: PositionTarget) -> None:
            if msg.coordinate_frame != PositionTarget.FRAME_LOCAL_NED:
                self.get_logger().warning(f"position target in coordinate_frame {msg.coordinate_frame} ignored "
                                          f"(this controller takes FRAME_LOCAL_NED only)", once=True)
                return
            p, v = msg.position, msg.velocity
            self._set_target(plant, msg.type_mask, np.array([p.x, p.y, p.z]), np.array([v.x, v.y, v.z]),
                             msg.yaw, msg.yaw_rate)
        return on_raw

    def _pose_callback(self, plant: VehiclePlant):
        def on_pose(msg: PoseStamped) -> None:
            if msg.header.frame_id != plant.mapping.config.world_frame_id:
                self.get_logger().warning(f"pose setpoint in frame {msg.header.frame_id!r} ignored", once=True)
                return
            p, o = msg.pose.position, msg.pose.orientation
            yaw = heading(rotation_from_quaternion((o.x, o.y, o.z, o.w)))
            self._set_target(plant, POSE_TYPE_MASK, np.array([p.x, p.y, p.z]), np.zeros(3), yaw, 0.0)
        return on_pose

    def _twist_callback(self, plant: VehiclePlant):
        def on_twist(msg: TwistStamped) -> None:
            c = plant.mapping.config
            linear = np.array([msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z])
            angular = np.array([msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z])
            if msg.header.frame_id == c.body_frame_id:
                linear, angular = plant.rotation @ linear, plant.rotation @ angular
            elif msg.header.frame_id != c.world_frame_id:
                self.get_logger().warning(f"twist setpoint in frame {msg.header.frame_id!r} ignored", once=True)
                return
            self._set_target(plant, TWIST_TYPE_MASK, np.zeros(3), linear, 0.0, float(angular[2]))
        return on_twist

    def _trajectory_callback(self, arm: ArmPlant):
        index = {n: i for i, n in enumerate(arm.mapping.joint_names)}

        def on_trajectory(msg: JointTrajectory) -> None:
            if not msg.points:
                return
            self._advance()
            point = msg.points[-1]
            for j, name in enumerate(msg.joint_names):
                if name in index and j < len(point.positions):
                    arm.target[index[name]] = point.positions[j]
                    arm.feedforward[index[name]] = point.velocities[j] if j < len(point.velocities) else 0.0
        return on_trajectory

    def _forward_callback(self, arm: ArmPlant):
        def on_forward(msg: Float64MultiArray) -> None:
            if len(msg.data) != len(arm.target):
                self.get_logger().warning(f"forward command with {len(msg.data)} values ignored", once=True)
                return
            self._advance()
            arm.target = np.array(msg.data, dtype=float)
            if not arm.mapping.config.trajectory_topic:
                arm.feedforward = np.zeros(len(arm.target))
        return on_forward

    def _report_submodes(self) -> None:
        """One /diagnostics status per vehicle: its guided submode, switches and targets per submode."""
        status = [DiagnosticStatus(level=DiagnosticStatus.OK, name=f"fake_controller: ardusub {p.mapping.config.chain}",
                                   message=f"guided submode {p.submodes.current or 'none'}",
                                   values=[KeyValue(key=k, value=v) for k, v in p.submodes.values().items()])
                  for p in self._vehicles]
        array = DiagnosticArray(status=status)
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics.publish(array)

    def destroy_node(self) -> None:
        """Log each vehicle's submode summary (the stop report), then destroy the node."""
        for plant in self._vehicles:
            self.get_logger().info(f"ArduSub guided submodes of {plant.mapping.config.chain}: "
                                   f"{plant.submodes.summary()}")
        super().destroy_node()

    def _on_stop(self, msg: String) -> None:
        streams = {"all": {"odometry", "joint_states"}}.get(msg.data, {msg.data})
        self._stopped |= streams
        self.get_logger().info(f"feedback stopped: {sorted(self._stopped)}")

    # ------------------------------------------------------------------ feedback
    def _stamp(self, delay: float):
        return (self.get_clock().now() - rclpy_duration(delay)).to_msg()

    def _publish_odometry(self) -> None:
        if "odometry" in self._stopped:
            return
        self._advance()
        vehicles, _ = self._state_at(time.monotonic() - self._odometry_delay)
        stamp = self._stamp(self._odometry_delay)
        for plant, publisher, (position, rotation, linear, angular) in zip(self._vehicles, self._odometry_pubs,
                                                                            vehicles):
            c = plant.mapping.config
            position = position + self._rng.normal(0.0, self._position_noise, 3)
            rotation = so3_exp(self._rng.normal(0.0, self._angle_noise, 3)) @ rotation
            msg = Odometry()
            msg.header.stamp, msg.header.frame_id, msg.child_frame_id = stamp, c.world_frame_id, c.body_frame_id
            msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = position.tolist()
            o = msg.pose.pose.orientation
            o.x, o.y, o.z, o.w = quaternion_from_rotation(rotation)
            v_body, w_body = rotation.T @ linear, rotation.T @ angular
            msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.linear.z = v_body.tolist()
            msg.twist.twist.angular.x, msg.twist.twist.angular.y, msg.twist.twist.angular.z = w_body.tolist()
            publisher.publish(msg)

    def _publish_joint_states(self) -> None:
        if "joint_states" in self._stopped:
            return
        self._advance()
        _, arms = self._state_at(time.monotonic() - self._joint_state_delay)
        stamp = self._stamp(self._joint_state_delay)
        for plant, publisher, (positions, velocities) in zip(self._arms, self._joint_pubs, arms):
            factors = np.array([j.factor for j in plant.mapping.config.joints])
            noisy = positions + self._rng.normal(0.0, self._joint_noise, len(positions)) * factors
            msg = JointState(name=plant.mapping.joint_names, position=noisy.tolist(), velocity=velocities.tolist())
            msg.header.stamp = stamp
            publisher.publish(msg)


def rclpy_duration(seconds: float):
    """An rclpy Duration of ``seconds``."""
    from rclpy.duration import Duration

    return Duration(nanoseconds=round(seconds * 1e9))


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_bridge fake_controller``."""
    from uvms_core.scenario import ScenarioError

    run_node(FakeController, "fake_controller", (BridgeConfigError, ScenarioError, NodeConfigurationError), args)
