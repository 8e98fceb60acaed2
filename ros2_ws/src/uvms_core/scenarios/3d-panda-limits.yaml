# Joint limits from the URDF kept with a margin by the state machine: one 6-DOF vehicle with
# a Franka Panda (7 joints, example-robot-data URDF, chains/panda.yaml) turns a tool
# (e.g. a valve handle) by 2.6 rad about its vertical axis while moving 0.1 m ahead and
# 0.05 m down. Most of the turn falls on the last joint, panda_joint7 (q_m7, from 0.785 rad),
# whose URDF upper limit is 2.8973 rad: tests/scenes3d runs this file without its event and
# q_m7 crosses that limit. The URDF limits are the chain's limits (scene_builder adds them
# to the scenario's), so a limit_margin guard watches q_m7: below 0.15 rad of margin the UVMS
# goes to the mobile state, where q_m7 is primary, ramped in 1 s to 0.25 rad inside its limit
# (2.6473 rad), and the vehicle is secondary with the six other arm joints (weighted
# pseudo-inverse, N_s 6x12). The ramp target lies between the enter and leave thresholds
# (0.15 and 0.3 rad), so the joint stays parked there and the others complete the turn.
# Choices (no thesis counterpart): vehicle 5 m deep; arm below the bow (mount 1.0 m ahead,
# 0.3 m down, rolled by pi, base z down); initial joints the Panda's "ready" posture; CLIK
# gains 50 1/s on position, 20 1/s on orientation; weights in the mobile state 10 on vehicle
# translation and 100 on vehicle rotation (1 on the arm joints).
version: 1
name: "3d Panda on a UVMS turns a tool, panda_joint7 kept inside its URDF limit"
screw_system: spatial
time: {step: 0.01, duration: 12.0, integrator: euler}

chains:
  - name: v1
    library: vehicle_6dof
    variables: [q_v1, q_v2, q_v3, q_v4, q_v5, q_v6]
    initial: [0.0, 0.0, -5.0, 0.0, 0.0, 0.0]
  - name: m1
    library: panda
    base: v1
    mount: {x: 1.0, z: -0.3, roll: 3.141592653589793}
    variables: [q_m1, q_m2, q_m3, q_m4, q_m5, q_m6, q_m7]
    initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
  - name: t
    library: task_cartesian
    end: m1
    variables: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6]

systems:
  uvms1:
    vehicle: v1
    arms: [m1]
    states:
      stationary: {primary: [q_v1, q_v2, q_v3, q_v4, q_v5, q_v6]}
      mobile:
        primary: [q_m7]
        weights: {q_v1: 10.0, q_v2: 10.0, q_v3: 10.0, q_v4: 100.0, q_v5: 100.0, q_v6: 100.0}
    initial_state: stationary

primary: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6]

task:
  q_v1: {generator: const}
  q_v2: {generator: const}
  q_v3: {generator: const}
  q_v4: {generator: const}
  q_v5: {generator: const}
  q_v6: {generator: const}
  q_t1: {generator: linear_poly, relative: true, times: [0.0, 8.0, 12.0], positions: [0.0, 0.1, 0.1]}
  q_t2: {generator: const}
  q_t3: {generator: linear_poly, relative: true, times: [0.0, 8.0, 12.0], positions: [0.0, -0.05, -0.05]}
  q_t4: {generator: linear_poly, relative: true, times: [0.0, 8.0, 12.0], positions: [0.0, 2.6, 2.6]}
  q_t5: {generator: const}
  q_t6: {generator: const}

clik_gains: {q_t1: 50.0, q_t2: 50.0, q_t3: 50.0, q_t4: 20.0, q_t5: 20.0, q_t6: 20.0}

events:
  - name: q_m7_near_its_upper_limit
    system: uvms1
    state: mobile
    enter: {measure: limit_margin, of: q_m7, below: 0.15}
    leave: {measure: limit_margin, of: q_m7, above: 0.3}
    ramp: {variable: q_m7, target: 2.6473, duration: 1.0}
    protect: {above: 0.0}         # the joint limit itself
