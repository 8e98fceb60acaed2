# Parameters of the recorder node (uvms_mission recorder_node).
/**/uvms_recorder:  # the node in any namespace (run_suite --namespace)
  ros__parameters:
    # Topics to record (relative ones in the node's namespace); the suite's topics by default. Suite topics with a fixed
    # type are subscribed at start, the others once a publisher appears.
    topics:
      - /clock
      - /diagnostics
      - uvms/joint_states
      - uvms/task_reference
      - uvms/reference_joint_states
      - uvms/active_chain
      - uvms/operating_state
      - uvms/guidance_status
      - uvms/environment
      - uvms/scene_markers
      - robot_description
      - uvms/servo_twist
    # Bag folder (rosbag2 layout: metadata.yaml + <folder>_0.mcap); empty: runs/<UTC timestamp>.
    output: ""
    # Bytes of messages per MCAP chunk; a killed recorder loses at most the open chunk.
    chunk_size: 262144
    # Chunk compression: zstd, lz4 or none.
    compression: zstd
    # Seconds of wall time between forced chunk flushes, bounding what a kill loses on slow topics.
    flush_period: 1.0
    # Extra "/topic=pkg/msg/Type" entries: topics to subscribe before a publisher appears
    # (default none; a params file cannot hold an empty list), e.g.
    # topic_types: ["/uvms/environment=uvms_msgs/msg/Environment"]
