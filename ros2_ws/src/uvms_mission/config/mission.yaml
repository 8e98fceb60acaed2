# Parameters of the mission node.
/**/uvms_mission:  # the node in any namespace (run_suite --namespace)
  ros__parameters:
    scenario: package://uvms_core/scenarios/7.1.1.yaml   # path, or package://<pkg>/<path>
    use_sim_time: true
    switching: smooth     # smooth: handoffs and weight blends at switches | abrupt: the thesis's switching
    recorders: 0          # recording subscriptions the streams wait for before their first message (run_suite: 1)
    feedback_period: 0.1  # s of task time between two feedback messages of the running task goal (uvms/execute_task)
    servo_timeout: 0.2    # s without a twist on uvms/servo_twist before the servo decelerates to a hold
    servo_max_velocity: 0.5      # m/s or rad/s per task variable; faster twists are refused
    servo_max_acceleration: 2.0  # m/s² or rad/s² of the servo's shaped rates
    joint_states_owner: uvms_sim,uvms_bridge  # the node(s) whose q_a it takes (docs/nodes.md#command-authority)
    executor: events      # events (rclpy EventsExecutor, faster) | single_threaded (rclpy's default executor)
