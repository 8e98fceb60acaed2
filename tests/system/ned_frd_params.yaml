# Bridge parameters of the DDS message test: NED/FRD controller, degrees and millimetres-free
# revolute joints in degrees with signs and offsets, every output enabled, body-frame twist.
uvms_bridge:
  ros__parameters:
    scenario: package://uvms_bridge/scenarios/bluerov2_5fn_arm.yaml
    use_sim_time: false
    expected_subscribers: 1      # the test's probe
    start_delay: 0.1
    vehicles:
      v1:
        world: ned
        body: frd
        world_frame_id: world_ned
        body_frame_id: rov_frd
        angle_unit: deg
        origin: {x: 0.0, y: 0.0, z: 0.0, roll: 0.0, pitch: 0.0, yaw: 0.0}
        setpoint: separate       # a NED/FRD controller taking pose and twist setpoints
        pose_topic: /rov/pose_setpoint
        twist_topic: /rov/twist_setpoint
        twist_frame: body
        odometry_topic: /rov/odometry
        feedback_timeout: 0.5
    arms:
      m1:
        joint_names: [jaw, base, shoulder, elbow, wrist]
        joints:
          jaw: {fixed: 12.5, unit: mm}
          base: {variable: q_m1, unit: deg, sign: -1.0, offset: 90.0}
          shoulder: {variable: q_m2, unit: deg}
          elbow: {variable: q_m3, unit: rad, sign: -1.0}
          wrist: {variable: q_m4, unit: rad, offset: 0.5}
        trajectory_topic: /arm/joint_trajectory
        forward_topic: /arm/commands
        time_from_start: 1.25
        trajectory_velocities: true
        joint_states_topic: /arm/joint_states
        feedback_timeout: 0.5
