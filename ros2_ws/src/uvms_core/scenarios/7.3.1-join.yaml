# Beyond the thesis's simulations: a third UVMS joins the §7.3.1 transport.
# The thesis models this reconfiguration (§4.3, Eqs. 4.22-4.23: one more
# circuit and one more row of N) but never simulates it. UVMS 3 waits below
# the piece with its arm at the grasp pose the piece reaches at 5 s, when the
# piece is at rest between its turn and its descent; at 5 s the mission adds
# the grasp chain r3 (held at the relative pose it closes then) and UVMS 3's
# arm becomes secondary: 3 circuits, 9 equations, the 9 arm joints solved.
# UVMS 3's pose and grasp are this scenario's choice, not the thesis's; its
# initial arm joints were solved from the grasp (elbow down).
extends: 7.3.1.yaml
name: "7.3.1 with a third UVMS joining at 5 s (2 -> 3 circuits)"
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
  - name: v3
    library: vehicle_ppr
    variables: [q_v3_1, q_v3_2, q_v3_3]
    initial: [-1.0, -6.5, 1.5708]
  - name: m3
    library: rrr_thesis_arm
    base: v3
    mount: {x: 2.65}
    variables: [q_m3_1, q_m3_2, q_m3_3]
    initial: [0.4926, -2.29661, 1.80401]   # end effector at (0, -0.4) m, pointing up (grasp r3 below)

systems:
  uvms3:
    vehicle: v3
    arms: [m3]
    states:
      hold: {primary: [q_v3_1, q_v3_2, q_v3_3, q_m3_1, q_m3_2, q_m3_3]}   # open chain: everything held
      cooperative: {primary: [q_v3_1, q_v3_2, q_v3_3]}                       # grasping: the arm solves
    initial_state: hold

task:
  q_v3_1: {generator: const}
  q_v3_2: {generator: const}
  q_v3_3: {generator: const}
  q_m3_1: {generator: const}
  q_m3_2: {generator: const}
  q_m3_3: {generator: const}

joins:
  - system: uvms3
    at: 5.0
    state: cooperative
    grasp: {name: r3, base: t, end: m3, variables: [q_r3_1, q_r3_2, q_r3_3]}

# CLIK on all three grasps (r3's from the join on): 50 1/s on translations, 10 1/s on rotations.
clik_gains: {q_r1_1: 50.0, q_r1_2: 50.0, q_r1_3: 10.0, q_r2_1: 50.0, q_r2_2: 50.0, q_r2_3: 10.0,
             q_r3_1: 50.0, q_r3_2: 50.0, q_r3_3: 10.0}
