# What the mission knows of the scene around the UVMS: where the scenario's point
# obstacles are now (from perception or an operator). Published on /uvms/environment
# (reliable, transient_local, depth 1: the latest is kept for a mission that starts late).
# The mission applies it at the next tick boundary; an obstacle chain already added
# keeps the base it had when it was added.

std_msgs/Header header
string[] obstacle_names          # names of the scenario's obstacles (obstacles[].name)
geometry_msgs/Point[] obstacle_positions  # one per obstacle name: in the world frame (m); z = 0 in planar scenes
