"""The bridge's configuration: ROS parameters of node ``uvms_bridge``, validated at start (no rclpy).

The mapping lives in ordinary ROS 2 parameters (nested keys in a
``--params-file``, dotted names for ``-p``), e.g. ``vehicles.v1.world``.
Nothing is evaluated: every value is data of a fixed type. Every problem is a
:class:`BridgeConfigError` naming the file and line where the parameter was
set (found in the ``--params-file`` files), the parameter name and the
reason, e.g.::

    config/bluerov2_5fn_arm.yaml:31: vehicles.v1.world: 'nwu' is not a world frame convention (use one of: enu, ned)

Parameters (units and frames; defaults in brackets):

- ``suite.world`` [enu], ``suite.body`` [flu]: axes of the suite's own world
  and vehicle-body frames (the scenario's x, y, z, yaw, pitch, roll are in
  them, ``R = Rz(yaw) Ry(pitch) Rx(roll)``);
- ``vehicles.<chain>``, one per vehicle chain of the scenario:
  ``world`` / ``body`` (controller axis conventions, required),
  ``world_frame_id`` / ``body_frame_id`` (header frame names, required),
  ``origin.{x,y,z}`` (m) and ``origin.{roll,pitch,yaw}`` (``angle_unit``):
  pose of the suite world frame in the controller world frame [0],
  ``angle_unit`` [rad] (``rad`` | ``deg``), ``planar_z`` (m, suite world) for
  planar vehicles [0], ``setpoint`` [raw] (``raw``: one
  ``mavros_msgs/PositionTarget`` on ``setpoint_topic`` (required) with
  position, velocity, yaw and yaw rate, needs ``world: enu``, ``body: flu``;
  ``separate``: ``PoseStamped`` on ``pose_topic`` and ``TwistStamped`` on
  ``twist_topic``, empty: not published, with ``twist_frame`` [world]
  (``world`` | ``body``: axes of the twist setpoint); see
  :mod:`uvms_bridge.ardusub` for why ArduSub needs ``raw``),
  ``odometry_topic`` (required), ``feedback_timeout`` (s) [0.1];
- ``arms.<chain>``, one per arm chain of the scenario: ``joint_names`` (the
  controller's joint order, required), ``joints.<controller joint>`` with
  ``variable`` (scenario variable), ``unit`` [rad] (``rad`` | ``deg`` | ``m`` |
  ``mm``), ``sign`` [1] (±1) and ``offset`` [0] (controller value, in
  ``unit``, at variable 0), or ``fixed`` (a constant command in ``unit``, for
  joints the scenario does not model, e.g. a jaw); ``trajectory_topic``,
  ``forward_topic`` (empty: not published), ``time_from_start`` (s) [0.05],
  ``trajectory_velocities`` [true], ``joint_states_topic`` (required),
  ``feedback_timeout`` (s) [0.05];
- ``expected_subscribers`` [2], ``start_delay`` (s) [0.5]: the bridge's
  clock starts once ``/uvms/joint_states`` has that many subscriptions
  (mission, guidance) and every feedback stream is fresh;
- ``command_rate`` [0]: Hz of command rounds at most (0: one per reference);
- ``qos.command_depth`` [10], ``qos.feedback_reliability`` [best_effort]
  (``best_effort`` | ``reliable``).

Every hardware chain of the scenario must be mapped, and every one of its
variables must appear exactly once in its map.

Modules: :mod:`~uvms_bridge.config.sources` (where a parameter was set: file
and line, or the command line), :mod:`~uvms_bridge.config.model` (the
scenario's hardware chains and the validated mapping, as data) and
:mod:`~uvms_bridge.config.validation` (:func:`parse_bridge_config`); their
public names are re-exported here.
"""

from __future__ import annotations

from uvms_bridge.config.model import (
                                      UNITS,
                                      ArmConfig,
                                      BridgeConfig,
                                      HardwareChain,
                                      JointMap,
                                      VehicleConfig,
                                      hardware_chains,
)
from uvms_bridge.config.sources import (
                                      NODE_NAME,
                                      BridgeConfigError,
                                      CommandLineSource,
                                      ParameterSource,
                                      ParamsFile,
                                      parameter_sources,
                                      read_params_file,
)
from uvms_bridge.config.validation import (
                                      ANGLE_UNITS,
                                      FRAME_ID_PATTERN,
                                      IGNORED_PREFIXES,
                                      NODE_PARAMETERS,
                                      PRISMATIC_UNITS,
                                      REVOLUTE_UNITS,
                                      SETPOINT_MODES,
                                      TOPIC_PATTERN,
                                      load_bridge_config,
                                      parse_bridge_config,
)

__all__ = [
    "ANGLE_UNITS", "FRAME_ID_PATTERN", "IGNORED_PREFIXES", "NODE_NAME", "NODE_PARAMETERS", "PRISMATIC_UNITS",
    "REVOLUTE_UNITS", "SETPOINT_MODES", "TOPIC_PATTERN", "UNITS", "ArmConfig", "BridgeConfig", "BridgeConfigError",
    "CommandLineSource",
    "HardwareChain", "JointMap", "ParameterSource", "ParamsFile", "VehicleConfig", "hardware_chains",
    "load_bridge_config", "parameter_sources", "parse_bridge_config", "read_params_file",
]
