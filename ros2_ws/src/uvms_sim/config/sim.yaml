# Parameters of the simulated-vehicle node (ros2 run uvms_sim sim_node
#   --ros-args --params-file <share>/uvms_sim/config/sim.yaml).
uvms_sim:
  ros__parameters:
    # Chain variables the plant actuates, and where they start (m, rad):
    # the planar vehicle chain PPR (x, y, yaw) and an RRR arm.
    joint_names: [q_v1, q_v2, q_v3, q_m1, q_m2, q_m3]
    initial_positions: [0.0, 0.0, 0.0, 0.7854, -1.5708, 0.7854]
    step: 0.01          # simulation step (s)
