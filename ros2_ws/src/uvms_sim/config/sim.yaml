# Parameters of the simulated-vehicle node (ros2 run uvms_sim sim_node
#   --ros-args --params-file <share>/uvms_sim/config/sim.yaml).
/**/uvms_sim:  # the node in any namespace (run_suite --namespace)
  ros__parameters:
    # Scenario file: a path, or package://uvms_core/scenarios/<name>.yaml (installed copies).
    # The plant holds the variables of its non-virtual chains; step, duration and faults come from it.
    scenario: package://uvms_core/scenarios/7.1.1.yaml
    mode: lockstep            # lockstep: step when the reference of the tick arrived | realtime: wall-clock rate
    expected_subscribers: 2   # lockstep starts once /uvms/joint_states has this many subscriptions (mission, guidance)
    expected_clock_subscribers: -1  # /clock subscriptions to wait for; -1: expected_subscribers
    # s of wall time between peers matched and the first tick. Matched means matched on the
    # sim's side; a volatile reader (mission's, guidance's) that matches the sim's writers later
    # on its own side misses what was sent before (Fast DDS), and tick 0 is never sent again,
    # so this is their slack under load. The recorder reads transient_local and needs none.
    start_delay: 1.0
    start_timeout: 30.0       # s of wall time to wait for the peers before giving up (exit 4)
    reference_timeout: 5.0    # s of wall time a tick may wait for its reference before the run ends (exit 3)
    resend_period: 0.5        # s of wall time after which a waiting tick is sent again (a restarted node resumes); 0: never
    reference_joint_states_owner: uvms_guidance  # the only node whose q_r it steps on (docs/nodes.md#command-authority)
    executor: events      # events (rclpy EventsExecutor, faster) | single_threaded (rclpy's default executor)
    plant: ""             # "" = the scenario's plant.model | kinematic | dynamic (docs/dynamic-plant.md)
    # Optional actuator models of the kinematic plant, per joint (parallel lists; omitted = ideal actuators):
    # lag_joints: [q_m1, q_m2]          first-order lag tau q' + q = q_r
    # lag_time_constants: [0.05, 0.05]  tau (s)
    # rate_limit_joints: [q_m1]         |q'| <= limit, reported on /diagnostics when it bites
    # rate_limits: [0.5]                (m/s or rad/s)
