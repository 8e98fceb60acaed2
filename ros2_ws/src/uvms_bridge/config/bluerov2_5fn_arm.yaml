# Bridge parameters for a BlueROV2-class ROV (ArduSub behind MAVROS) carrying a
# 5-function arm (Reach-Alpha-5-like: 4 revolute joints axis_e..axis_b + jaw axis_a)
# driven by ros2_control. Run:
#   bridge_node --ros-args --params-file <share>/uvms_bridge/config/bluerov2_5fn_arm.yaml
# Walkthrough: docs/connect-your-rov.md. Units: m, s, and the angle units stated per key.
uvms_bridge:
  ros__parameters:
    # The scenario guidance and mission run (same file for all three nodes): its hardware
    # chains are what this file maps; its step is the tick of /uvms/joint_states.
    scenario: package://uvms_bridge/scenarios/bluerov2_5fn_arm.yaml
    use_sim_time: false          # real time: the bridge is the clock of the run
    executor: events
    # Guidance reads q_a from here, released once the mission answered the tick: start guidance with
    # -r /uvms/joint_states:=/uvms/joint_states_sequenced ("" = guidance reads /uvms/joint_states).
    guidance_topic: /uvms/joint_states_sequenced
    expected_subscribers: 1      # /uvms/joint_states subscriptions before t = 0: the mission (+1 per recorder)
    command_rate: 0.0            # Hz: at most this many command rounds per second (0: one per reference)
    start_delay: 0.5             # s between everything ready and t = 0
    reference_window: 0.5        # s of task time a reference may lag the newest q_a (older: not forwarded)
    reference_joint_states_owner: uvms_guidance  # the only node whose q_r is forwarded
    task_reference_owner: uvms_mission           # the only node whose task samples move the clock
    suite:
      world: enu                 # the scenario's world axes (z up)
      body: flu                  # the scenario's vehicle body axes (x forward, z up)
    qos:
      command_depth: 10          # keep-last depth of the reliable command publishers
      feedback_reliability: best_effort   # best_effort matches reliable and best-effort publishers
    vehicles:
      v1:                        # scenario chain v1: q_v1..q_v6 = x, y, z, yaw, pitch, roll
        world: enu               # MAVROS converts ArduSub's NED to ENU ...
        body: flu                # ... and FRD to FLU (REP 103)
        world_frame_id: map      # frame of /mavros/local_position/odom and of the setpoints
        body_frame_id: base_link # child frame of that odometry
        angle_unit: deg          # unit of the origin angles below
        origin:                  # the suite world frame in MAVROS's local frame (m, deg)
          x: 0.0
          y: 0.0
          z: 0.0
          roll: 0.0
          pitch: 0.0
          yaw: 0.0
        # One mavros_msgs/PositionTarget per command: position + velocity feed-forward + yaw + yaw rate,
        # ArduSub's posvel submode. (setpoint: separate sends PoseStamped and TwistStamped on
        # pose_topic / twist_topic instead, which ArduSub takes as two targets: it switches between its
        # position and velocity submodes on every message. See docs/connect-your-rov.md.)
        setpoint: raw
        setpoint_topic: /mavros/setpoint_raw/local       # mavros_msgs/PositionTarget (ENU, FLU)
        odometry_topic: /mavros/local_position/odom      # nav_msgs/Odometry
        feedback_timeout: 0.1    # s: odometry older than this pauses the run (ArduSub streams ~50 Hz)
    arms:
      m1:                        # scenario chain m1: q_m1..q_m4
        joint_names: [axis_e, axis_d, axis_c, axis_b, axis_a]   # controller order (forward controller)
        joints:
          axis_e: {variable: q_m1, unit: rad, sign: 1.0, offset: 0.0}   # base rotate
          axis_d: {variable: q_m2, unit: rad, sign: 1.0, offset: 0.0}   # shoulder
          axis_c: {variable: q_m3, unit: rad, sign: 1.0, offset: 0.0}   # elbow
          axis_b: {variable: q_m4, unit: rad, sign: 1.0, offset: 0.0}   # wrist rotate
          axis_a: {fixed: 0.0, unit: m}                                 # jaw: not in the scenario, held
        trajectory_topic: /arm_controller/joint_trajectory        # trajectory_msgs/JointTrajectory (JTC)
        forward_topic: /forward_position_controller/commands      # std_msgs/Float64MultiArray
        time_from_start: 0.05    # s: when the single trajectory point is due
        trajectory_velocities: true   # send the reference velocities (feed forward) with the point
        joint_states_topic: /joint_states                         # sensor_msgs/JointState
        feedback_timeout: 0.05   # s: joint states older than this pause the run
