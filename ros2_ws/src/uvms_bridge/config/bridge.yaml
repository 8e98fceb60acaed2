# Parameters of the bridge node (uvms_bridge bridge_node) for the suite's default
# scenario (7.1.1: planar vehicle q_v1..q_v3 = x, y, yaw and a 3-joint arm q_m1..q_m3).
# Every key is explained in docs/connect-your-rov.md; a BlueROV2 + 5-function arm
# example is bluerov2_5fn_arm.yaml. Units: m, s, and the angle units stated per key.
uvms_bridge:
  ros__parameters:
    scenario: package://uvms_core/scenarios/7.1.1.yaml   # path, or package://<pkg>/<path>
    use_sim_time: false
    executor: events
    expected_subscribers: 2      # /uvms/joint_states subscriptions (mission, guidance) before t = 0
    start_delay: 0.5             # s
    reference_window: 0.5        # s of task time a reference may lag the newest q_a (older: not forwarded)
    reference_joint_states_owner: uvms_guidance  # the only node whose q_r is forwarded
    task_reference_owner: uvms_mission           # the only node whose task samples move the clock
    suite:
      world: enu                 # enu | ned: axes of the scenario's world frame
      body: flu                  # flu | frd: axes of the scenario's vehicle body frame
    vehicles:
      v1:
        world: enu               # enu | ned: the controller's world axes
        body: flu                # flu | frd: the controller's body axes
        world_frame_id: map
        body_frame_id: base_link
        angle_unit: rad          # rad | deg, of the origin angles
        origin: {x: 0.0, y: 0.0, z: 0.0, roll: 0.0, pitch: 0.0, yaw: 0.0}
        planar_z: -2.0           # m: z of the planar vehicle in the suite world (2 m deep)
        setpoint: raw            # raw: one mavros_msgs/PositionTarget | separate: pose_topic + twist_topic
        setpoint_topic: /mavros/setpoint_raw/local   # planar: z = planar_z, vz = 0 (depth held)
        odometry_topic: /mavros/local_position/odom
        feedback_timeout: 0.1
    arms:
      m1:
        joint_names: [joint1, joint2, joint3]
        joints:
          joint1: {variable: q_m1, unit: rad}
          joint2: {variable: q_m2, unit: rad}
          joint3: {variable: q_m3, unit: rad}
        trajectory_topic: /arm_controller/joint_trajectory
        forward_topic: ""        # empty: no forward_position_controller output
        time_from_start: 0.05
        trajectory_velocities: true
        joint_states_topic: /joint_states
        feedback_timeout: 0.05
