# Parameters of the mission node.
uvms_mission:
  ros__parameters:
    systems: [uvms1]    # systems whose operating state the mission publishes
