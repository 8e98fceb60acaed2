# Thesis §7.3.1 (model C.3.3): two UVMS, one arm each, move a piece. Both
# vehicles stationary; piece pose and grasps imposed (grasps by constant
# references under CLIK), the six arm joints solved (N_s 6x6).
# Choices where the thesis is silent or inconsistent: both UVMS have the §7.1
# dimensions; grasp r2 is x = +2.015 m (the printed -2.015 puts end effector 2
# out of reach, on the same side of the piece as end effector 1); the initial
# arm joints are solved from the grasps with the elbows up (q_m2 > 0).
version: 1
name: "7.3.1 two UVMS with one arm each move a piece"
screw_system: planar
time: {step: 0.01, duration: 25.0, integrator: euler}

chains:
  - name: v1
    library: vehicle_ppr
    variables: [q_v1_1, q_v1_2, q_v1_3]
    initial: [-8.25, 0.45, -0.349]
  - name: m1
    library: rrr_thesis_arm
    base: v1
    mount: {x: 2.65}
    variables: [q_m1_1, q_m1_2, q_m1_3]
    initial_guess: [-1.1353, 1.6639, 0.3444]
  - name: v2
    library: vehicle_ppr
    variables: [q_v2_1, q_v2_2, q_v2_3]
    initial: [7.45, 2.05, -2.618]
  - name: m2
    library: rrr_thesis_arm
    base: v2
    mount: {x: 2.65}
    variables: [q_m2_1, q_m2_2, q_m2_3]
    initial_guess: [-2.2735, 2.0598, 0.2137]
  - name: t
    library: task_cartesian
    variables: [q_t1, q_t2, q_t3]
    initial: [0.0, 0.0, 0.524]
  - name: r1
    library: grasp_relative
    base: t
    end: m1
    variables: [q_r1_1, q_r1_2, q_r1_3]
    initial: [-2.03, 0.0, 0.0]
  - name: r2
    library: grasp_relative
    base: t
    end: m2
    variables: [q_r2_1, q_r2_2, q_r2_3]
    initial: [2.015, 0.0, -3.142]

systems:
  uvms1:
    vehicle: v1
    arms: [m1]
    states:
      stationary: {primary: [q_v1_1, q_v1_2, q_v1_3]}
    initial_state: stationary
  uvms2:
    vehicle: v2
    arms: [m2]
    states:
      stationary: {primary: [q_v2_1, q_v2_2, q_v2_3]}
    initial_state: stationary

primary: [q_t1, q_t2, q_t3, q_r1_1, q_r1_2, q_r1_3, q_r2_1, q_r2_2, q_r2_3]

task:
  q_v1_1: {generator: const}
  q_v1_2: {generator: const}
  q_v1_3: {generator: const}
  q_v2_1: {generator: const}
  q_v2_2: {generator: const}
  q_v2_3: {generator: const}
  # 0-5 s: turn -30 degrees; 5-15 s: 2 m down y; 15-20 s: 0.75 m back along x;
  # 20-25 s: turn back +30 degrees. Quintic per segment.
  q_t1: {generator: linear_poly, times: [0.0, 15.0, 20.0, 25.0], positions: [0.0, 0.0, -0.75, -0.75]}
  q_t2: {generator: linear_poly, times: [0.0, 5.0, 15.0, 25.0], positions: [0.0, 0.0, -2.0, -2.0]}
  q_t3: {generator: linear_poly, times: [0.0, 5.0, 20.0, 25.0], positions: [0.524, 0.0, 0.0, 0.524]}
  q_r1_1: {generator: const}
  q_r1_2: {generator: const}
  q_r1_3: {generator: const}
  q_r2_1: {generator: const}
  q_r2_2: {generator: const}
  q_r2_3: {generator: const}

# CLIK on the grasps: 50 1/s on translations, 10 1/s on rotations (thesis §7.3.1).
clik_gains: {q_r1_1: 50.0, q_r1_2: 50.0, q_r1_3: 10.0, q_r2_1: 50.0, q_r2_2: 50.0, q_r2_3: 10.0}
