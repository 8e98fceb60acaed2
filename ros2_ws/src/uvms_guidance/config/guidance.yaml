# Parameters of the guidance node.
/**/uvms_guidance:  # the node in any namespace (run_suite --namespace)
  ros__parameters:
    scenario: package://uvms_core/scenarios/7.1.1.yaml   # path, or package://<pkg>/<path>
    use_sim_time: true
    recorders: 0          # recording subscriptions the streams wait for before their first message (run_suite: 1)
    mode: lockstep        # lockstep: every step as soon as q_a(t_k) and step k's q_d are in | realtime: the newest
    rate: 100.0           # Hz of the realtime watchdog timer (holds a step whose inputs are late)
    stale_timeout: 0.1    # s of wall time after which realtime inputs are stale (hold + diagnostic)
    max_joint_rate: 10.0  # m/s or rad/s: a measured joint moving faster is a measurement fault (hold)
    # The nodes it takes its inputs from alone (docs/nodes.md#command-authority):
    active_chain_owner: uvms_mission
    task_reference_owner: uvms_mission
    joint_states_owner: uvms_sim,uvms_bridge
    executor: events      # events (rclpy EventsExecutor, faster) | single_threaded (rclpy's default executor)
