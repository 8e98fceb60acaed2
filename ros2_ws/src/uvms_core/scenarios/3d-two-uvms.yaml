# (d) Two 6-DOF vehicles, one UR5 each, carry one object in 3D (the spatial counterpart of
# thesis §7.3.2 / model C.3.3). Piece pose imposed, grasps held under CLIK, both vehicles
# stationary while their arms can follow (N_s 12x12, two 6x6 blocks); each UVMS switches on
# its own to a mobile state near its arm's elbow singularity (UR5 elbow_joint -> 0, arm
# stretched): an event with hysteresis on the smallest singular value of the arm's screw
# matrix at its end effector (measure min_singular_value) makes the elbow primary, ramped
# back to a bent 1.5 rad in 2 s, and the vehicle secondary (weighted pseudo-inverse, N_s
# 6x11 for that circuit, vehicle rotations 100x stiffer than the rest); back to stationary
# once the measure is above the exit threshold, holding the pose reached.
# Choices (no thesis counterpart): vehicles side by side 1.2 m apart at 5 m depth, heading
# ahead; arms below the bows (mount 1.2 m ahead, 0.3 m down, rolled by pi), initial joints
# elbow-up, turned 0.7 rad towards each other, tools down; the piece frame starts between
# the tool frames (rounded to 1 mm), grasps closed from the arms; the piece goes 0.45 m
# ahead and 0.2 m to port (stretching arm 2 first), then 0.45 m to starboard (stretching
# arm 1), with orientation changes, then returns (quintic per segment). sigma_min of a UR5
# screw matrix at its tool (mixed units: rad/s columns of unit angular velocity, lever arms
# in m) is 0.22 in the initial posture and falls to 0 as the elbow straightens; the
# thresholds 0.08 (enter) and 0.16 (leave) come from library runs of this file
# (tests/scenes3d/test_scenes3d.py): several short episodes per UVMS, as in §7.3.2.
version: 1
name: "3d-d two UVMS with one UR5 each carry one object, mobile near the elbow singularity"
screw_system: spatial
time: {step: 0.01, duration: 25.0, integrator: euler}

chains:
  - name: v1
    library: vehicle_6dof
    variables: [q_v1_1, q_v1_2, q_v1_3, q_v1_4, q_v1_5, q_v1_6]
    initial: [0.0, 0.6, -5.0, 0.0, 0.0, 0.0]
  - name: m1
    library: ur5
    base: v1
    mount: {x: 1.2, z: -0.3, roll: 3.141592653589793}
    variables: [q_m1_1, q_m1_2, q_m1_3, q_m1_4, q_m1_5, q_m1_6]
    initial: [0.7, -1.2, 1.5, -1.9, 1.5708, 0.0]
  - name: v2
    library: vehicle_6dof
    variables: [q_v2_1, q_v2_2, q_v2_3, q_v2_4, q_v2_5, q_v2_6]
    initial: [0.0, -0.6, -5.0, 0.0, 0.0, 0.0]
  - name: m2
    library: ur5
    base: v2
    mount: {x: 1.2, z: -0.3, roll: 3.141592653589793}
    variables: [q_m2_1, q_m2_2, q_m2_3, q_m2_4, q_m2_5, q_m2_6]
    initial: [-0.7, -1.2, 1.5, -1.9, 1.5708, 0.0]
  - name: t
    library: task_cartesian
    variables: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6]
    initial: [1.675, -0.084, -5.754, 0.0, 0.0, 0.0]
  - name: r1
    library: grasp_relative
    base: t
    end: m1
    variables: [q_r1_1, q_r1_2, q_r1_3, q_r1_4, q_r1_5, q_r1_6]
  - name: r2
    library: grasp_relative
    base: t
    end: m2
    variables: [q_r2_1, q_r2_2, q_r2_3, q_r2_4, q_r2_5, q_r2_6]

systems:
  uvms1:
    vehicle: v1
    arms: [m1]
    states:
      stationary: {primary: [q_v1_1, q_v1_2, q_v1_3, q_v1_4, q_v1_5, q_v1_6]}
      mobile:
        primary: [q_m1_3]
        weights: {q_v1_4: 100.0, q_v1_5: 100.0, q_v1_6: 100.0}
    initial_state: stationary
  uvms2:
    vehicle: v2
    arms: [m2]
    states:
      stationary: {primary: [q_v2_1, q_v2_2, q_v2_3, q_v2_4, q_v2_5, q_v2_6]}
      mobile:
        primary: [q_m2_3]
        weights: {q_v2_4: 100.0, q_v2_5: 100.0, q_v2_6: 100.0}
    initial_state: stationary

primary: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6,
          q_r1_1, q_r1_2, q_r1_3, q_r1_4, q_r1_5, q_r1_6,
          q_r2_1, q_r2_2, q_r2_3, q_r2_4, q_r2_5, q_r2_6]

task:
  q_v1_1: {generator: const}
  q_v1_2: {generator: const}
  q_v1_3: {generator: const}
  q_v1_4: {generator: const}
  q_v1_5: {generator: const}
  q_v1_6: {generator: const}
  q_v2_1: {generator: const}
  q_v2_2: {generator: const}
  q_v2_3: {generator: const}
  q_v2_4: {generator: const}
  q_v2_5: {generator: const}
  q_v2_6: {generator: const}
  q_t1: {generator: linear_poly, relative: true, times: [0.0, 8.0, 18.0, 25.0], positions: [0.0, 0.45, 0.45, 0.0]}
  q_t2: {generator: linear_poly, relative: true, times: [0.0, 8.0, 18.0, 25.0], positions: [0.0, 0.2, -0.25, 0.0]}
  q_t3: {generator: linear_poly, relative: true, times: [0.0, 8.0, 18.0, 25.0], positions: [0.0, 0.05, -0.05, 0.0]}
  q_t4: {generator: linear_poly, relative: true, times: [0.0, 8.0, 18.0, 25.0], positions: [0.0, 0.15, -0.15, 0.0]}
  q_t5: {generator: linear_poly, relative: true, times: [0.0, 8.0, 18.0, 25.0], positions: [0.0, 0.1, 0.0, 0.0]}
  q_t6: {generator: linear_poly, relative: true, times: [0.0, 8.0, 18.0, 25.0], positions: [0.0, 0.0, 0.1, 0.0]}
  q_r1_1: {generator: const}
  q_r1_2: {generator: const}
  q_r1_3: {generator: const}
  q_r1_4: {generator: const}
  q_r1_5: {generator: const}
  q_r1_6: {generator: const}
  q_r2_1: {generator: const}
  q_r2_2: {generator: const}
  q_r2_3: {generator: const}
  q_r2_4: {generator: const}
  q_r2_5: {generator: const}
  q_r2_6: {generator: const}

clik_gains: {q_r1_1: 50.0, q_r1_2: 50.0, q_r1_3: 50.0, q_r1_4: 20.0, q_r1_5: 20.0, q_r1_6: 20.0,
             q_r2_1: 50.0, q_r2_2: 50.0, q_r2_3: 50.0, q_r2_4: 20.0, q_r2_5: 20.0, q_r2_6: 20.0}

events:
  - name: uvms1_arm_near_elbow_singularity
    system: uvms1
    state: mobile
    enter: {measure: min_singular_value, of: m1, below: 0.08}
    leave: {measure: min_singular_value, of: m1, above: 0.16}
    ramp: {variable: q_m1_3, target: 1.5, duration: 2.0}
    protect: {above: 0.02}
  - name: uvms2_arm_near_elbow_singularity
    system: uvms2
    state: mobile
    enter: {measure: min_singular_value, of: m2, below: 0.08}
    leave: {measure: min_singular_value, of: m2, above: 0.16}
    ramp: {variable: q_m2_3, target: 1.5, duration: 2.0}
    protect: {above: 0.02}
