# Thesis §7.4.1 scene (see 7.4.1.yaml) with one smooth path instead of the
# thesis's two segments: x through its waypoints continuous in velocity, y one
# clamped spline over the 45 s, the turn one quintic. The structure passes
# (1.5, -0.25) without stopping there.
version: 1
name: "7.4.1 smooth variant: one continuous path for the containment structure"
screw_system: planar
time: {step: 0.01, duration: 45.0, integrator: euler}

chains:
  - {name: v1, library: vehicle_ppr, variables: [q_v1_1, q_v1_2, q_v1_3], initial: [-6.4, 1.5, -0.1]}
  - {name: m11, library: rrr_thesis_arm, base: v1, mount: {x: 2.65, y: -1.0},
     variables: [q_m11_1, q_m11_2, q_m11_3], initial_guess: [-2.87, 2.72, 0.26]}
  - {name: m12, library: rrr_thesis_arm, base: v1, mount: {x: 2.65, y: 1.0},
     variables: [q_m12_1, q_m12_2, q_m12_3], initial_guess: [-2.76, 2.29, 0.57]}
  - {name: v2, library: vehicle_ppr, variables: [q_v2_1, q_v2_2, q_v2_3], initial: [6.4, 1.5, -3.04]}
  - {name: m21, library: rrr_thesis_arm, base: v2, mount: {x: 2.65, y: -1.0},
     variables: [q_m21_1, q_m21_2, q_m21_3], initial_guess: [0.47, 2.29, -2.86]}
  - {name: m22, library: rrr_thesis_arm, base: v2, mount: {x: 2.65, y: 1.0},
     variables: [q_m22_1, q_m22_2, q_m22_3], initial_guess: [0.15, 2.72, -2.97]}
  - {name: t, library: task_cartesian, variables: [q_t1, q_t2, q_t3], initial: [0.0, 0.0, 0.0]}
  - {name: r11, library: grasp_relative, base: t, end: m11, variables: [q_r11_1, q_r11_2, q_r11_3],
     initial: [-1.75, -0.6, 0.0]}
  - {name: r12, library: grasp_relative, base: t, end: m12, variables: [q_r12_1, q_r12_2, q_r12_3],
     initial: [-1.75, 0.6, 0.0]}
  - {name: r21, library: grasp_relative, base: t, end: m21, variables: [q_r21_1, q_r21_2, q_r21_3],
     initial: [1.75, 0.6, 3.14159265]}
  - {name: r22, library: grasp_relative, base: t, end: m22, variables: [q_r22_1, q_r22_2, q_r22_3],
     initial: [1.75, -0.6, 3.14159265]}

systems:
  uvms1:
    vehicle: v1
    arms: [m11, m12]
    states:
      stationary: {primary: [q_v1_1, q_v1_2, q_v1_3]}
    initial_state: stationary
  uvms2:
    vehicle: v2
    arms: [m21, m22]
    states:
      stationary: {primary: [q_v2_1, q_v2_2, q_v2_3]}
    initial_state: stationary

primary: [q_t1, q_t2, q_t3, q_r11_1, q_r11_2, q_r11_3, q_r12_1, q_r12_2, q_r12_3,
          q_r21_1, q_r21_2, q_r21_3, q_r22_1, q_r22_2, q_r22_3]

task:
  q_v1_1: {generator: const}
  q_v1_2: {generator: const}
  q_v1_3: {generator: const}
  q_v2_1: {generator: const}
  q_v2_2: {generator: const}
  q_v2_3: {generator: const}
  q_t1: {generator: sequence, times: [0.0, 10.0, 20.0, 30.0, 45.0], positions: [0.0, 0.5, 1.1, 1.5, 1.5]}
  q_t2: {generator: spline, times: [0.0, 10.0, 20.0, 30.0, 45.0], positions: [0.0, 0.25, 0.1, -0.25, -0.5]}
  q_t3: {generator: linear_poly, times: [0.0, 30.0, 45.0], positions: [0.0, 0.2618, 0.2618]}
  q_r11_1: {generator: const}
  q_r11_2: {generator: const}
  q_r11_3: {generator: const}
  q_r12_1: {generator: const}
  q_r12_2: {generator: const}
  q_r12_3: {generator: const}
  q_r21_1: {generator: const}
  q_r21_2: {generator: const}
  q_r21_3: {generator: const}
  q_r22_1: {generator: const}
  q_r22_2: {generator: const}
  q_r22_3: {generator: const}

# CLIK on the grasps: 50 1/s on translations, 10 1/s on rotations (thesis §7.4.1).
clik_gains: {q_r11_1: 50.0, q_r11_2: 50.0, q_r11_3: 10.0, q_r12_1: 50.0, q_r12_2: 50.0, q_r12_3: 10.0,
             q_r21_1: 50.0, q_r21_2: 50.0, q_r21_3: 10.0, q_r22_1: 50.0, q_r22_2: 50.0, q_r22_3: 10.0}
