# Parameters of the scene-view node (uvms_mission scene_view_node).
/**/uvms_scene_view:  # the node in any namespace (run_suite --namespace)
  ros__parameters:
    scenario: package://uvms_core/scenarios/7.1.1.yaml   # path, or package://<pkg>/<path>
    use_sim_time: true    # diagnostics on the run's time base (false beside a realtime bridge)
    rate: 10.0            # marker arrays per second of joint-state stamps (Hz)
    frame_id: world       # frame of the markers: the scene's world frame
    recorders: 0          # recording subscriptions the first messages wait for (run_suite: 1)
    joint_states_owner: uvms_sim,uvms_bridge        # docs/nodes.md#command-authority
    task_reference_owner: uvms_mission
    executor: events      # events (rclpy EventsExecutor) | single_threaded (rclpy's default executor)
