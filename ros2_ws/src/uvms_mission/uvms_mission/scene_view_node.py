"""Scene-view node: the whole scene as ``visualization_msgs/MarkerArray`` and the robot description.

RViz and Foxglove show the scene from these two topics without TF:

- ``/uvms/scene_markers`` (MarkerArray, frame ``frame_id``, default ``world``,
  stamped with the joint states it shows): vehicles as boxes, arms as lines
  through their joints, end effectors, the task frame (end effector or object)
  with lines to its grasps, the task target and its path, obstacles with their
  safe distance as translucent spheres. One array at most every ``1 / rate``
  s of joint-state stamps (sim time in lockstep, so a recorded run holds the
  same arrays every time); each marker replaces the one of the same namespace
  and id before it.
- ``robot_description`` (``std_msgs/String``, latched): the URDF of the
  scenario's vehicles and arms, joints named as the scenario's variables
  (:mod:`uvms_core.robot_description`), for ``robot_state_publisher`` and
  RViz's RobotModel driven by ``/uvms/joint_states``.

Inputs: ``/uvms/joint_states`` (``q_a``) and ``/uvms/task_reference``
(``q_d``), each from its owner (:mod:`uvms_ros.authority`), and
``/uvms/environment`` (moved obstacles, checked as the mission checks them).
What the view does with them is :class:`uvms_mission.scene_view.SceneView`.
Both streams are taken raw and only what a frame needs is decoded: the joint
states of a frame's stamp (the others only have their header stamp read) and
the latest ``q_d`` stamped before it (:class:`StampedStream`). A decoded message with more entries than
the scene's variables is refused with a WARN diagnostic; unknown names and
non-finite values are not drawn, with a WARN whenever the refused names change.

Parameters: ``scenario``, ``rate`` (Hz of stamps), ``frame_id``, ``recorders``
(recording subscriptions the first messages wait for, :class:`~uvms_ros.node_support.StartGate`).
"""

from __future__ import annotations

from collections import deque
from typing import Any, Sequence

import numpy as np
from geometry_msgs.msg import Point, Vector3
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, String
from uvms_msgs.msg import Environment, TaskReference
from visualization_msgs.msg import Marker, MarkerArray

from uvms_core.lockstep import NANOSECONDS_PER_SECOND
from uvms_core.messages import JOINT_STATE_ARRAYS, TASK_REFERENCE_ARRAYS, environment_problem, oversized
from uvms_core.poses import pose_from_matrix
from uvms_core.robot_description import robot_description
from uvms_core.scenario import DEFAULT_SCENARIO, ScenarioError
from uvms_core.scenario.limits import variable_bound
from uvms_core.scene_builder import load_and_build
from uvms_mission.bag import CdrLayoutError, header_stamp_ns
from uvms_mission.scene_view import WAITING_SAMPLES, SceneFrame, SceneView
from uvms_ros import topics
from uvms_ros.authority import OwnedSubscription
from uvms_ros.conversions import pose_message, time_message
from uvms_ros.node_support import CountingNode, DiagnosticsReporter, StartGate, run_node
from uvms_ros.parameters import NON_NEGATIVE, POSITIVE, SCENARIO, NodeConfigurationError, declare

# Marker sizes (m) and colours (r, g, b, a)
LINK_WIDTH = 0.08
JOINT_DIAMETER = 0.16
END_EFFECTOR_DIAMETER = 0.22
TASK_FRAME_SIZE = 0.25
TARGET_DIAMETER = 0.3
PATH_WIDTH = 0.03
OBSTACLE_DIAMETER = 0.12
COLOURS = {
    "vehicles": (0.12, 0.47, 0.71, 0.8),
    "arms": (1.0, 0.5, 0.05, 1.0),
    "joints": (0.3, 0.3, 0.3, 1.0),
    "end_effectors": (1.0, 0.85, 0.1, 1.0),
    "task_frame": (0.17, 0.63, 0.17, 1.0),
    "grasps": (0.17, 0.63, 0.17, 1.0),
    "task_target": (0.84, 0.15, 0.16, 0.5),
    "task_path": (0.84, 0.15, 0.16, 0.8),
    "obstacles": (0.84, 0.15, 0.16, 1.0),
    "obstacle_margins": (0.84, 0.15, 0.16, 0.2),
}


class StampedStream:
    """Raw messages of one stream with their header stamps, kept until a frame takes the latest one stamped
    before it; only that one is decoded. At most ``limit`` are kept (beyond that the oldest go: a frame
    takes the latest before it, never an older one)."""

    def __init__(self, msg_type: Any, limit: int = WAITING_SAMPLES) -> None:
        self.msg_type = msg_type
        self._kept: deque[tuple[int, bytes]] = deque(maxlen=limit)

    def keep(self, stamp_ns: int, data: bytes) -> None:
        """Keep serialised ``data`` stamped ``stamp_ns``."""
        self._kept.append((stamp_ns, data))

    def latest_before(self, stamp_ns: int) -> tuple[int, Any] | None:
        """(stamp, decoded message) of the latest message stamped before ``stamp_ns``, the older ones dropped;
        None when none is."""
        latest = None
        while self._kept and self._kept[0][0] < stamp_ns:
            latest = self._kept.popleft()
        return None if latest is None else (latest[0], deserialize_message(latest[1], self.msg_type))


def _point(position: np.ndarray) -> Point:
    return Point(x=float(position[0]), y=float(position[1]), z=float(position[2]))


def _marker(namespace: str, index: int, kind: int, scale: Sequence[float], transform: np.ndarray | None = None,
            points: np.ndarray | None = None) -> Marker:
    """One ADD marker of ``namespace`` (its colour from :data:`COLOURS`) at ``transform`` (identity: the
    frame itself) with ``points`` (m)."""
    marker = Marker(ns=namespace, id=index, type=kind, action=Marker.ADD,
                    pose=pose_message(pose_from_matrix(np.eye(4) if transform is None else transform)),
                    scale=Vector3(x=float(scale[0]), y=float(scale[1]), z=float(scale[2])),
                    color=ColorRGBA(**dict(zip("rgba", COLOURS[namespace]))))
    if points is not None:
        marker.points = [_point(p) for p in points]
    return marker


def scene_markers(frame: SceneFrame, frame_id: str) -> MarkerArray:
    """The markers of one :class:`SceneFrame`, in ``frame_id`` and stamped with its joint states' time."""
    geometry = frame.geometry
    markers = [_marker("vehicles", k, Marker.CUBE, vehicle.size, vehicle.centre_pose())
               for k, vehicle in enumerate(geometry.vehicles)]
    for k, arm in enumerate(geometry.arms):
        markers.append(_marker("arms", k, Marker.LINE_STRIP, (LINK_WIDTH, 0, 0), points=arm.points))
        markers.append(_marker("joints", k, Marker.SPHERE_LIST, (JOINT_DIAMETER,) * 3, points=arm.points[:-1]))
        markers.append(_marker("end_effectors", k, Marker.SPHERE, (END_EFFECTOR_DIAMETER,) * 3, arm.end_pose))
    if geometry.task_frame is not None:
        markers.append(_marker("task_frame", 0, Marker.CUBE, (TASK_FRAME_SIZE,) * 3, geometry.task_frame))
        if geometry.grasps:
            lines = np.array([end for grasp in geometry.grasps for end in (geometry.task_frame[:3, 3], grasp)])
            markers.append(_marker("grasps", 0, Marker.LINE_LIST, (LINK_WIDTH / 2, 0, 0), points=lines))
    if frame.target is not None:
        markers.append(_marker("task_target", 0, Marker.SPHERE, (TARGET_DIAMETER,) * 3, frame.target))
        markers.append(_marker("task_path", 0, Marker.LINE_STRIP, (PATH_WIDTH, 0, 0), points=frame.path))
    for k, obstacle in enumerate(geometry.obstacles):
        at = np.eye(4)
        at[:3, 3] = obstacle.centre
        markers.append(_marker("obstacles", k, Marker.SPHERE, (OBSTACLE_DIAMETER,) * 3, at))
        markers.append(_marker("obstacle_margins", k, Marker.SPHERE, (2 * obstacle.safe_distance,) * 3, at))
    stamp = time_message(frame.stamp_ns)
    for marker in markers:
        marker.header.frame_id = frame_id
        marker.header.stamp = stamp
    return MarkerArray(markers=markers)


class SceneViewNode(CountingNode):
    """Markers of the scene at a set rate of joint-state stamps, and the scenario's URDF, latched."""

    def __init__(self, cli_args: list[str] | None = None) -> None:
        """``cli_args``: this node's own ROS arguments (:class:`~uvms_ros.node_support.CountingNode`)."""
        super().__init__("uvms_scene_view", "scene view", cli_args=cli_args)
        built = load_and_build(declare(self, "scenario", DEFAULT_SCENARIO, SCENARIO))
        rate = float(declare(self, "rate", 10.0, "marker arrays per second of joint-state stamps (Hz)", POSITIVE))
        self._frame_id = str(declare(self, "frame_id", "world", "frame of the markers: the scene's world frame"))
        recorders = int(declare(self, "recorders", 0, "recording subscriptions the first messages wait for",
                                NON_NEGATIVE))
        if not self._frame_id:
            raise NodeConfigurationError("frame_id must name a frame, got ''")
        self._view = SceneView(built, max(1, round(NANOSECONDS_PER_SECOND / rate)))
        self._bound = variable_bound(built.scenario.spec)
        self._obstacles = [obstacle.name for obstacle in built.scenario.spec.obstacles]
        self._refused_names: dict[str, list[str]] = {}
        self._desired = StampedStream(TaskReference)
        self._markers_pub = self.create_publisher(MarkerArray, topics.SCENE_MARKERS, topics.stream_qos())
        description_pub = self.create_publisher(String, topics.ROBOT_DESCRIPTION, topics.latched_qos())
        # The inputs are subscribed once the recorders matched the outputs: the sim, which waits for the
        # view's joint-state subscription before t = 0, then also waits for that match, and a short run
        # cannot end before the view's first messages can be recorded.
        self._gate = StartGate(self, [(self._markers_pub, recorders), (description_pub, recorders),
                                      (self.diagnostics.publisher, recorders)], on_open=self._subscribe)
        self.diagnostics.gate = self._gate
        self._gate.publish(description_pub, String(data=robot_description(built)))
        self.get_logger().info(f"scene of {built.scenario.spec.name!r} on {self._markers_pub.topic_name} at "
                               f"{rate:g} Hz of stamps, frame {self._frame_id!r}")

    def _subscribe(self) -> None:
        """The view's inputs: joint states and task reference (raw, from their owners), obstacles."""
        OwnedSubscription(self, self.diagnostics, JointState, topics.JOINT_STATES, self._on_joint_states,
                          topics.live_stream_qos(), raw=True)
        OwnedSubscription(self, self.diagnostics, TaskReference, topics.TASK_REFERENCE, self._on_desired,
                          topics.live_stream_qos(), raw=True)
        self.create_subscription(Environment, topics.ENVIRONMENT, self._on_environment, topics.latched_qos())

    def _refused(self, topic: str, msg: object, arrays: Sequence[str]) -> bool:
        """True (with a WARN) when an array of ``msg`` is longer than the scene's variables."""
        problem = oversized(msg, arrays, self._bound)
        if problem:
            self.diagnostics.report(DiagnosticsReporter.WARN, f"{topic} refused: {problem}")
        return bool(problem)

    def _report_names(self, topic: str, refused: list[str]) -> None:
        """A WARN when the names ``topic`` had refused change (not one per message)."""
        if refused != self._refused_names.get(topic, []):
            self._refused_names[topic] = refused
            if refused:
                self.diagnostics.report(DiagnosticsReporter.WARN, f"{topic}: not drawn: {refused} (no variable "
                                        "of the scene it may set, or not finite)")

    def _stamp(self, topic: str, data: bytes) -> int | None:
        """The header stamp of a raw message, or None (with a WARN) when it has none."""
        try:
            return header_stamp_ns(data)
        except CdrLayoutError as error:
            self.diagnostics.report(DiagnosticsReporter.WARN, f"{topic} refused: {error}")
            return None

    def _on_desired(self, data: bytes) -> None:
        stamp = self._stamp(topics.TASK_REFERENCE, data)
        if stamp is not None:
            self._desired.keep(stamp, data)

    def _on_joint_states(self, data: bytes) -> None:
        stamp = self._stamp(topics.JOINT_STATES, data)
        if stamp is None or not self._view.due(stamp):
            return
        msg = deserialize_message(data, JointState)
        if self._refused(topics.JOINT_STATES, msg, JOINT_STATE_ARRAYS):
            return
        latest = self._desired.latest_before(stamp)
        if latest is not None and not self._refused(topics.TASK_REFERENCE, latest[1], TASK_REFERENCE_ARRAYS):
            self._report_names(topics.TASK_REFERENCE, self._view.take_desired(latest[0], latest[1].name,
                                                                              latest[1].position))
        frame, refused = self._view.take_joint_states(stamp, msg.name, msg.position)
        self._report_names(topics.JOINT_STATES, refused)
        if frame is not None:
            self._gate.publish(self._markers_pub, scene_markers(frame, self._frame_id))

    def _on_environment(self, msg: Environment) -> None:
        problem, positions = environment_problem(msg, self._obstacles)
        if problem:
            self.diagnostics.report(DiagnosticsReporter.WARN, f"{topics.ENVIRONMENT} refused: {problem}")
            return
        self._view.moved_obstacles.update(positions)


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_mission scene_view_node``."""
    run_node(SceneViewNode, "uvms_scene_view", (ScenarioError, NodeConfigurationError), args)
