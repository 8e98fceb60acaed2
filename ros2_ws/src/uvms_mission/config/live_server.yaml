# Parameters of the live Foxglove server (uvms_mission live_server_node).
/**/uvms_live_server:  # the node in any namespace
  ros__parameters:
    host: 127.0.0.1       # this machine only; 0.0.0.0 serves every interface (the topside laptop's network)
    port: 8765            # TCP port of the WebSocket server (0: a free one, logged)
    use_sim_time: false   # messages are logged with their receive time on the wall clock
    executor: events      # events (rclpy EventsExecutor) | single_threaded (rclpy's default executor)
