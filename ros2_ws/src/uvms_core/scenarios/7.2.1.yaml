# Thesis §7.2.1 (model C.3.2): one UVMS with two cooperating arms places and
# inserts a rectangular piece. Vehicle fixed; the piece pose (task t) is
# imposed, the grasps r1, r2 are constant and imposed, the six arm joints are
# solved (N_s 6x6). Not given by the thesis, chosen here: the arm bases at
# x = 2.65 m, y = -1.0 / +1.0 m of the vehicle (same arm structure as §7.1),
# the initial arm joints solved from the grasps with the elbows up (q_m2 > 0).
# The second piece segment is read as reaching x = 1.65 m (thesis Listing 6);
# a 1.65 m displacement is out of the arms' reach.
version: 1
name: "7.2.1 one UVMS, two arms: place and insert a piece"
screw_system: planar
time: {step: 0.01, duration: 35.0, integrator: euler}

chains:
  - name: v1
    library: vehicle_ppr
    variables: [q_v1, q_v2, q_v3]
    initial: [-6.3, 0.0, 0.0]
  - name: m1
    library: rrr_thesis_arm
    base: v1
    mount: {x: 2.65, y: -1.0}
    variables: [q_m1_1, q_m1_2, q_m1_3]
    initial_guess: [-1.28, 2.55, -1.27]   # elbow up
  - name: m2
    library: rrr_thesis_arm
    base: v1
    mount: {x: 2.65, y: 1.0}
    variables: [q_m2_1, q_m2_2, q_m2_3]
    initial_guess: [-1.26, 2.55, -1.29]   # elbow up
  - name: t
    library: task_cartesian       # pose of the piece in the inertial frame
    variables: [q_t1, q_t2, q_t3]
    initial: [0.0, 0.0, 0.0]
  - name: r1
    library: grasp_relative       # end effector 1 in the piece frame
    base: t
    end: m1
    variables: [q_r1_1, q_r1_2, q_r1_3]
    initial: [-0.326, -1.011, 0.0]
  - name: r2
    library: grasp_relative
    base: t
    end: m2
    variables: [q_r2_1, q_r2_2, q_r2_3]
    initial: [-0.326, 1.011, 0.0]

systems:
  uvms1:
    vehicle: v1
    arms: [m1, m2]
    states:
      stationary: {primary: [q_v1, q_v2, q_v3]}
    initial_state: stationary

primary: [q_t1, q_t2, q_t3, q_r1_1, q_r1_2, q_r1_3, q_r2_1, q_r2_2, q_r2_3]

task:
  q_v1: {generator: const}
  q_v2: {generator: const}
  q_v3: {generator: const}
  # 0-10 s: 0.75 m along 30 degrees; 10-25 s: to x = 1.65 m; 25-30 s: turn
  # +15 degrees; 30-35 s: 0.3 m along the new heading. Quintic per segment.
  q_t1: {generator: linear_poly, times: [0.0, 10.0, 25.0, 30.0, 35.0], positions: [0.0, 0.6495, 1.65, 1.65, 1.9398]}
  q_t2: {generator: linear_poly, times: [0.0, 10.0, 25.0, 30.0, 35.0], positions: [0.0, 0.375, 0.375, 0.375, 0.4526]}
  q_t3: {generator: linear_poly, times: [0.0, 25.0, 30.0, 35.0], positions: [0.0, 0.0, 0.2618, 0.2618]}
  q_r1_1: {generator: const}
  q_r1_2: {generator: const}
  q_r1_3: {generator: const}
  q_r2_1: {generator: const}
  q_r2_2: {generator: const}
  q_r2_3: {generator: const}

# CLIK on the grasps: 50 1/s on translations, 10 1/s on rotations (thesis §7.2.1).
clik_gains: {q_r1_1: 50.0, q_r1_2: 50.0, q_r1_3: 10.0, q_r2_1: 50.0, q_r2_2: 50.0, q_r2_3: 10.0}
